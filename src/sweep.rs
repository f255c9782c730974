//! Parameter sweeps: any scene field over a list of values (or several fields over every
//! combination), one derived scene per point, its ensemble of runs, and every fitted
//! quantity drawn against the swept value.
//!
//! Fields are named by their path in the scene, as in the RON file: `intruder.width`,
//! `material.friction`, `lids.weight`, `discs.large_diameter`. A derived scene differs from
//! the base scene in the swept fields only (and in its name,
//! `<base>-<field>=<value>[,<field>=<value>...]`), and is validated like any scene before
//! anything runs.

use crate::analysis::change_point::fit_step;
use crate::analysis::ensemble::Results;
use crate::scene::Scene;
use ron::Value;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Name of the file that describes a sweep in its folder.
pub const SWEEP_FILE: &str = "sweep.ron";

/// One swept field and its values (as RON text, e.g. `3.5`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// Path of the field, e.g. `intruder.width`.
    pub field: String,
    /// The values, as written on the command line.
    pub values: Vec<String>,
}

/// One point of a sweep: a derived scene and the values that made it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Name of the derived scene (its runs are under `<sweep>/<name>/seed-<seed>`).
    pub scene: String,
    /// The value of each swept field, in the order of the axes.
    pub values: Vec<String>,
}

/// `sweep.ron`: what a sweep folder holds, so that `figures` can draw against the values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    /// Name of the base scene.
    pub base: String,
    /// The swept fields.
    pub axes: Vec<Axis>,
    /// Every combination, in order.
    pub points: Vec<Point>,
}

/// Parses `FIELD=V1,V2,...`.
pub fn parse_set(text: &str) -> Result<Axis, String> {
    let (field, values) = text.split_once('=').ok_or_else(|| {
        format!("--set {text}: expected FIELD=V1,V2,... (e.g. intruder.width=2.5,5)")
    })?;
    let values: Vec<String> = values
        .split(',')
        .map(|v| v.trim().to_string())
        .filter(|v| !v.is_empty())
        .collect();
    if field.trim().is_empty() || values.is_empty() {
        return Err(format!(
            "--set {text}: expected FIELD=V1,V2,... with at least one value"
        ));
    }
    Ok(Axis {
        field: field.trim().to_string(),
        values,
    })
}

/// The names of the fields of a RON struct value, for messages.
fn field_names(map: &ron::Map) -> String {
    map.keys()
        .filter_map(|k| match k {
            Value::String(s) => Some(format!("`{s}`")),
            _ => None,
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The scene with the field at `path` set to the RON value `value`; refused, naming the
/// field and the reason, when the path does not exist, the value has the wrong type, or
/// the resulting scene fails validation.
pub fn set_field(scene: &Scene, path: &str, value: &str) -> Result<Scene, String> {
    let text = ron::to_string(scene).map_err(|e| e.to_string())?;
    let mut root: Value = ron::from_str(&text).map_err(|e| e.to_string())?;
    let new: Value = ron::from_str(value)
        .map_err(|e| format!("field `{path}`: `{value}` is not a RON value ({})", e.code))?;
    let mut node = &mut root;
    let mut walked = String::new();
    for part in path.split('.') {
        let Value::Map(map) = node else {
            return Err(format!("unknown field `{path}`: `{walked}` has no fields"));
        };
        let names = field_names(map);
        let key = Value::String(part.to_string());
        let Some(child) = map.get_mut(&key) else {
            return Err(format!(
                "unknown field `{path}`: {} has the fields {names}",
                if walked.is_empty() {
                    "the scene".to_string()
                } else {
                    format!("`{walked}`")
                }
            ));
        };
        node = child;
        if !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(part);
    }
    if matches!(node, Value::Map(_)) {
        return Err(format!(
            "field `{path}` is a group of fields; set one of them, e.g. `{path}.{}`",
            match node {
                Value::Map(m) => field_names(m)
                    .split(", ")
                    .next()
                    .unwrap_or("")
                    .trim_matches('`')
                    .to_string(),
                _ => String::new(),
            }
        ));
    }
    *node = new;
    let derived: Scene = root
        .into_rust()
        .map_err(|e| format!("field `{path}` = {value}: {e}"))?;
    derived.validate().map_err(|e| e.to_string())?;
    Ok(derived)
}

/// Every combination of the axes' values applied to `base`, validated, with its name.
pub fn derive(base: &Scene, axes: &[Axis]) -> Result<(Sweep, Vec<Scene>), String> {
    let mut combos: Vec<Vec<String>> = vec![Vec::new()];
    for axis in axes {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                axis.values.iter().map(move |v| {
                    let mut c = c.clone();
                    c.push(v.clone());
                    c
                })
            })
            .collect();
    }
    let mut scenes = Vec::new();
    let mut points = Vec::new();
    for values in combos {
        let mut scene = base.clone();
        for (axis, v) in axes.iter().zip(&values) {
            scene = set_field(&scene, &axis.field, v)?;
        }
        scene.name = format!(
            "{}-{}",
            base.name,
            axes.iter()
                .zip(&values)
                .map(|(a, v)| format!("{}={v}", a.field))
                .collect::<Vec<_>>()
                .join(",")
        );
        scene.validate().map_err(|e| e.to_string())?;
        points.push(Point {
            scene: scene.name.clone(),
            values,
        });
        scenes.push(scene);
    }
    Ok((
        Sweep {
            base: base.name.clone(),
            axes: axes.to_vec(),
            points,
        },
        scenes,
    ))
}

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
        "solver.sleep_velocity" | "solver.max_corrective_velocity" => "d_g/s",
        _ => return field.to_string(),
    };
    format!("{field} ({unit})")
}

