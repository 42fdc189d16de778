//! Running a script: the sandboxed engine, the evaluation, and turning the
//! final value and the recorded calls into a [`Scene`].
//!
//! The sandbox: Rhai itself has no file, network or process access; on top
//! of that `import` finds no modules (a dummy resolver), `eval` is
//! disabled, `print`/`debug` go to [`LoadOptions::print`] (stderr by
//! default, never stdout, which may carry image data), and the engine
//! enforces the [`Limits`]: operations, wall-clock time (checked from
//! `on_progress`), call depth, expression depth, string, array and map
//! sizes, and — in the builders — shape-tree size and depth.
//!
//! Each load runs on its own thread with a large stack, so deep (but
//! allowed) recursion cannot overflow the caller's stack, whatever thread
//! the caller is on.

use std::cell::{Cell, RefCell};
use std::rc::Rc;
use std::sync::Arc;
use std::time::{Duration, Instant};

use rhai::{Dynamic, Engine, EvalAltResult};
use spheretrace_core::Shape;
use spheretrace_render::Scene;

use crate::assets::Assets;
use crate::error::{strip_controls, ErrorContext, ErrorKind, SceneError};
use crate::registry::registry;
use crate::scene_fns::default_lights;
use crate::state::State;
use crate::value::{describe, ShapeValue};
use crate::{Limits, LoadOptions, Loaded};

/// Stack size of the loader thread.
const STACK_SIZE: usize = 256 << 20;

/// Loads `source` on a fresh thread (see the module docs).
pub(crate) fn load(source: &str, name: &str, opts: &LoadOptions) -> Result<Loaded, SceneError> {
    // A UTF-8 byte-order mark (some Windows editors write one) is not part
    // of the script.
    let source = source.strip_prefix('\u{feff}').unwrap_or(source);
    if opts.limits.max_source_len > 0 && source.len() > opts.limits.max_source_len {
        return Err(SceneError::new(
            ErrorKind::Limit,
            name,
            format!("the script is {} bytes, more than the limit of {}", source.len(), opts.limits.max_source_len),
        ));
    }
    std::thread::scope(|scope| {
        let worker = std::thread::Builder::new()
            .name("spheretrace-scene".into())
            .stack_size(STACK_SIZE)
            .spawn_scoped(scope, || run(source, name, opts));
        match worker {
            Ok(handle) => handle.join().unwrap_or_else(|panic| {
                let what = panic
                    .downcast_ref::<String>()
                    .map(String::as_str)
                    .or_else(|| panic.downcast_ref::<&str>().copied())
                    .unwrap_or("unknown panic");
                Err(SceneError::new(
                    ErrorKind::Runtime,
                    name,
                    format!("internal error while loading the scene: {what}"),
                ))
            }),
            // No thread to be had: run here.
            Err(_) => run(source, name, opts),
        }
    })
}

/// The sandboxed engine. `paused` is time spent reading files, which the
/// time limit does not count.
fn engine(limits: &Limits, out: crate::PrintFn, name: &str, paused: Rc<Cell<Duration>>, divides: bool) -> Engine {
    let mut engine = Engine::new();
    engine.set_max_operations(limits.max_operations);
    engine.set_max_call_levels(limits.max_call_depth);
    engine.set_max_expr_depths(limits.max_expr_depth, limits.max_expr_depth);
    engine.set_max_string_size(limits.max_string_len);
    engine.set_max_array_size(limits.max_array_len);
    engine.set_max_map_size(limits.max_map_len);
    // No imports at all: 0 modules allowed, and a resolver that finds none.
    engine.set_max_modules(0);
    engine.set_module_resolver(rhai::module_resolvers::DummyModuleResolver::new());
    engine.disable_symbol("eval");
    engine.set_strict_variables(true);
    engine.set_fail_on_invalid_map_property(true);
    // Where the script divides, operators go through registered overloads,
    // so that the integer division can tag truncated results
    // (`registry::int_division`); elsewhere Rhai's faster built-ins stay.
    engine.set_fast_operators(!divides);

    // Printed text is bounded in bytes over the whole run and stripped of
    // terminal control characters; the first line over the limit says so.
    let printer = Printer { out, left: Cell::new(limits.max_print_bytes), unlimited: limits.max_print_bytes == 0 };
    let printer = Rc::new(printer);
    let (p1, p2) = (printer.clone(), printer);
    let (n1, n2) = (name.to_string(), name.to_string());
    engine.on_print(move |text| p1.line(&n1, text));
    engine.on_debug(move |text, _, pos| match pos.line() {
        Some(l) => p2.line(&format!("{n2}:{l}"), text),
        None => p2.line(&n2, text),
    });

    // Rhai checks the size of a map on most operations but not when
    // `m[key] = value` or `m.key = value` adds an entry, so a loop could
    // grow a map without bound; and its limits are per value, so many
    // values could add up to gigabytes. Every 256th variable access
    // rescans the current scope's data against the per-value limits and
    // the total.
    let accesses = Cell::new(0u32);
    let sizes = Sizes {
        array: limits.max_array_len,
        map: limits.max_map_len,
        string: limits.max_string_len,
        total: limits.max_script_bytes,
    };
    #[allow(deprecated)] // `on_var` is stable in use, only marked volatile.
    engine.on_var(move |_, _, ctx| {
        let n = accesses.get().wrapping_add(1);
        accesses.set(n);
        if n.is_multiple_of(256) {
            let mut total = 0usize;
            for (_, _, v) in ctx.scope().iter_raw() {
                total = total.saturating_add(check_sizes(v, &sizes)?);
                if sizes.total > 0 && total > sizes.total {
                    return Err(Box::new(EvalAltResult::ErrorDataTooLarge(TOTAL_DATA.into(), rhai::Position::NONE)));
                }
            }
        }
        Ok(None)
    });

    let start = Instant::now();
    let time_limit = limits.time_limit;
    engine.on_progress(move |ops| {
        // Reading the clock every operation would cost more than the
        // operation; every 1024th is plenty for a limit in seconds.
        if ops % 1024 == 0 && !time_limit.is_zero() && start.elapsed().saturating_sub(paused.get()) > time_limit {
            Some(Dynamic::UNIT)
        } else {
            None
        }
    });
    engine
}

