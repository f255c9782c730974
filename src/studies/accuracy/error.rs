//! Why a ladder could not be measured: what the options or the folder refuse before anything
//! runs, and the lower layers' errors with their own messages.

use super::runs::Packings;
use std::path::PathBuf;

/// Why the ladder could not be measured.
#[derive(Debug, thiserror::Error)]
pub enum AccuracyError {
    /// `seeds` is 0.
    #[error("--seeds must be at least 1")]
    NoSeeds,
    /// `steps` is 0, or the scene has none.
    #[error("--steps must be at least 1")]
    NoSteps,
    /// `--only` names a rung the ladder does not have.
    #[error("--only {name}: no such rung; the rungs are {}", known.join(", "))]
    UnknownRung {
        /// The name asked for.
        name: String,
        /// The ladder's rungs, in order.
        known: Vec<String>,
    },
    /// A rung could not be made or is refused.
    #[error(transparent)]
    Rung(#[from] RungError),
    /// Both `resume` and `force`.
    #[error("--resume and --force exclude each other")]
    ResumeAndForce,
    /// A finished run that would be overwritten unasked.
    #[error(
        "{}: a finished run; pass --resume to reuse the finished runs of the same settings, \
         or --force to run every rung again",
        .0.display()
    )]
    Finished(PathBuf),
    /// Resuming a folder whose runs stand on other packings.
    #[error(
        "{}: its runs were made with {found} packings, these would be {wanted}; {} \
         --own-packings, or use another --out",
        out.display(),
        if *wanted == Packings::Own { "drop" } else { "pass" }
    )]
    OtherPackings {
        /// The ladder's folder.
        out: PathBuf,
        /// How its runs' packings were made, as recorded.
        found: String,
        /// How these would be made.
        wanted: Packings,
    },
    /// The shared packing could not be restored.
    #[error("restoring the packing: {0}")]
    Restore(#[from] crate::sim::world::RestoreError),
    /// A run failed.
    #[error(transparent)]
    Run(#[from] crate::sim::run_state::RunError),
    /// A run folder could not be read back.
    #[error(transparent)]
    Record(#[from] crate::output::record_error::RecordError),
    /// A file could not be written whole.
    #[error(transparent)]
    Write(#[from] crate::output::atomic::WriteError),
    /// A rung has no run to analyse.
    #[error("no run")]
    NoRun,
    /// An ensemble's folder holds no finished run.
    #[error("{}: no finished run (a folder with run.ron) in it or below it", .0.display())]
    NoRunIn(PathBuf),
    /// An ensemble of another intruder than the reference's.
    #[error(
        "{}: its runs have an intruder of width {width} d_g, the reference's {reference_width} d_g",
        dir.display()
    )]
    OtherGeometry {
        /// The ensemble's folder.
        dir: PathBuf,
        /// Its intruder's width, `d_g`.
        width: f64,
        /// The reference's, `d_g`.
        reference_width: f64,
    },
    /// The output folder could not be made.
    #[error("{}: cannot create the folder: {reason}", dir.display())]
    Folder {
        /// The folder.
        dir: PathBuf,
        /// What the system said.
        reason: String,
    },
    /// A rung's runs do not make an ensemble.
    #[error(transparent)]
    Ensemble(#[from] crate::analysis::ensemble::EnsembleError),
    /// The figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
}

/// Why a rung of one's own could not be made, or a rung is refused before anything runs.
#[derive(Debug, thiserror::Error)]
pub enum RungError {
    /// A setting of `--rung` is not a solver field or not a value it takes.
    #[error("--rung {text}: {reason}")]
    Setting {
        /// The rung as given.
        text: String,
        /// Why (the scene fields' own message).
        reason: String,
    },
    /// A rung of one's own with the settings of a rung already chosen.
    #[error("--rung {text}: the same settings as the rung {same}")]
    Repeats {
        /// The rung as given.
        text: String,
        /// The rung with the same settings.
        same: String,
    },
    /// A rung whose settings the scene's validation refuses.
    #[error("rung {name}: {reason}")]
    Invalid {
        /// The rung.
        name: String,
        /// The field the validation refused.
        reason: crate::input::validate::Invalid,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_refusals_read_as_before() {
        let e = AccuracyError::UnknownRung {
            name: "nope".into(),
            known: vec!["reference".into(), "default".into()],
        };
        assert_eq!(
            e.to_string(),
            "--only nope: no such rung; the rungs are reference, default"
        );
        assert_eq!(
            AccuracyError::Finished("acc/reference/seed-1".into()).to_string(),
            "acc/reference/seed-1: a finished run; pass --resume to reuse the finished runs of \
             the same settings, or --force to run every rung again"
        );
        let other = |wanted| AccuracyError::OtherPackings {
            out: "acc".into(),
            found: "shared".into(),
            wanted,
        };
        assert_eq!(
            other(Packings::Own).to_string(),
            "acc: its runs were made with shared packings, these would be own; drop \
             --own-packings, or use another --out"
        );
        assert!(other(Packings::Shared)
            .to_string()
            .contains("these would be shared; pass --own-packings"));
        let repeats = RungError::Repeats {
            text: "sleep_velocity=2.0".into(),
            same: "default".into(),
        };
        assert_eq!(
            AccuracyError::from(repeats).to_string(),
            "--rung sleep_velocity=2.0: the same settings as the rung default"
        );
        assert_eq!(
            AccuracyError::ResumeAndForce.to_string(),
            "--resume and --force exclude each other"
        );
    }
}
