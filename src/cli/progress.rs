//! Progress of the command line's bakes, exports and imports on standard error
//! ([`crate::progress`]: a bar on a terminal, else a plain line every few seconds and one at the
//! end), fed by the bake's steps and the table files.

use crate::bake::BakeProgress;
use crate::lut::files::FileProgress;
use crate::progress::Progress;

/// Progress of one bake, fed by [`crate::bake::Baker::bake_observed`] and its callers.
pub struct BakeBar {
    progress: Progress,
}

impl BakeBar {
    /// A bar (or plain lines) for the bake named `what`.
    pub fn new(what: &str) -> BakeBar {
        BakeBar {
            progress: Progress::new(what, "steps", None),
        }
    }

    /// Shows the step that just finished.
    pub fn observe(&mut self, progress: BakeProgress<'_>) {
        self.progress.set_length(progress.total as u64);
        self.progress.set_message(progress.run.node.clone());
        self.progress.set_position(progress.done as u64);
    }

    /// Runs `print` (lines on stdout) without tearing the bar.
    pub fn suspend<R>(&self, print: impl FnOnce() -> R) -> R {
        self.progress.suspend(print)
    }

    /// Removes the bar; the plain lines stay.
    pub fn finish(self) {
        self.progress.finish();
    }
}

/// Progress of a table set's files written or read ("export", "import", "cache").
pub struct FileBar {
    progress: Progress,
}

impl FileBar {
    /// A bar (or plain lines) for the files of `what`.
    pub fn new(what: &str) -> FileBar {
        FileBar {
            progress: Progress::new(what, "tables", None),
        }
    }

    /// Shows the table file just written or read.
    pub fn observe(&self, file: FileProgress<'_>) {
        self.progress.set_length(file.count as u64);
        self.progress.set_message(format!(
            "{}, {:.1} MiB",
            file.table,
            crate::units::mebibytes(file.bytes)
        ));
        self.progress.set_position(file.done as u64);
    }

    /// Removes the bar; the plain lines stay.
    pub fn finish(self) {
        self.progress.finish();
    }
}
