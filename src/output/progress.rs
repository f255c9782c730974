//! The one progress-bar factory: every long piece of work (a packing, the steps of a run,
//! an ensemble, the analysis of runs, pictures of a run) reports through a bar made here.

use indicatif::{ProgressBar, ProgressStyle};

/// How long work reports its progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    /// Progress bars on the terminal.
    Bars,
    /// One line per step on stderr, for logs of batch jobs (no terminal control codes).
    Lines,
    /// Nothing (tests, ensembles that report per run).
    Quiet,
}

impl Progress {
    /// Bars when `show`, else nothing.
    pub fn bars_if(show: bool) -> Progress {
        if show {
            Progress::Bars
        } else {
            Progress::Quiet
        }
    }
}

/// A progress bar of `len` items drawn with the indicatif `template` (e.g. `"steps
/// [{bar:40}] {pos}/{len}"`); hidden unless `progress` is [`Progress::Bars`].
pub fn bar(progress: Progress, len: u64, template: &str) -> ProgressBar {
    match progress {
        Progress::Quiet | Progress::Lines => ProgressBar::hidden(),
        Progress::Bars => {
            let b = ProgressBar::new(len);
            b.set_style(
                ProgressStyle::with_template(template)
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            b
        }
    }
}