/// Where `print` and `debug` lines go, with the bytes still allowed.
struct Printer {
    out: crate::PrintFn,
    left: Cell<usize>,
    unlimited: bool,
}

impl Printer {
    /// Prints `prefix: text`, unless the budget is spent (checked before
    /// any copy of `text` is made: a flood costs nothing once cut).
    fn line(&self, prefix: &str, text: &str) {
        if self.unlimited {
            return (self.out)(&strip_controls(&format!("{prefix}: {text}")));
        }
        let left = self.left.get();
        if left == usize::MAX {
            return;
        }
        let text = strip_controls(&format!("{prefix}: {text}"));
        if text.len() < left {
            self.left.set(left - text.len() - 1);
            (self.out)(&text);
        } else {
            // Once: a note, and nothing printed after it.
            self.left.set(usize::MAX);
            (self.out)("(print and debug output stops here: the script printed more than its limit of bytes)");
        }
    }
}

/// The data limits checked on the script's variables (0: no limit).
struct Sizes {
    array: usize,
    map: usize,
    string: usize,
    total: usize,
}

/// What [`EvalAltResult::ErrorDataTooLarge`] names when the total of
/// [`Sizes`] is exceeded.
pub(crate) const TOTAL_DATA: &str = "Data held by the script's variables";

/// Bytes counted per array element and map entry towards the total.
pub(crate) const SLOT_BYTES: usize = 16;

/// Whether `source` may divide: a `/` outside `//` comments and the
/// delimiters of `/* */` ones (one in a string counts too, harmlessly).
fn may_divide(source: &str) -> bool {
    source.lines().any(|line| {
        let code = line.split("//").next().unwrap_or("");
        code.replace("/*", "").replace("*/", "").contains('/')
    })
}

/// Errors when `v` holds more array elements, map entries or string bytes
/// than allowed, counting nested values in full; otherwise the bytes it
/// holds (strings, plus [`SLOT_BYTES`] per element and entry).
fn check_sizes(v: &Dynamic, limits: &Sizes) -> Result<usize, Box<EvalAltResult>> {
    let mut totals = (0, 0, 0);
    add_sizes(v, &mut totals, limits, 0)?;
    Ok(totals.2 + SLOT_BYTES * (totals.0 + totals.1))
}

fn add_sizes(
    v: &Dynamic,
    totals: &mut (usize, usize, usize),
    limits: &Sizes,
    depth: usize,
) -> Result<(), Box<EvalAltResult>> {
    let too_large = |what: &str| Box::new(EvalAltResult::ErrorDataTooLarge(what.to_string(), rhai::Position::NONE));
    // Rhai's own size checks recurse over nesting too; this only keeps a
    // pathological nest from taking the loader's stack.
    if depth > 10_000 {
        return Err(too_large("Nesting of arrays and maps"));
    }
    if let Ok(a) = v.as_array_ref() {
        totals.0 += a.len();
        if limits.array > 0 && totals.0 > limits.array {
            return Err(too_large("Size of array"));
        }
        for e in a.iter() {
            add_sizes(e, totals, limits, depth + 1)?;
        }
    } else if let Ok(m) = v.as_map_ref() {
        totals.1 += m.len();
        if limits.map > 0 && totals.1 > limits.map {
            return Err(too_large("Size of object map"));
        }
        for e in m.values() {
            add_sizes(e, totals, limits, depth + 1)?;
        }
    } else if let Some(s) = v.read_lock::<rhai::ImmutableString>() {
        totals.2 += s.len();
        if limits.string > 0 && totals.2 > limits.string {
            return Err(too_large("Length of string"));
        }
    }
    Ok(())
}

