//! The progress bar: drawn on stderr only when stderr is a terminal and
//! `--quiet` is not given, so that logs and pipes get no control codes.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Tracks `render()`'s `(tiles_done, tiles_total)` callbacks.
pub struct Progress {
    bar: Option<ProgressBar>,
    /// The highest `done` seen: callbacks come from worker threads and may
    /// arrive out of order, and the bar must not step back.
    done: AtomicU64,
}

impl Progress {
    pub fn new(quiet: bool) -> Progress {
        Progress::labelled(quiet, "rendering", "tiles")
    }

    /// A bar that reads `{what} [bar] done/total {unit}`.
    pub fn labelled(quiet: bool, what: &str, unit: &str) -> Progress {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
            let template = format!("{what} {{bar:40}} {{pos}}/{{len}} {unit}, {{elapsed}} (eta {{eta}})");
            let style = ProgressStyle::with_template(&template).unwrap_or_else(|_| ProgressStyle::default_bar());
            bar.set_style(style);
            bar
        });
        Progress { bar, done: AtomicU64::new(0) }
    }

    /// The callback for `render()`.
    pub fn update(&self, done: u64, total: u64) {
        if let Some(bar) = &self.bar {
            let done = self.done.fetch_max(done, Ordering::Relaxed).max(done);
            bar.set_length(total);
            bar.set_position(done);
        }
    }

    /// Removes the bar, so that the summary line stands alone.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

impl Drop for Progress {
    /// A failed render must not leave a half-drawn bar behind.
    fn drop(&mut self) {
        self.finish();
    }
}
