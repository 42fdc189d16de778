//! The `spheretrace` command: a thin binary over spheretrace-render.
//!
//! The command line is parsed by clap into [`lowargs::LowArgs`], then
//! validated into [`hiargs::HiArgs`] (scene loaded, options within limits,
//! output paths writable) before anything is rendered. Every failure is
//! reported as one line, `spheretrace: error: ` followed by the whole
//! error chain, with a non-zero exit code, the same for every subcommand:
//! 2 for a user error (a bad command line, scene script, or input file:
//! mesh, grid, points), 1 for a failure of the run itself (a file that
//! cannot be written, a render that fails).

mod bake_cmd;
mod bench_cmd;
mod diagram_cmd;
mod eval_cmd;
mod hiargs;
mod lowargs;
mod mesh_cmd;
mod progress;
mod render_cmd;
mod report;
mod scene_arg;

use std::io::{self, Write};
use std::process::ExitCode;

use clap::Parser;

use crate::hiargs::HiArgs;
use crate::lowargs::LowArgs;

fn main() -> ExitCode {
    install_panic_hook();
    install_signal_cleanup();
    let low = match LowArgs::try_parse() {
        Ok(low) => low,
        Err(err) => return clap_error(err),
    };
    let hi = match HiArgs::from_low(low) {
        Ok(hi) => hi,
        Err(err) => {
            print_error(&err);
            return ExitCode::from(2);
        }
    };
    match run(hi) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) if is_broken_pipe(&err) => ExitCode::SUCCESS,
        Err(err) => {
            print_error(&err);
            ExitCode::from(if is_user_error(&err) { 2 } else { 1 })
        }
    }
}

/// A problem with what the user gave (found while running, e.g. in the
/// contents of an input file): exit code 2.
#[derive(Debug)]
pub struct UserError(pub String);

impl std::fmt::Display for UserError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UserError {}

/// Whether a failure while running comes from the user's input: a scene
/// script, a [`UserError`], or a field error about an input's contents
/// (not an I/O failure).
fn is_user_error(err: &anyhow::Error) -> bool {
    err.chain().any(|e| {
        e.is::<scene_arg::ScriptError>()
            || e.is::<UserError>()
            || e.downcast_ref::<spheretrace_field::FieldError>()
                .is_some_and(|f| !matches!(f, spheretrace_field::FieldError::Io { .. }))
    })
}

fn run(hi: HiArgs) -> anyhow::Result<()> {
    match hi {
        HiArgs::Render(job) => render_cmd::run(&job),
        HiArgs::Scenes => {
            let mut out = io::stdout().lock();
            for name in scene_arg::builtin_names() {
                writeln!(out, "{name}")?;
            }
            Ok(out.flush()?)
        }
        HiArgs::Bench(job) => {
            let mut out = io::stdout().lock();
            bench_cmd::run(&job, &mut out)?;
            Ok(out.flush()?)
        }
        HiArgs::Eval(job) => eval_cmd::run(&job),
        HiArgs::Bake(job) => bake_cmd::bake(&job),
        HiArgs::Import(job) => bake_cmd::import(&job),
        HiArgs::Mesh(job) => mesh_cmd::run(&job),
        HiArgs::Diagram(job) => {
            let mut out = io::stdout().lock();
            diagram_cmd::run(&job, &mut out)?;
            Ok(out.flush()?)
        }
        HiArgs::Check(job) => {
            let report = spheretrace_scene::check_loaded(&job.scene, &job.load_warnings);
            let mut out = io::stdout().lock();
            writeln!(out, "scene: {}", job.scene_name)?;
            let text = report.to_string();
            writeln!(out, "{}", text.trim_end())?;
            Ok(out.flush()?)
        }
    }
}

