//! A sweep's summary: every fitted quantity against the swept value, and where it steps.

use crate::analysis::avalanches::change_point::fit_step;
use crate::analysis::results::Results;
use crate::output::sweep_record::Sweep;
use serde::Serialize;
use std::path::Path;

/// The axis label of a swept field: its path and, where it has one, its unit.
pub fn field_label(field: &str) -> String {
    let unit = match field {
        "intruder.width"
        | "intruder.tip_height"
        | "intruder.step"
        | "cell.width"
        | "cell.height"
        | "discs.small_diameter"
        | "discs.large_diameter"
        | "lids.thickness" => "d_g",
        "lids.weight" => "× the discs' weight",
        "discs.density" => "kg/m³",
        "solver.dt" | "solver.sleep_time" => "s",
        "solver.contact_frequency" | "solver.static_contact_frequency" => "Hz",
        "solver.sleep_velocity" | "solver.max_corrective_velocity" | "packing.press_speed" => {
            "d_g/s"
        }
        "packing.tilt_time" => "s",
        _ => return field.to_string(),
    };
    format!("{field} ({unit})")
}

/// Bootstrap refits of a change point.
pub const CHANGE_POINT_RESAMPLES: usize = 2000;

/// Where one fitted quantity steps along the swept field ([`crate::analysis::avalanches::change_point::StepChange`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChangePoint {
    /// The quantity (`alpha`).
    pub quantity: String,
    /// The swept field.
    pub field: String,
    /// The change point, in units of the swept field.
    pub location: f64,
    /// 16th percentile of the bootstrapped change points.
    pub location_low: f64,
    /// 84th percentile of the bootstrapped change points.
    pub location_high: f64,
    /// The plateau below the change point.
    pub below: f64,
    /// Its error.
    pub below_error: f64,
    /// The plateau above the change point.
    pub above: f64,
    /// Its error.
    pub above_error: f64,
    /// Chi-square of the step.
    pub chi2_step: f64,
    /// Chi-square of one plateau over every point (no change).
    pub chi2_flat: f64,
    /// Swept values with a usable estimate.
    pub points: usize,
}

impl std::fmt::Display for ChangePoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} steps at {} = {:.2} (16-84%: {:.2}-{:.2}): {:.3} ± {:.3} below, {:.3} ± {:.3} above; \
             chi2 {:.1} for the step against {:.1} for none, {} points",
            self.quantity,
            self.field,
            self.location,
            self.location_low,
            self.location_high,
            self.below,
            self.below_error,
            self.above,
            self.above_error,
            self.chi2_step,
            self.chi2_flat,
            self.points
        )
    }
}

/// What [`summary_figures`] made.
#[derive(Debug, Clone, Default)]
pub struct SweepSummary {
    /// Figures written.
    pub written: Vec<std::path::PathBuf>,
    /// The change point of the tail exponent, where one could be fitted.
    pub change_points: Vec<ChangePoint>,
    /// Why nothing was drawn against the swept field, when its values are not numbers.
    pub note: Option<String>,
}

