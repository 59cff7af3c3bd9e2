//! Progress of long work on standard error, for the engine's users at its edge (the command
//! line's bakes, the bench's sweeps and reference runs): a bar where stderr is a terminal, else a
//! plain line every few seconds and one when the work is done, so that a CI log or a pipe shows
//! that the work is moving and how long it took. Standard output stays what a pipe reads.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::borrow::Cow;
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Seconds between two plain progress lines where stderr is not a terminal.
const PLAIN_LINE_INTERVAL: Duration = Duration::from_secs(5);

/// One piece of long work counted in `unit`s ("steps", "rays", "bakes"); shared by reference
/// between threads (`inc` from a parallel iterator).
pub struct Progress {
    /// What is being done, the start of every line ("bake", "reference", "sweep").
    what: String,
    unit: &'static str,
    /// The bar; hidden where stderr is not a terminal.
    bar: ProgressBar,
    started: Instant,
    /// Where stderr is not a terminal: when the last plain line was written, and whether the
    /// line of the finished work has been written.
    plain: Mutex<(Instant, bool)>,
}

impl Progress {
    /// Progress of `what`, `length` units long (None: not known yet, [`Progress::set_length`]).
    pub fn new(what: &str, unit: &'static str, length: Option<u64>) -> Progress {
        let target = if std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        };
        let bar = ProgressBar::with_draw_target(length, target);
        bar.set_style(
            ProgressStyle::with_template(&format!(
                "{{prefix}} {{bar:40}} {{pos}}/{{len}} {unit}, {{elapsed}} {{msg}}"
            ))
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_prefix(what.to_string());
        let now = Instant::now();
        Progress {
            what: what.to_string(),
            unit,
            bar,
            started: now,
            plain: Mutex::new((now, false)),
        }
    }

    /// How many units the work has.
    pub fn set_length(&self, length: u64) {
        self.bar.set_length(length);
    }

    /// What is being done now (a step's or a group's name), shown after the count.
    pub fn set_message(&self, message: impl Into<Cow<'static, str>>) {
        self.bar.set_message(message);
    }

    /// `position` units done.
    pub fn set_position(&self, position: u64) {
        self.bar.set_position(position);
        self.plain_line(false);
    }

    /// `delta` more units done.
    pub fn inc(&self, delta: u64) {
        self.bar.inc(delta);
        self.plain_line(false);
    }

    /// Runs `print` (lines on stdout) without tearing the bar.
    pub fn suspend<R>(&self, print: impl FnOnce() -> R) -> R {
        self.bar.suspend(print)
    }

    /// Removes the bar; where there is none, writes the last line unless the count's end
    /// already did.
    pub fn finish(self) {
        self.plain_line(true);
        self.bar.finish_and_clear();
    }

    /// Where stderr is not a terminal: a line when one is due (the interval passed, the count
    /// reached its length, or the work finished), at most one for the finished work.
    fn plain_line(&self, finishing: bool) {
        if !self.bar.is_hidden() {
            return;
        }
        let Ok(mut plain) = self.plain.lock() else {
            return;
        };
        let (last_line, finished_line) = &mut *plain;
        let position = self.bar.position();
        let length = self.bar.length();
        let complete = length.is_some_and(|length| position >= length);
        let due = (complete || finishing) && !*finished_line
            || !complete && last_line.elapsed() >= PLAIN_LINE_INTERVAL;
        if !due {
            return;
        }
        *last_line = Instant::now();
        *finished_line |= complete || finishing;
        let count = match length {
            Some(length) => format!("{position}/{length}"),
            None => position.to_string(),
        };
        let message = self.bar.message();
        let message = if message.is_empty() {
            String::new()
        } else {
            format!(" ({message})")
        };
        eprintln!(
            "{}: {count} {}, {:.1} s{message}",
            self.what,
            self.unit,
            self.started.elapsed().as_secs_f64()
        );
    }
}
