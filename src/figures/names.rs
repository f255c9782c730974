//! Each width as the figures draw it ([`Drawn`]): its ensemble, its results, and its
//! names in legends and file names (its width, or its scene when several ensembles share
//! the width, its group first), made once for every family of figures.

use super::summary::width_label;
use crate::analysis::ensemble::Ensemble;
use crate::analysis::results::{Results, WidthResults};

/// One width as the figures draw it.
pub(super) struct Drawn<'a> {
    /// Its runs, gathered.
    pub(super) ensemble: &'a Ensemble,
    /// Its results, as `results.ron` holds them.
    pub(super) results: &'a WidthResults,
    /// Its label in legends.
    pub(super) label: String,
    /// Its label in titles: with the unit on a width (`D = 2.5 d_g`; a scene name stays as
    /// it is).
    pub(super) heading: String,
    /// Its tag in file names.
    pub(super) tag: String,
    /// Whether its data are drawn as lines.
    pub(super) line: bool,
}

impl Drawn<'_> {
    /// The headline fit's amplitude and diffusion length, as `results` holds them (`None`:
    /// the model could not be fitted).
    pub(super) fn model(&self) -> Option<(f64, f64)> {
        let r = self.results;
        r.fits
            .iter()
            .find(|f| f.region == r.fit_region)
            .filter(|f| f.points > 0)
            .map(|_| (r.gamma_0.value, r.d_p.value))
    }
}

/// Every width of `ensembles` with its results (in the same order) and its names.
pub(super) fn drawn<'a>(ensembles: &'a [Ensemble], results: &'a Results) -> Vec<Drawn<'a>> {
    ensembles
        .iter()
        .zip(&results.widths)
        .map(|(e, r)| {
            let label = label_of(ensembles, e);
            let heading = if label.ends_with(&format!("D = {}", width_label(e.width))) {
                format!("{label} d_g")
            } else {
                label.clone()
            };
            Drawn {
                ensemble: e,
                results: r,
                label,
                heading,
                tag: tag_of(ensembles, e),
                line: as_line(ensembles, e),
            }
        })
        .collect()
}

/// Width key that sorts and compares exactly (the scene's `D` in thousandths of `d_g`).
pub(super) fn width_key(d: f64) -> i64 {
    (d * 1000.0).round() as i64
}

/// Legend label of an ensemble: its width, or its scene name when several ensembles share
/// the width (a sweep over another field).
fn label_of(ensembles: &[Ensemble], e: &Ensemble) -> String {
    let shared = ensembles
        .iter()
        .filter(|o| o.group == e.group && width_key(o.width) == width_key(e.width))
        .count()
        > 1;
    let name = if shared {
        e.scene_name.clone()
    } else {
        format!("D = {}", width_label(e.width))
    };
    match &e.group {
        Some(g) => format!("{g}: {name}"),
        None => name,
    }
}

/// Whether an ensemble's data are drawn as lines: simulations beside an experiment, as
/// the study draws them (lines for the simulation, markers for the experiment).
fn as_line(ensembles: &[Ensemble], e: &Ensemble) -> bool {
    !e.experiment && ensembles.iter().any(|o| o.experiment)
}

/// File-name tag of an ensemble: its width, its scene name when the width is shared, and
/// its group first when the runs were grouped.
fn tag_of(ensembles: &[Ensemble], e: &Ensemble) -> String {
    let d = width_label(e.width);
    let tag = if ensembles
        .iter()
        .filter(|o| o.group == e.group && width_key(o.width) == width_key(e.width))
        .count()
        > 1
    {
        format!("D{d}-{}", e.scene_name)
    } else {
        format!("D{d}")
    };
    match &e.group {
        Some(g) => format!("{g}-{tag}"),
        None => tag,
    }
}
