//! Scene errors: what went wrong, where, and how it prints.
//!
//! Every error from a script carries the file, line and column, and prints
//! the offending line with a caret under the column, like rustc:
//!
//! ```text
//! error: unknown function `spher`; did you mean `sphere`?
//!  --> scene.rhai:3:9
//!   |
//! 3 | let s = spher(1.0);
//!   |         ^^^^^
//! ```
//!
//! Plain text, no colours: the CLI prints it with `{}` and exits non-zero.

use std::fmt::{self, Write as _};

use rhai::{EvalAltResult, ParseErrorType, Position};

use crate::registry::{Registry, Ty, MAX_VARIADIC};
use crate::value::rhai_type_to_script;
use crate::Limits;

/// What kind of problem a [`SceneError`] reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The scene file could not be read.
    Io,
    /// The script does not parse.
    Syntax,
    /// A call to a function that does not exist.
    UnknownFunction,
    /// A variable that is not defined.
    UnknownVariable,
    /// A known function called with the wrong number or types of arguments.
    Type,
    /// An argument or map entry of the right type but a bad value (a
    /// negative radius, an unknown key, a 2-element vector, …).
    Value,
    /// A sandbox limit was hit: operations, time, call depth, data sizes,
    /// shape-tree size or depth.
    Limit,
    /// Something the sandbox forbids (`import`, `eval`).
    Sandbox,
    /// The script's final value is not a shape.
    NotAShape,
    /// A `--set` parameter problem: unparsable or never read by the script.
    Param,
    /// A grid or mesh file could not be used: missing, malformed, too
    /// large, or outside the scene's folder.
    Asset,
    /// Any other runtime error, including the script's own `throw`.
    Runtime,
}

/// An error loading a scene script.
///
/// `Display` prints the whole report (message, location, the source line
/// with a caret, and notes); [`SceneError::message`] is the one-line
/// message alone.
#[derive(Debug, thiserror::Error)]
#[error("{}", self.render())]
pub struct SceneError {
    // Boxed: errors travel through many `Result`s and should stay small.
    inner: Box<Inner>,
    #[source]
    io: Option<std::io::Error>,
}

#[derive(Debug)]
struct Inner {
    kind: ErrorKind,
    message: String,
    file: String,
    line: Option<usize>,
    column: Option<usize>,
    source_line: Option<String>,
    notes: Vec<String>,
}

impl SceneError {
    pub(crate) fn new(kind: ErrorKind, file: &str, message: impl Into<String>) -> SceneError {
        SceneError {
            inner: Box::new(Inner {
                kind,
                message: message.into(),
                file: file.to_string(),
                line: None,
                column: None,
                source_line: None,
                notes: Vec::new(),
            }),
            io: None,
        }
    }

    pub(crate) fn io(file: &str, err: std::io::Error) -> SceneError {
        let mut e = SceneError::new(ErrorKind::Io, file, format!("cannot read the scene file: {err}"));
        e.io = Some(err);
        e
    }

    /// Attaches a position in `source` (1-based line and column).
    pub(crate) fn at(mut self, source: &str, pos: Position) -> SceneError {
        if let (Some(line), Some(col)) = (pos.line(), pos.position()) {
            self.inner.line = Some(line);
            self.inner.column = Some(col);
            self.inner.source_line = source.lines().nth(line - 1).map(str::to_string);
        } else if let Some(line) = pos.line() {
            self.inner.line = Some(line);
            self.inner.source_line = source.lines().nth(line - 1).map(str::to_string);
        }
        self
    }

    pub(crate) fn at_line_col(mut self, source: &str, line: usize, column: usize) -> SceneError {
        self.inner.line = Some(line);
        self.inner.column = Some(column);
        self.inner.source_line = source.lines().nth(line.saturating_sub(1)).map(str::to_string);
        self
    }

    pub(crate) fn note(mut self, note: impl Into<String>) -> SceneError {
        self.inner.notes.push(note.into());
        self
    }

    /// The kind of problem.
    pub fn kind(&self) -> ErrorKind {
        self.inner.kind
    }

    /// The one-line message, without location or notes.
    pub fn message(&self) -> &str {
        &self.inner.message
    }

    /// The file (or the name given to [`crate::load_str`]).
    pub fn file(&self) -> &str {
        &self.inner.file
    }