/// `spheretrace: error: a: b: c` on one line; a scene-script error keeps
/// its own lines (location, the offending source line and a caret).
pub(crate) fn print_error(err: &anyhow::Error) {
    if let Some(script) = err.chain().find_map(|e| e.downcast_ref::<scene_arg::ScriptError>()) {
        let text = script.to_string();
        eprintln!("spheretrace: error: {}", text.trim_end().strip_prefix("error: ").unwrap_or(&text));
        return;
    }
    eprintln!("spheretrace: error: {}", one_line(&format!("{err:#}")));
}

/// Joins the lines of a message, so that every error is one line.
fn one_line(msg: &str) -> String {
    join_lines(msg.lines())
}

/// Joins trimmed, non-empty lines with "; ", or with a space after a line
/// that ends in ':' (a list follows).
fn join_lines<'a>(lines: impl Iterator<Item = &'a str>) -> String {
    let mut out = String::new();
    for line in lines.map(str::trim).filter(|l| !l.is_empty()) {
        if !out.is_empty() {
            out.push_str(if out.ends_with(':') { " " } else { "; " });
        }
        out.push_str(line);
    }
    out
}

/// Help and version go to stdout with success; real parse errors become
/// one line (clap's message and its tip, without the usage block).
fn clap_error(err: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    match err.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            // Printing can only fail on a closed stdout; nothing to report then.
            let _ = err.print();
            ExitCode::SUCCESS
        }
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let _ = err.print();
            ExitCode::from(2)
        }
        _ => {
            let text = err.render().to_string();
            let msg = join_lines(
                text.lines()
                    .map(str::trim)
                    .filter(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
                    .map(|l| l.strip_prefix("error: ").unwrap_or(l)),
            );
            eprintln!("spheretrace: error: {msg} (see '{}')", help_command());
            ExitCode::from(2)
        }
    }
}

/// `spheretrace SUBCOMMAND --help` for the subcommand on the command line,
/// or `spheretrace --help` when there is none.
fn help_command() -> String {
    let cmd = <LowArgs as clap::CommandFactory>::command();
    match std::env::args().skip(1).find(|a| !a.starts_with('-')) {
        Some(sub) if cmd.find_subcommand(&sub).is_some() => format!("spheretrace {sub} --help"),
        _ => "spheretrace --help".to_string(),
    }
}

fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|e| e.downcast_ref::<io::Error>().is_some_and(|e| e.kind() == io::ErrorKind::BrokenPipe))
}

/// The exit code after SIGINT, SIGTERM or SIGHUP (128 + SIGINT, as shells
/// report an interrupted command).
const INTERRUPTED: i32 = 130;

/// On SIGINT, SIGTERM or SIGHUP, the output files being written are
/// removed before exiting, so an interrupted run leaves no temporaries
/// (see `spheretrace_files::output`).
fn install_signal_cleanup() {
    // Without a handler the signal still ends the process, as before.
    let _ = ctrlc::set_handler(|| {
        spheretrace_files::output::remove_live_temporaries();
        std::process::exit(INTERRUPTED);
    });
}

/// A panic is a bug, but it still gets the one-line error format rather
/// than a backtrace dump.
fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown cause".to_string());
        let at = info.location().map(|l| format!(" at {}:{}", l.file(), l.line())).unwrap_or_default();
        eprintln!("spheretrace: error: internal error (a bug): {}{at}", one_line(&msg));
    }));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn input_problems_are_user_errors_and_io_failures_are_not() {
        let io = anyhow::Error::new(spheretrace_field::FieldError::Io {
            path: "out.npy".into(),
            source: io::Error::other("disk full"),
        });
        assert!(!is_user_error(&io.context("cannot write")));
        let parse = spheretrace_field::FieldError::MeshParse { path: "m.obj".into(), reason: "line 3".into() };
        assert!(is_user_error(&anyhow::Error::new(parse).context("cannot import")));
        assert!(is_user_error(&anyhow::Error::new(UserError("bad points".into()))));
        assert!(!is_user_error(&anyhow::anyhow!("rendering failed")));
    }
}
