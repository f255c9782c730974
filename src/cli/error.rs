//! The one error type of the command line: every lower layer's error converts into it, and
//! its message is the line `intruder` prints after `error: `.

use std::path::PathBuf;

/// Why a command failed. The lower layers' errors keep their own messages.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A scene could not be read or is not valid.
    #[error(transparent)]
    Scene(#[from] crate::input::scene::SceneError),
    /// A run could not be made.
    #[error(transparent)]
    Run(#[from] crate::sim::run_state::RunError),
    /// A run folder could not be read or written.
    #[error(transparent)]
    Record(#[from] crate::output::record_error::RecordError),
    /// A file could not be written whole.
    #[error(transparent)]
    Write(#[from] crate::output::atomic::WriteError),
    /// `figures` could not do its work.
    #[error(transparent)]
    Figures(#[from] crate::figures::FiguresError),
    /// A snapshot, animation or export could not be made.
    #[error(transparent)]
    Seeing(#[from] crate::render::SeeingError),
    /// The accuracy ladder could not be measured.
    #[error(transparent)]
    Accuracy(#[from] crate::studies::accuracy::AccuracyError),
    /// The scenes of a sweep could not be derived from the base scene.
    #[error("{}: {source}", scene.display())]
    Sweep {
        /// The base scene file.
        scene: PathBuf,
        /// Why.
        source: crate::studies::sweep::SweepError,
    },
    /// A contact-dynamics run could not be made.
    #[error(transparent)]
    ContactDynamics(#[from] crate::contact_dynamics::CdError),
    /// Experimental tracks could not be imported.
    #[error(transparent)]
    Import(#[from] crate::import::ImportError),
    /// A value could not be written as RON.
    #[error(transparent)]
    Ron(#[from] ron::Error),
    /// A folder could not be made.
    #[error("{}: {source}", path.display())]
    Io {
        /// The folder.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// An option's value that clap accepts but the command does not, e.g. `--bin 0`.
    #[error("{option} {value}: {reason}")]
    Value {
        /// The option, e.g. `--bin`.
        option: &'static str,
        /// Its value as given.
        value: String,
        /// What it must be.
        reason: &'static str,
    },
    /// A file that `new` would overwrite.
    #[error("{}: already exists; pass --force to overwrite it", .0.display())]
    Exists(PathBuf),
    /// A lone run whose steps (or packing) did not all reach rest.
    #[error(
        "{}: {unsettled} of {steps} steps (and {} packing) did not reach rest within \
         solver.max_substeps{}; see steps.csv",
        dir.display(),
        if *packing_settled { "not the" } else { "the" },
        crate::sim::packing::lost_discs_in_words(escaped)
            .map(|words| format!("; {words}"))
            .unwrap_or_default()
    )]
    Unsettled {
        /// The run folder.
        dir: PathBuf,
        /// Steps that did not reach rest.
        unsettled: usize,
        /// Steps of the run.
        steps: usize,
        /// Whether the packing reached rest.
        packing_settled: bool,
        /// The discs of state 0 outside the cell (by their index), if any.
        escaped: Vec<usize>,
    },
    /// Runs of an ensemble or a sweep failed (each was reported as it ended).
    #[error("{failed} of {total} runs failed (see above)")]
    RunsFailed {
        /// Runs that failed.
        failed: usize,
        /// Runs in all.
        total: usize,
    },
    /// Runs that `figures` skipped (each was reported).
    #[error("{0} run(s) could not be analysed (see above); the others were")]
    Unanalysed(usize),
    /// Two runs of one ensemble would write the same run folder.
    #[error("{first} and {second} would both run into {}: give one of them another name", .dir.display())]
    Clash {
        /// What makes the first run (its scene file, or the sweep's value).
        first: String,
        /// What makes the second.
        second: String,
        /// The run folder they share.
        dir: PathBuf,
    },
    /// An option's path that is not what the option needs (`--out FILE`).
    #[error("{option} {}: {reason}", .path.display())]
    Path {
        /// The option, e.g. `--out`.
        option: &'static str,
        /// The path as given.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A message from a layer that reports errors as text (the fit region of `figures`).
    #[error("{0}")]
    Message(String),
}

impl From<String> for CliError {
    fn from(message: String) -> CliError {
        CliError::Message(message)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cli_own_messages_read_as_before() {
        let unsettled = |packing_settled| CliError::Unsettled {
            dir: "out/small/seed-1".into(),
            unsettled: 2,
            steps: 40,
            packing_settled,
            escaped: vec![],
        };
        assert_eq!(
            unsettled(true).to_string(),
            "out/small/seed-1: 2 of 40 steps (and not the packing) did not reach rest within \
             solver.max_substeps; see steps.csv"
        );
        assert!(unsettled(false).to_string().contains("(and the packing)"));
        let lost = CliError::Unsettled {
            dir: "out/small/seed-1".into(),
            unsettled: 2,
            steps: 40,
            packing_settled: false,
            escaped: vec![438, 440],
        };
        assert!(
            lost.to_string().contains(
                "max_substeps; 2 discs of state 0 have left the cell, the first of them disc 438; see"
            ),
            "{lost}"
        );
        let failed = CliError::RunsFailed {
            failed: 1,
            total: 4,
        };
        assert_eq!(failed.to_string(), "1 of 4 runs failed (see above)");
        let bin = CliError::Value {
            option: "--bin",
            value: 0.0_f64.to_string(),
            reason: "must be a length > 0 (d_g)",
        };
        assert_eq!(bin.to_string(), "--bin 0: must be a length > 0 (d_g)");
        assert_eq!(
            CliError::Exists("a.ron".into()).to_string(),
            "a.ron: already exists; pass --force to overwrite it"
        );
    }
}