    /// The 1-based line of the error, when it has one.
    pub fn line(&self) -> Option<usize> {
        self.inner.line
    }

    /// The 1-based column (in characters) of the error, when it has one.
    pub fn column(&self) -> Option<usize> {
        self.inner.column
    }

    /// Extra lines: the call chain through script functions, hints.
    pub fn notes(&self) -> &[String] {
        &self.inner.notes
    }

    /// The full report, as `Display` prints it.
    pub fn render(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "error: {}", self.inner.message);
        match (self.inner.line, self.inner.column) {
            (Some(line), col) => {
                let _ = match col {
                    Some(c) => writeln!(s, " --> {}:{}:{}", self.inner.file, line, c),
                    None => writeln!(s, " --> {}:{}", self.inner.file, line),
                };
                if let Some(src) = &self.inner.source_line {
                    let num = line.to_string();
                    let pad = " ".repeat(num.len());
                    let (shown, c) = echo_window(src, col);
                    let _ = writeln!(s, "{pad} |");
                    let _ = writeln!(s, "{num} | {shown}");
                    if let Some(c) = c {
                        let _ = writeln!(s, "{pad} | {}", caret_line(&shown, c));
                    }
                }
            }
            (None, _) => {
                let _ = writeln!(s, " --> {}", self.inner.file);
            }
        }
        for n in &self.inner.notes {
            let _ = writeln!(s, "  = {n}");
        }
        // No trailing newline: callers print with `{}` or `{}\n`.
        while s.ends_with('\n') {
            s.pop();
        }
        // Messages quote script strings and file names: nothing in them may
        // drive the terminal.
        strip_controls(&s)
    }
}

/// Widest source line echoed in an error, in characters; longer lines show
/// a window around the column.
pub const ECHO_WIDTH: usize = 120;

/// The part of `src` to echo (at most [`ECHO_WIDTH`] characters, with `…`
/// where it was cut) and the column within it.
fn echo_window(src: &str, column: Option<usize>) -> (String, Option<usize>) {
    let chars: Vec<char> = src.chars().collect();
    if chars.len() <= ECHO_WIDTH {
        return (src.to_string(), column);
    }
    let at = column.unwrap_or(1).saturating_sub(1).min(chars.len());
    let start = at.saturating_sub(ECHO_WIDTH / 2).min(chars.len().saturating_sub(ECHO_WIDTH));
    let end = (start + ECHO_WIDTH).min(chars.len());
    let mut out = String::new();
    if start > 0 {
        out.push('…');
    }
    out.extend(&chars[start..end]);
    if end < chars.len() {
        out.push('…');
    }
    (out, column.map(|c| c - start + usize::from(start > 0)))
}

/// `text` without terminal control characters: C0 controls other than tab
/// and newline, DEL, C1 controls, and the bidirectional overrides that can
/// make text read differently from what it is. Each becomes `�`, so the
/// reader sees that something was there.
pub(crate) fn strip_controls(text: &str) -> String {
    let bad = |c: char| {
        (c.is_control() && c != '\n' && c != '\t') || matches!(c, '\u{202A}'..='\u{202E}' | '\u{2066}'..='\u{2069}')
    };
    if !text.chars().any(bad) {
        return text.to_string();
    }
    text.chars().map(|c| if bad(c) { '\u{FFFD}' } else { c }).collect()
}

/// Spaces (tabs kept, so the caret lines up) up to 1-based `column`, then
/// carets under the identifier or character there.
fn caret_line(src: &str, column: usize) -> String {
    let chars: Vec<char> = src.chars().collect();
    let start = column.saturating_sub(1).min(chars.len());
    let mut out: String = chars[..start].iter().map(|&c| if c == '\t' { '\t' } else { ' ' }).collect();
    let is_ident = |c: char| c.is_alphanumeric() || c == '_';
    let mut len = 1;
    if start < chars.len() && (chars[start].is_alphabetic() || chars[start] == '_') {
        len = chars[start..].iter().take_while(|&&c| is_ident(c)).count();
    }
    out.push_str(&"^".repeat(len.max(1)));
    out
}

/// An error raised by a native function (a builder, `camera`, `param`, …),
/// carried through Rhai inside `ErrorRuntime` so its kind survives.
#[derive(Clone, Debug)]
pub(crate) struct HostError {
    pub kind: ErrorKind,
    pub message: String,
    pub notes: Vec<String>,
}