/// Bootstrap refits of a change point.
pub const CHANGE_POINT_RESAMPLES: usize = 2000;

/// Where one fitted quantity steps along the swept field ([`StepChange`]).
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
}

/// Draws every fitted quantity of a sweep against the first swept field (one curve; with
/// several fields, the points of every combination at their first-field value). For the
/// quantities with errors (`gamma_0`, `D_p`, the tail exponent) it fits the step between two
/// plateaus ([`crate::analysis::change_point`]) and draws it; the caller writes the change
/// points (`figures` puts them in `sweep_change_points.csv`).
pub fn summary_figures(
    sweep: &Sweep,
    results: &Results,
    out: &Path,
) -> Result<SweepSummary, String> {
    let Some(axis) = sweep.axes.first() else {
        return Ok(SweepSummary::default());
    };
    let mut rows: Vec<(f64, &crate::analysis::ensemble::WidthResults)> = Vec::new();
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
    type Quantity = fn(&crate::analysis::ensemble::WidthResults) -> (f64, f64);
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
        ) {
            Ok(()) => written.push(path),
            Err(crate::plot::PlotError::NoData { .. }) => {}
            Err(e) => return Err(e.to_string()),
        }
    }
    Ok(SweepSummary {
        written,
        change_points,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_field_is_set_by_its_path_and_nothing_else_changes() {
        let base = Scene::default();
        let s = set_field(&base, "intruder.width", "3.5").unwrap();
        assert_eq!(s.intruder.width, 3.5);
        assert_eq!(
            Scene {
                intruder: base.intruder.clone(),
                ..s.clone()
            },
            base
        );
        let s = set_field(&base, "material.friction", "0.2").unwrap();
        assert_eq!(s.material.friction, 0.2);
        // An integer is accepted for a real field.
        assert_eq!(
            set_field(&base, "lids.weight", "0").unwrap().lids.weight,
            0.0
        );
        // A value that the contacts could not hold is refused, naming the solver field.
        let heavy = set_field(&base, "lids.weight", "1").unwrap_err();
        assert!(heavy.contains("solver.max_corrective_velocity"), "{heavy}");
    }

    #[test]
    fn bad_paths_and_values_are_refused_with_the_field_named() {
        let base = Scene::default();
        let e = set_field(&base, "intruder.widht", "3").unwrap_err();
        assert!(e.contains("intruder.widht") && e.contains("`width`"), "{e}");
        let e = set_field(&base, "nosuch", "3").unwrap_err();
        assert!(
            e.contains("unknown field `nosuch`") && e.contains("`intruder`"),
            "{e}"
        );
        let e = set_field(&base, "intruder", "3").unwrap_err();
        assert!(e.contains("group of fields"), "{e}");
        let e = set_field(&base, "intruder.width", "-1").unwrap_err();
        assert!(e.contains("intruder.width") && e.contains("> 0"), "{e}");
        let e = set_field(&base, "intruder.steps", "2.5").unwrap_err();
        assert!(e.contains("intruder.steps"), "{e}");
        assert!(parse_set("intruder.width").is_err());
        assert!(parse_set("intruder.width=").is_err());
    }

    #[test]
    fn combinations_are_named_after_their_values() {
        let base = Scene {
            name: "d10".into(),
            ..Scene::default()
        };
        let axes = [
            parse_set("intruder.width=2.5,5").unwrap(),
            parse_set("material.friction=0.1,0.2").unwrap(),
        ];
        let (sweep, scenes) = derive(&base, &axes).unwrap();
        assert_eq!(scenes.len(), 4);
        assert_eq!(
            sweep.points[1].scene,
            "d10-intruder.width=2.5,material.friction=0.2"
        );
        assert_eq!(scenes[3].intruder.width, 5.0);
        assert_eq!(scenes[3].material.friction, 0.2);
    }
}