/// Draws every fitted quantity of a sweep against the first swept field (one curve; with
/// several fields, the points of every combination at their first-field value). For the
/// quantities with errors (`gamma_0`, `D_p`, the tail exponent) it fits the step between two
/// plateaus ([`crate::analysis::avalanches::change_point`]) and draws it; the caller writes the change
/// points (`figures` puts them in `sweep_change_points.csv`).
pub fn summary_figures(
    sweep: &Sweep,
    results: &Results,
    out: &Path,
) -> Result<SweepSummary, String> {
    let Some(axis) = sweep.axes.first() else {
        return Ok(SweepSummary::default());
    };
    let numbers = sweep
        .points
        .iter()
        .any(|p| p.values[0].parse::<f64>().is_ok());
    if !numbers && !sweep.points.is_empty() {
        let values: Vec<&str> = sweep.points.iter().map(|p| p.values[0].as_str()).collect();
        return Ok(SweepSummary {
            note: Some(format!(
                "sweep_*.png: the swept field `{}` takes values that are not numbers \
                 ({}); each value's ensemble has its own figures and its line in results.ron, \
                 and `intruder compare` tabulates them side by side",
                axis.field,
                values.join(", ")
            )),
            ..SweepSummary::default()
        });
    }
    let mut rows: Vec<(f64, &crate::analysis::results::WidthResults)> = Vec::new();
    for p in &sweep.points {
        let Some(r) = results.widths.iter().find(|r| r.scene == p.scene) else {
            continue;
        };
        let Ok(x) = p.values[0].parse::<f64>() else {
            continue;
        };
        rows.push((x, r));
    }
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    type Quantity = fn(&crate::analysis::results::WidthResults) -> (f64, f64);
    let quantities: [(&str, &str, &str, Quantity); 6] = [
        ("gamma0", "γ₀ (d_g)", "Kinematic model amplitude", |r| {
            (r.gamma_0.value, r.gamma_0.error)
        }),
        ("Dp", "D_p (d_g)", "Kinematic model diffusion length", |r| {
            (r.d_p.value, r.d_p.error)
        }),
        ("alpha", "α", "Avalanche-size tail exponent", |r| {
            (r.avalanche_tail.alpha, r.avalanche_tail.error)
        }),
        (
            "arch_share",
            "share of states with an arch",
            "Arches",
            |r| {
                (
                    r.arches.share_of_states.value,
                    r.arches.share_of_states.error,
                )
            },
        ),
        (
            "waiting_mean_llr",
            "log-likelihood ratio (> 0: power law)",
            "Waiting times above <N_A>",
            |r| (r.waiting_above_mean.log_likelihood_ratio, f64::NAN),
        ),
        (
            "waiting_50_llr",
            "log-likelihood ratio (> 0: power law)",
            "Waiting times above 50",
            |r| (r.waiting_above_50.log_likelihood_ratio, f64::NAN),
        ),
    ];
    let mut written = Vec::new();
    let mut change_points = Vec::new();
    let mut alpha_step = None;
    for (name, y_label, title, get) in quantities {
        let points: Vec<(f64, f64, f64)> = rows
            .iter()
            .map(|(x, r)| {
                let (v, e) = get(r);
                (*x, v, e)
            })
            .collect();
        // Only the tail exponent is expected to jump (where arches take over); gamma_0 and
        // D_p vary smoothly with the width, and a step would misdescribe them.
        let step = if name == "alpha" {
            fit_step(&points, CHANGE_POINT_RESAMPLES, 1)
        } else {
            None
        };
        if let Some(s) = &step {
            change_points.push(ChangePoint {
                quantity: name.to_string(),
                field: axis.field.clone(),
                location: s.location,
                location_low: s.location_low,
                location_high: s.location_high,
                below: s.below.0,
                below_error: s.below.1,
                above: s.above.0,
                above_error: s.above.1,
                chi2_step: s.chi2_step,
                chi2_flat: s.chi2_flat,
                points: s.points,
            });
        }
        let path = out.join(format!("sweep_{name}.png"));
        match crate::plot::scatter::parameter_vs(
            &path,
            &format!("{title} against {}", axis.field),
            &field_label(&axis.field),
            y_label,
            &points,
            step.as_ref(),
            None,
        ) {
            Ok(()) => written.push(path),
            Err(crate::plot::PlotError::NoData { .. }) => {}
            Err(e) => return Err(e.to_string()),
        }
        if name == "alpha" {
            alpha_step = step;
        }
    }
    // The exponent with its step and the arches on one figure, the study's figure 4c.
    let alpha: Vec<(f64, f64, f64)> = rows
        .iter()
        .map(|(x, r)| (*x, r.avalanche_tail.alpha, r.avalanche_tail.error))
        .collect();
    let arches: Vec<(f64, f64, f64)> = rows
        .iter()
        .map(|(x, r)| {
            let s = &r.arches.share_of_states;
            (*x, s.value, s.error)
        })
        .collect();
    let path = out.join("sweep_alpha_arches.png");
    match crate::plot::scatter::parameter_vs(
        &path,
        &format!("Tail exponent and arches against {}", axis.field),
        &field_label(&axis.field),
        "tail exponent α",
        &alpha,
        alpha_step.as_ref(),
        Some(crate::plot::scatter::Share {
            label: "share of states with an arch",
            points: &arches,
        }),
    ) {
        Ok(()) => written.push(path),
        Err(crate::plot::PlotError::NoData { .. }) => {}
        Err(e) => return Err(e.to_string()),
    }
    Ok(SweepSummary {
        written,
        change_points,
        note: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::sweep_record::{Axis, Point};

    fn sweep_of(field: &str, values: &[&str]) -> Sweep {
        Sweep {
            base: "d10".into(),
            axes: vec![Axis {
                field: field.into(),
                values: values.iter().map(|v| v.to_string()).collect(),
            }],
            points: values
                .iter()
                .map(|v| Point {
                    scene: format!("d10-{v}"),
                    values: vec![v.to_string()],
                })
                .collect(),
        }
    }

    /// A sweep over protocols has nothing to draw against: `figures` says why, naming the
    /// field and its values. A numeric sweep whose runs all failed is not said to be one.
    #[test]
    fn a_sweep_of_words_is_said_to_have_no_axis() {
        let out = tempfile::tempdir().unwrap();
        let none = Results { widths: vec![] };
        let words = sweep_of("packing.protocol", &["Rain", "Tilt"]);
        let summary = summary_figures(&words, &none, out.path()).unwrap();
        let note = summary
            .note
            .expect("a note for values that are not numbers");
        assert!(
            note.contains("`packing.protocol`") && note.contains("(Rain, Tilt)"),
            "{note}"
        );
        assert!(summary.written.is_empty());
        let numbers = sweep_of("packing.press_speed", &["5", "10"]);
        let summary = summary_figures(&numbers, &none, out.path()).unwrap();
        assert_eq!(summary.note, None);
        assert!(summary.written.is_empty());
    }

    #[test]
    fn the_packing_fields_have_their_units() {
        assert_eq!(
            field_label("packing.press_speed"),
            "packing.press_speed (d_g/s)"
        );
        assert_eq!(field_label("packing.tilt_time"), "packing.tilt_time (s)");
        assert_eq!(field_label("packing.protocol"), "packing.protocol");
    }
}