impl HostError {
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> HostError {
        HostError { kind, message: message.into(), notes: Vec::new() }
    }

    pub fn value(message: impl Into<String>) -> HostError {
        HostError::new(ErrorKind::Value, message)
    }

    pub fn with_note(mut self, note: impl Into<String>) -> HostError {
        self.notes.push(note.into());
        self
    }

    /// Wraps the error for Rhai at `pos` (the call site).
    pub fn into_rhai(self, pos: Position) -> Box<EvalAltResult> {
        Box::new(EvalAltResult::ErrorRuntime(rhai::Dynamic::from(self), pos))
    }
}

impl fmt::Display for HostError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

/// What turning a Rhai error into a [`SceneError`] needs to know.
pub(crate) struct ErrorContext<'a> {
    pub file: &'a str,
    pub source: &'a str,
    pub limits: &'a Limits,
    pub registry: &'a Registry,
    /// Functions the script defines (for suggestions).
    pub script_fns: Vec<String>,
}

impl ErrorContext<'_> {
    /// Function names, the script's own first (they are the likeliest
    /// typo targets, and ties go to the first candidate).
    fn candidates(&self) -> Vec<&str> {
        let mut v: Vec<&str> = self.script_fns.iter().map(String::as_str).collect();
        v.extend(self.registry.names());
        v.extend(crate::registry::RHAI_BUILTINS.iter().copied());
        v
    }

    /// Identifiers written in the source: the variables a misspelled name
    /// most likely meant.
    fn source_identifiers(&self) -> Vec<&str> {
        let mut v: Vec<&str> = Vec::new();
        let bytes = self.source.as_bytes();
        let mut i = 0;
        while i < bytes.len() {
            let c = bytes[i];
            if c.is_ascii_alphabetic() || c == b'_' {
                let start = i;
                while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                    i += 1;
                }
                let word = &self.source[start..i];
                if !v.contains(&word) {
                    v.push(word);
                }
            } else {
                i += 1;
            }
        }
        v
    }

    fn suggest(&self, name: &str) -> Option<String> {
        crate::suggest::closest(name, self.candidates()).map(str::to_string)
    }

    /// A parse error.
    pub fn parse(&self, err: &rhai::ParseError) -> SceneError {
        let pos = err.position();
        let (kind, message, note) = match err.err_type() {
            ParseErrorType::BadInput(rhai::LexError::ImproperSymbol(word, _)) if word == "eval" => {
                (ErrorKind::Sandbox, "`eval` is not available in scene scripts".to_string(), None)
            }
            ParseErrorType::VariableUndefined(name) => self.unknown_variable(name),
            ParseErrorType::ExprTooDeep => (
                ErrorKind::Limit,
                format!(
                    "expression nested too deeply (more than {} levels; the limit is `max_expr_depth`)",
                    self.limits.max_expr_depth
                ),
                None,
            ),
            other => (ErrorKind::Syntax, format!("syntax error: {}", lower_first(&other.to_string())), None),
        };
        let mut e = SceneError::new(kind, self.file, message).at(self.source, pos);
        if let Some(n) = note {
            e = e.note(n);
        }
        e
    }

    fn unknown_variable(&self, name: &str) -> (ErrorKind, String, Option<String>) {
        if self.registry.names().contains(&name) {
            let msg = format!("unknown variable `{name}`; `{name}` is a function: call it with arguments");
            return (ErrorKind::UnknownVariable, msg, self.registry.expectation(name).map(|e| format!("help: {e}")));
        }
        let msg = match crate::suggest::closest(name, self.source_identifiers()) {
            Some(s) => format!("unknown variable `{name}`; did you mean `{s}`?"),
            None => format!("unknown variable `{name}`"),
        };
        (ErrorKind::UnknownVariable, msg, None)
    }

    /// A runtime error; the call chain through script functions becomes
    /// notes, and the position is the innermost one.
    pub fn eval(&self, err: EvalAltResult) -> SceneError {
        let mut err = err;
        let mut calls: Vec<(String, Position)> = Vec::new();
        loop {
            match err {
                EvalAltResult::ErrorInFunctionCall(name, _, inner, pos) => {
                    calls.push((name, pos));
                    err = *inner;
                }
                EvalAltResult::ErrorInModule(_, inner, _) => err = *inner,
                _ => break,
            }
        }
        let mut e = self.innermost(err);
        // Innermost call first, as a backtrace reads.
        for (name, pos) in calls.into_iter().rev() {
            let who = if name.starts_with("anon$") { "a closure".to_string() } else { format!("function `{name}`") };
            let at = match (pos.line(), pos.position()) {
                (Some(l), Some(c)) => format!(", called at line {l}, column {c}"),
                _ => String::new(),
            };
            e = e.note(format!("note: in {who}{at}"));
        }
        e
    }

    fn innermost(&self, err: EvalAltResult) -> SceneError {
        use EvalAltResult as E;
        let l = self.limits;
        let pos = err.position();
        let mk = |kind, msg: String| SceneError::new(kind, self.file, msg).at(self.source, pos);
        match err {
            E::ErrorRuntime(v, _) if v.is::<HostError>() => {
                let h = v.cast::<HostError>();
                let mut e = mk(h.kind, h.message);
                for n in h.notes {
                    e = e.note(n);
                }
                e
            }
            E::ErrorRuntime(v, _) => {
                let text = if v.is_string() { v.into_string().unwrap_or_default() } else { v.to_string() };
                mk(ErrorKind::Runtime, format!("script error: {text}"))
            }
            E::ErrorFunctionNotFound(sig, _) => self.function_not_found(&sig, pos),
            E::ErrorVariableNotFound(name, _) => {
                let (kind, msg, note) = self.unknown_variable(&name);
                let e = mk(kind, msg);
                match note {
                    Some(n) => e.note(n),
                    None => e,
                }
            }
            E::ErrorTooManyOperations(_) => mk(
                ErrorKind::Limit,
                format!("the script ran more than {} operations (an endless loop?)", l.max_operations),
            )
            .note("note: the limit is `max_operations`"),
            E::ErrorTerminated(..) => mk(
                ErrorKind::Limit,
                format!(
                    "the script ran longer than the time limit of {:.1} s (an endless loop?)",
                    l.time_limit.as_secs_f64()
                ),
            ),
            E::ErrorStackOverflow(_) => mk(
                ErrorKind::Limit,
                format!("function calls nested more than {} deep (runaway recursion?)", l.max_call_depth),
            ),
            E::ErrorDataTooLarge(what, _) => {
                let msg = if what == crate::run::TOTAL_DATA {
                    format!(
                        "the script's variables hold more than the limit of {} bytes in all (string bytes, plus {} per array element and map entry)",
                        l.max_script_bytes,
                        crate::run::SLOT_BYTES
                    )
                } else if what.contains("string") {
                    format!("a string grew longer than the limit of {} bytes", l.max_string_len)
                } else if what.contains("array") {
                    format!("arrays grew larger than the limit of {} elements", l.max_array_len)
                } else if what.contains("map") {
                    format!("object maps grew larger than the limit of {} entries", l.max_map_len)
                } else {
                    format!("{what} too large")
                };
                mk(ErrorKind::Limit, msg)
            }
            E::ErrorTooManyVariables(_) => mk(ErrorKind::Limit, "too many variables".to_string()),
            E::ErrorTooManyModules(_) | E::ErrorModuleNotFound(..) => {
                mk(ErrorKind::Sandbox, "`import` is not available in scene scripts".to_string())
            }
            E::ErrorParsing(p, _) => mk(ErrorKind::Syntax, format!("syntax error: {}", lower_first(&p.to_string()))),
            E::ErrorMismatchDataType(want, got, _) => mk(
                ErrorKind::Type,
                format!("expected {}, got {}", rhai_type_to_script(&want), rhai_type_to_script(&got)),
            ),
            mut other => {
                other.set_position(Position::NONE);
                mk(ErrorKind::Runtime, lower_first(&other.to_string()))
            }
        }
    }

    fn function_not_found(&self, sig: &str, pos: Position) -> SceneError {
        let (name, args) = split_signature(sig);
        let got = format!("({})", args.join(", "));
        let mk = |kind, msg: String| SceneError::new(kind, self.file, msg).at(self.source, pos);
        if let Some(op) = self.registry.overloads(name).find(|e| e.group == crate::registry::Group::Operator) {
            return mk(
                ErrorKind::Type,
                format!(
                    "operator `{name}` expects two shapes (`a {name} b` is {}), got {got}",
                    lower_first(op.summary.trim_end_matches('.'))
                ),
            );
        }
        let variadic = self.registry.overloads(name).any(|e| e.params.len() == 1 && e.params[0].ty == Ty::Shapes);
        if variadic && args.len() > MAX_VARIADIC && args.iter().all(|a| a == "shape") {
            return mk(
                ErrorKind::Type,
                format!(
                    "{name}() takes at most {MAX_VARIADIC} shapes as separate arguments, got {}; pass any number as one array: {name}([a, b, ...])",
                    args.len()
                ),
            );
        }
        if let Some(exp) = self.registry.expectation(name) {
            if self.registry.is_method(name) && args.first().is_some_and(|a| a != "shape") {
                let what = args.first().map(String::as_str).unwrap_or("nothing");
                return mk(ErrorKind::Type, format!("`{name}` must be called on a shape, not on {what}; {exp}"));
            }
            return mk(ErrorKind::Type, format!("{exp}, got {got}"));
        }
        if let Some(op) = OPERATORS.iter().find(|o| o.0 == name) {
            return mk(ErrorKind::Type, format!("operator `{name}` is not defined for {got}; {}", op.1));
        }
        if !name.starts_with(|c: char| c.is_alphabetic() || c == '_') {
            return mk(ErrorKind::Type, format!("operator `{name}` is not defined for {got}"));
        }
        if crate::registry::RHAI_BUILTINS.contains(&name) {
            return mk(ErrorKind::Type, format!("no version of `{name}` takes {got}"));
        }
        if self.script_fns.iter().any(|f| f == name) {
            return mk(
                ErrorKind::Type,
                format!("function `{name}` defined in the script is called with the wrong number of arguments {got}"),
            );
        }
        match self.suggest(name) {
            Some(s) => mk(ErrorKind::UnknownFunction, format!("unknown function `{name}`; did you mean `{s}`?")),
            None => mk(ErrorKind::UnknownFunction, format!("unknown function `{name}`")),
        }
    }
}