fn run(source: &str, name: &str, opts: &LoadOptions) -> Result<Loaded, SceneError> {
    let reg = registry();
    let out: crate::PrintFn = opts.print.clone().unwrap_or_else(|| Arc::new(|line: &str| eprintln!("{line}")));
    let paused = Rc::new(Cell::new(Duration::ZERO));
    let mut st = State::new(opts.limits.clone(), opts.params.clone());
    st.assets = Assets::new(opts, name, out.clone(), paused.clone());
    let state = Rc::new(RefCell::new(st));
    let mut engine = engine(&opts.limits, out, name, paused, may_divide(source));
    reg.register(&mut engine, state.clone());

    let mut ctx = ErrorContext { file: name, source, limits: &opts.limits, registry: reg, script_fns: Vec::new() };
    let ast = engine.compile(source).map_err(|e| ctx.parse(&e))?;
    ctx.script_fns = ast.iter_functions().map(|f| f.name.to_string()).collect();

    let value = match engine.eval_ast::<Dynamic>(&ast) {
        Ok(v) => v,
        Err(e) => match *e {
            EvalAltResult::Exit(v, _) => v,
            other => return Err(ctx.eval(other)),
        },
    };
    let shape = final_shape(value, source, name)?;
    let st = state.replace(State::new(Limits::default(), Vec::new()));

    // `--set` names the script never read are errors, not silently ignored.
    for (given, value) in &st.given {
        if !st.read.iter().any(|p| &p.name == given) {
            let names: Vec<&str> = st.read.iter().map(|p| p.name.as_str()).collect();
            let hint = match crate::suggest::closest(given, names.iter().copied()) {
                Some(s) => format!("; did you mean `{s}`?"),
                None => String::new(),
            };
            let list =
                if names.is_empty() { "it reads none".to_string() } else { format!("it reads: {}", names.join(", ")) };
            return Err(SceneError::new(
                ErrorKind::Param,
                name,
                format!("--set {given}={value}: the scene has no parameter `{given}`{hint} ({list})"),
            ));
        }
    }

    let camera_set = st.camera.is_some();
    let lights_set = !st.lights.is_empty();
    let scene = Scene {
        shape,
        camera: st.camera.unwrap_or_default(),
        lights: if lights_set { st.lights } else { default_lights() },
        settings: st.settings,
    };
    let (warnings, files) = (st.assets.warnings, st.assets.files);
    Ok(Loaded { scene, params: st.read, camera_set, lights_set, warnings, files })
}

/// The shape to render: the final value, which must be a shape (or an
/// array of shapes, taken as their union).
fn final_shape(value: Dynamic, source: &str, name: &str) -> Result<Shape, SceneError> {
    if let Some(s) = value.read_lock::<ShapeValue>() {
        return Ok(s.shape.clone());
    }
    if let Ok(a) = value.as_array_ref() {
        if !a.is_empty() && a.iter().all(|e| e.is::<ShapeValue>()) {
            return Ok(spheretrace_core::union(a.iter().map(|e| e.clone_cast::<ShapeValue>().shape)));
        }
    }
    let (line, col, text) = last_code_line(source);
    let message = if value.is_unit() {
        "the script must end with the shape to render, but its last statement has no value".to_string()
    } else {
        format!("the script must end with the shape to render, but its final value is {}", describe(&value))
    };
    let mut e = SceneError::new(ErrorKind::NotAShape, name, message);
    if line > 0 {
        e = e.at_line_col(source, line, col);
    }
    let help = if text.trim_start().starts_with("let ") || text.trim_end().ends_with(';') {
        "help: end the script with an expression that is a shape, without a `;`: e.g. `scene` after `let scene = ...;`"
    } else {
        "help: the last expression of the script is the shape to render, e.g. `sphere(1) | plane([0, 1, 0], -1)`"
    };
    Err(e.note(help))
}

/// The last line with code on it: (1-based line, column of its first
/// character, text); (0, 0, "") for an empty script.
fn last_code_line(source: &str) -> (usize, usize, &str) {
    for (i, line) in source.lines().enumerate().collect::<Vec<_>>().into_iter().rev() {
        let t = line.trim_start();
        if !t.is_empty() && !t.starts_with("//") {
            let col = line.chars().count() - t.chars().count() + 1;
            return (i + 1, col, line);
        }
    }
    (0, 0, "")
}
