//! Progress of the command line's long waits, on standard error (standard output stays what a
//! pipe reads): a bar where stderr is a terminal, else a plain line every few seconds and one
//! at the end, so a CI log shows that a bake is moving and how long it took.

use crate::bake::BakeProgress;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Seconds between two plain progress lines where stderr is not a terminal.
const PLAIN_LINE_INTERVAL: Duration = Duration::from_secs(5);

/// Progress of one bake, fed by [`crate::bake::Baker::bake_observed`] and its callers.
pub struct BakeBar {
    /// What is being baked, for the lines ("bake", "fast tables", …).
    what: String,
    /// The bar; hidden where stderr is not a terminal.
    bar: ProgressBar,
    started: Instant,
    /// When the last plain line was written (no bar).
    last_line: Instant,
}

impl BakeBar {
    /// A bar (or plain lines) for the bake named `what`.
    pub fn new(what: &str) -> BakeBar {
        let target = if std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        };
        let bar = ProgressBar::with_draw_target(None, target);
        bar.set_style(
            ProgressStyle::with_template("{prefix} {bar:30} {pos}/{len} steps, {elapsed} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_prefix(what.to_string());
        let now = Instant::now();
        BakeBar {
            what: what.to_string(),
            bar,
            started: now,
            last_line: now,
        }
    }

    /// Shows the step that just finished.
    pub fn observe(&mut self, progress: BakeProgress<'_>) {
        self.bar.set_length(progress.total as u64);
        self.bar.set_position(progress.done as u64);
        self.bar.set_message(progress.run.node.clone());
        let finished = progress.done == progress.total;
        if self.bar.is_hidden() && (finished || self.last_line.elapsed() >= PLAIN_LINE_INTERVAL) {
            self.last_line = Instant::now();
            eprintln!(
                "{}: {}/{} steps, {:.1} s ({})",
                self.what,
                progress.done,
                progress.total,
                self.started.elapsed().as_secs_f64(),
                progress.run.node
            );
        }
    }

    /// Runs `print` (lines on stdout) without tearing the bar.
    pub fn suspend<R>(&self, print: impl FnOnce() -> R) -> R {
        self.bar.suspend(print)
    }

    /// Removes the bar; the plain lines stay.
    pub fn finish(self) {
        self.bar.finish_and_clear();
    }
}