/// Operators and what they do on shapes, for errors on misuse.
const OPERATORS: &[(&str, &str)] = &[
    ("|", "on shapes `a | b` is their union"),
    ("&", "on shapes `a & b` is their intersection"),
    ("-", "on shapes `a - b` is `a` with `b` removed"),
    ("+", "shapes combine with `|` (union), `&` (intersection) and `-` (difference)"),
    ("*", "scale a shape with `.scale(s)`"),
    ("/", "scale a shape with `.scale(s)`"),
];

/// Splits Rhai's `name (t1, t2)` into the name and script-level types.
fn split_signature(sig: &str) -> (&str, Vec<String>) {
    match sig.find(" (") {
        Some(i) => {
            let name = &sig[..i];
            let inner = sig[i + 2..].trim_end_matches(')');
            let args = if inner.trim().is_empty() {
                Vec::new()
            } else {
                inner.split(", ").map(|t| rhai_type_to_script(t).to_string()).collect()
            };
            (name, args)
        }
        None => (sig, Vec::new()),
    }
}

fn lower_first(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => {
            // Keep acronyms and quoted names as they are.
            let second_upper = s.chars().nth(1).is_some_and(|c| c.is_uppercase());
            if second_upper {
                s.to_string()
            } else {
                f.to_lowercase().collect::<String>() + c.as_str()
            }
        }
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn caret_under_identifier() {
        assert_eq!(caret_line("let s = spher(1.0);", 9), "        ^^^^^");
        assert_eq!(caret_line("\tx + 1", 4), "\t  ^");
        assert_eq!(caret_line("a", 5), " ^");
    }

    #[test]
    fn report_layout() {
        let e = SceneError::new(ErrorKind::UnknownFunction, "s.rhai", "unknown function `spher`")
            .at_line_col("sphere(1)\nlet s = spher(1.0);\n", 2, 9)
            .note("help: x");
        assert_eq!(
            e.to_string(),
            "error: unknown function `spher`\n --> s.rhai:2:9\n  |\n2 | let s = spher(1.0);\n  |         ^^^^^\n  = help: x"
        );
    }

    #[test]
    fn signatures_split() {
        let (n, a) = split_signature("sphere (&str | ImmutableString | String, i64)");
        assert_eq!(n, "sphere");
        assert_eq!(a, vec!["string", "int"]);
        assert_eq!(split_signature("f ()").1, Vec::<String>::new());
    }
}
