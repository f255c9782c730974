//! The force figures of an ensemble: the load on the intruder against step, the
//! distribution of contact forces, Janssen's profile, the Love–Weber stress maps and the
//! pressure along the axis, and the packing fraction and coordination maps of the first and
//! last state. Each with its CSV beside it.

use super::names::Drawn;
use crate::analysis::avalanches::sizes::LARGE_AVALANCHE;
use crate::analysis::ensemble::forces::{force_pdf, mean_slices};
use crate::analysis::ensemble::Ensemble;
use crate::analysis::forces::statistics::{janssen_of, RunForces, FORCE_TAIL_FROM};
use crate::analysis::forces::stress::StressMaps;
use crate::analysis::resample::mean_and_standard_error;
use crate::plot::colour::{DivergingScale, SequentialScale};
use crate::plot::folder::Writer;
use crate::plot::map::MapData;
use crate::plot::pdf::{ExponentialFit, WaitingCurve};
use crate::plot::profile::ProfileCurve;
use crate::plot::series::Panel;
use crate::plot::{self};
use serde::Serialize;

fn runs_text(n: usize) -> String {
    format!("{n} run{}", if n == 1 { "" } else { "s" })
}

/// Unit of a stress in 2D: a force per length.
const STRESS_UNIT: &str = "m_g g / d_g";

/// Draws every force figure; returns one line for each width whose runs lack force files
/// (what was left out and why).
pub(super) fn draw_forces(widths: &[Drawn], w: &mut Writer) -> Vec<String> {
    let mut notes = Vec::new();
    for d in widths {
        let e = d.ensemble;
        let with = e.runs.iter().filter(|r| r.forces.is_some()).count();
        let label = d.label.clone();
        if with == 0 {
            notes.push(format!(
                "{label}: no run has force files (recorded before forces were, an experiment, a DEM run or --contacts none): the force figures and numbers are left out"
            ));
            continue;
        }
        if with < e.runs.len() {
            notes.push(format!(
                "{label}: {} of {} runs have no force files: the force figures and numbers use the other {with}",
                e.runs.len() - with,
                e.runs.len()
            ));
        }
        draw_load_series(d, w);
        draw_stress_maps(d, w);
    }
    draw_force_pdf(widths, w);
    draw_janssen(widths, w);
    draw_axis_pressure(widths, w);
    for d in widths {
        draw_structure_maps(d, w);
    }
    notes
}

#[derive(Serialize)]
struct LoadRow {
    seed: u64,
    state: usize,
    tip_load: f64,
    intruder_load: f64,
    at_coulomb_limit: f64,
    wall_friction_share: f64,
    /// The avalanche of the step into this state (none at state 0).
    #[serde(rename = "N_A")]
    n_a: Option<u32>,
}

/// The tip's and the intruder's load with `N_A` against step, for the run with the most
/// large avalanches; every run's loads in the CSV.
fn draw_load_series(d: &Drawn, w: &mut Writer) {
    let (e, tag, label) = (d.ensemble, &d.tag, d.label.clone());
    let mut rows = Vec::new();
    for r in &e.runs {
        let Some(f) = &r.forces else { continue };
        for k in 0..f.tip_load.len() {
            rows.push(LoadRow {
                seed: r.seed,
                state: k,
                tip_load: f.tip_load[k],
                intruder_load: f.intruder_load[k],
                at_coulomb_limit: f.at_coulomb_limit[k],
                wall_friction_share: f.wall_friction_share[k],
                n_a: k
                    .checked_sub(1)
                    .and_then(|j| r.avalanche_sizes.get(j).copied()),
            });
        }
    }
    let Some(r) = e
        .runs
        .iter()
        .filter(|r| r.forces.is_some())
        .max_by_key(|r| {
            (
                r.avalanche_sizes
                    .iter()
                    .filter(|&&s| s > LARGE_AVALANCHE)
                    .count(),
                std::cmp::Reverse(r.seed),
            )
        })
    else {
        return;
    };
    let f = r.forces.as_ref().expect("filtered on forces");
    let series = |v: &[f64]| -> Vec<(f64, f64)> {
        v.iter().enumerate().map(|(k, &l)| (k as f64, l)).collect()
    };
    let panels = vec![
        Panel {
            label: format!("{label}, seed {}: load on the round tip", r.seed),
            y_label: "tip load (m_g g)".into(),
            series: series(&f.tip_load),
            log_y: false,
        },
        Panel {
            label: "load on the whole intruder".into(),
            y_label: "load (m_g g)".into(),
            series: series(&f.intruder_load),
            log_y: false,
        },
        Panel::avalanches("avalanche size".into(), &r.avalanche_sizes),
    ];
    w.png(&format!("intruder_load_{tag}.png"), |p| {
        plot::series::time_series(
            p,
            &format!("Downward load of the discs on the intruder, {label}"),
            &panels,
        )
    });
    w.csv(&format!("intruder_load_{tag}.csv"), &rows);
}

#[derive(Serialize)]
struct ForcePdfRow {
    #[serde(rename = "D")]
    width: f64,
    f_over_mean: f64,
    density: f64,
}

/// `P(f / <f>)` of the disc–disc contacts on log-linear axes, every width, with the fitted
/// exponential tail.
fn draw_force_pdf(widths: &[Drawn], w: &mut Writer) {
    let mut curves = Vec::new();
    let mut rows = Vec::new();
    for d in widths {
        let (e, r) = (d.ensemble, d.results);
        let runs: Vec<&RunForces> = e.runs.iter().filter_map(|r| r.forces.as_ref()).collect();
        let points = force_pdf(&runs);
        if points.is_empty() {
            continue;
        }
        rows.extend(points.iter().map(|&(x, d)| ForcePdfRow {
            width: e.width,
            f_over_mean: x,
            density: d,
        }));
        let (tail, excess) = runs
            .iter()
            .fold((0u64, 0.0), |(k, s), r| (k + r.tail.0, s + r.tail.1));
        let total: u64 = runs
            .iter()
            .map(|r| r.force_counts.iter().sum::<u64>())
            .sum();
        let decay = r.forces.as_ref().map(|f| f.force_decay);
        let exponential = decay.filter(|d| d.value > 0.0 && excess > 0.0).map(|d| {
            let beta = d.value;
            ExponentialFit {
                mean: 1.0 / beta,
                mean_err: d.error / (beta * beta),
                x_min: FORCE_TAIL_FROM,
                x_max: points.last().map_or(FORCE_TAIL_FROM, |p| p.0),
                density_at_x_min: tail as f64 / total as f64 * beta,
            }
        });
        curves.push(WaitingCurve {
            label: d.label.clone(),
            as_rate: true,
            points,
            exponential,
            power_law: None,
        });
    }
    if curves.is_empty() {
        return;
    }
    w.png("force_pdf.png", |p| {
        plot::pdf::pdf_semilog(
            p,
            "Normal forces between discs, every rest state",
            "f / <f> (<f>: mean of the state's 5 d_g band of depth)",
            &curves,
        )
    });
    w.csv("force_pdf.csv", &rows);
}

#[derive(Serialize)]
struct JanssenRow {
    #[serde(rename = "D")]
    width: f64,
    depth: f64,
    sigma_yy: f64,
    sigma_yy_error: f64,
    sigma_xx: f64,
    weight_per_area: f64,
    janssen: f64,
}

/// The mean vertical stress of state 0 against depth below the lids, every width, with
/// Janssen's fit.
fn draw_janssen(widths: &[Drawn], w: &mut Writer) {
    let mut curves = Vec::new();
    let mut rows = Vec::new();
    for d in widths {
        let (e, r) = (d.ensemble, d.results);
        let runs = e.runs_with_forces();
        if runs.is_empty() {
            continue;
        }
        let all: Vec<usize> = (0..runs.len()).collect();
        let mean = mean_slices(&runs, &all);
        let (_, mu_w, width) = e.janssen_inputs();
        let above = runs.iter().map(|(f, _)| f.tip_depth).sum::<f64>() / runs.len() as f64;
        let fit = janssen_of(&mean, above, width, mu_w);
        let model = |z: f64| {
            fit.map_or(f64::NAN, |f| {
                let l = f.saturation_length;
                if l.is_infinite() {
                    return f.weight_density * z + f.top_load;
                }
                let x = (-z / l).exp();
                f.weight_density * l * (1.0 - x) + f.top_load * x
            })
        };
        let mut points = Vec::new();
        for (k, s) in mean.iter().enumerate() {
            let stresses: Vec<f64> = runs.iter().map(|(f, _)| f.slices[k][1]).collect();
            let (_, error) = mean_and_standard_error(&stresses);
            points.push((s[0], s[1], error));
            rows.push(JanssenRow {
                width: e.width,
                depth: s[0],
                sigma_yy: s[1],
                sigma_yy_error: error,
                sigma_xx: s[2],
                weight_per_area: s[3],
                janssen: model(s[0]),
            });
        }
        let label = match fit {
            Some(f) if f.saturation_length.is_infinite() => format!(
                "{}: hydrostatic (no finite Janssen length)",
                d.label.clone()
            ),
            Some(f) => format!(
                "{}: Janssen, λ = {} d_g",
                d.label.clone(),
                plot::style::format_with_error(
                    f.saturation_length,
                    r.forces
                        .as_ref()
                        .and_then(|f| f.janssen)
                        .map_or(f64::NAN, |j| j.saturation_length.error)
                )
            ),
            None => d.label.clone(),
        };
        let z_max = above;
        curves.push(ProfileCurve {
            label,
            points,
            model: fit.map(|_| {
                (0..=100)
                    .map(|i| {
                        let z = z_max * i as f64 / 100.0;
                        (z, model(z))
                    })
                    .collect()
            }),
            line: false,
        });
    }
    if curves.is_empty() {
        return;
    }
    w.png("janssen.png", |p| {
        plot::profile::profiles_of(
            p,
            "Vertical stress against depth, state 0 (mean over runs)",
            "depth below the lids z (d_g)",
            &format!("σ_yy ({STRESS_UNIT})"),
            "lines: Janssen's profile fitted",
            &curves,
        )
    });
    w.csv("janssen.csv", &rows);
}

/// The stress maps of the runs with forces, summed.
fn pooled_stress(e: &Ensemble) -> Option<StressMaps> {
    let mut runs = e.runs.iter().filter_map(|r| r.forces.as_ref());
    let mut maps = runs.next()?.stress.clone();
    for f in runs {
        maps.merge(&f.stress);
    }
    Some(maps)
}

fn map_of(maps: &StressMaps, values: Vec<Option<f64>>) -> MapData {
    MapData {
        x_edges: (0..=maps.nx)
            .map(|i| maps.origin[0] + i as f64 * maps.bin)
            .collect(),
        y_edges: (0..=maps.ny)
            .map(|i| maps.origin[1] + i as f64 * maps.bin)
            .collect(),
        values,
    }
    .trimmed()
}

#[derive(Serialize)]
struct StressRow {
    x: f64,
    y_above_tip: f64,
    sigma_xx: Option<f64>,
    sigma_yy: Option<f64>,
    sigma_xy: Option<f64>,
}

/// `sigma_yy`, `sigma_xx` and `sigma_xy` around the tip, in its frame, mean over every
/// state of every run.
fn draw_stress_maps(d: &Drawn, w: &mut Writer) {
    let (e, tag, label) = (d.ensemble, &d.tag, d.label.clone());
    let Some(maps) = pooled_stress(e) else {
        return;
    };
    let runs = e.runs.iter().filter(|r| r.forces.is_some()).count();
    let components = [maps.mean(0), maps.mean(1), maps.mean(2)];
    for (c, name, symbol) in [
        (1, "stress_yy", "σ_yy"),
        (0, "stress_xx", "σ_xx"),
        (2, "stress_xy", "σ_xy"),
    ] {
        let values = components[c].clone();
        let finite = || values.iter().flatten().copied();
        let title = format!(
            "Love–Weber stress {symbol} around the tip, {label} ({}, every state)",
            runs_text(runs)
        );
        let map = map_of(&maps, values.clone());
        let bar = format!("{symbol} ({STRESS_UNIT})");
        w.png(&format!("{name}_{tag}.png"), |p| {
            if c == 2 {
                let scale = DivergingScale::at_99th_percentile(finite());
                plot::map::field_map(p, &map, &title, (e.width, 0.0), &scale, &bar)
            } else {
                let scale = SequentialScale::of_percentiles(finite());
                plot::map::field_map(p, &map, &title, (e.width, 0.0), &scale, &bar)
            }
        });
    }
    let rows: Vec<StressRow> = (0..maps.ny)
        .flat_map(|iy| (0..maps.nx).map(move |ix| (ix, iy)))
        .map(|(ix, iy)| {
            let k = iy * maps.nx + ix;
            StressRow {
                x: maps.origin[0] + (ix as f64 + 0.5) * maps.bin,
                y_above_tip: maps.origin[1] + (iy as f64 + 0.5) * maps.bin,
                sigma_xx: components[0][k],
                sigma_yy: components[1][k],
                sigma_xy: components[2][k],
            }
        })
        .collect();
    w.csv(&format!("stress_map_{tag}.csv"), &rows);
}

#[derive(Serialize)]
struct AxisRow {
    #[serde(rename = "D")]
    width: f64,
    height_above_tip: f64,
    pressure: f64,
    error: f64,
}

/// The pressure `(sigma_xx + sigma_yy) / 2` in the column of bins over the axis, above the
/// tip, every width: mean over runs with its standard error.
fn draw_axis_pressure(widths: &[Drawn], w: &mut Writer) {
    let mut curves = Vec::new();
    let mut rows = Vec::new();
    for d in widths {
        let e = d.ensemble;
        let per_run: Vec<Vec<(f64, f64)>> = e
            .runs
            .iter()
            .filter_map(|r| r.forces.as_ref())
            .map(|f| f.stress.column_pressure(f.stress.nx / 2))
            .collect();
        let Some(first) = per_run.first() else {
            continue;
        };
        let mut points = Vec::new();
        for &(y, _) in first {
            if y <= 0.0 {
                continue;
            }
            let values: Vec<f64> = per_run
                .iter()
                .filter_map(|c| c.iter().find(|p| (p.0 - y).abs() < 1e-9).map(|p| p.1))
                .collect();
            if values.len() != per_run.len() {
                continue;
            }
            let (mean, error) = mean_and_standard_error(&values);
            points.push((y, mean, error));
            rows.push(AxisRow {
                width: e.width,
                height_above_tip: y,
                pressure: mean,
                error,
            });
        }
        curves.push(ProfileCurve {
            label: d.label.clone(),
            points,
            model: None,
            line: false,
        });
    }
    if curves.is_empty() {
        return;
    }
    w.png("pressure_axis.png", |p| {
        plot::profile::profiles_of(
            p,
            "Pressure along the axis above the tip (mean over states and runs)",
            "height above the tip (d_g)",
            &format!("p = (σ_xx + σ_yy)/2 ({STRESS_UNIT})"),
            "",
            &curves,
        )
    });
    w.csv("pressure_axis.csv", &rows);
}

#[derive(Serialize)]
struct StructureRow {
    state: &'static str,
    x: f64,
    y: f64,
    packing_fraction: Option<f64>,
    coordination: Option<f64>,
}

/// Maps of the local packing fraction and coordination number of state 0 and of the last
/// state, over every run.
fn draw_structure_maps(d: &Drawn, w: &mut Writer) {
    let e = d.ensemble;
    let mut structures = e.runs.iter().filter_map(|r| r.structure.as_ref());
    let Some(first) = structures.next() else {
        return;
    };
    let mut maps = first.maps.clone();
    let mut runs = 1;
    // The tip of state 0 and of the last state (every run withdraws it alike).
    let tips = e
        .runs
        .iter()
        .find(|r| r.structure.is_some())
        .map_or([0.0, 0.0], |r| {
            r.structure.as_ref().map_or([0.0; 2], |s| s.tips)
        });
    for s in structures {
        maps[0].merge(&s.maps[0]);
        maps[1].merge(&s.maps[1]);
        runs += 1;
    }
    let (e, tag, label) = (d.ensemble, &d.tag, d.label.clone());
    let mut rows = Vec::new();
    // The maps stop at the highest row of bins that holds a value in either state: the
    // cell's empty top is not drawn.
    let nx = maps[0].nx;
    let ny = maps
        .iter()
        .flat_map(|m| {
            let phi = m.packing_fraction(runs);
            (0..m.ny)
                .rev()
                .find(move |&iy| phi[iy * nx..(iy + 1) * nx].iter().any(|v| v.is_some()))
        })
        .max()
        .map_or(0, |iy| iy + 1);
    for (slot, state, which) in [(0, "initial", "state 0"), (1, "last", "the last state")] {
        let m = &maps[slot];
        let mut phi = m.packing_fraction(runs);
        let mut z = m.coordination();
        phi.truncate(ny * nx);
        z.truncate(ny * nx);
        let data = |values: Vec<Option<f64>>| MapData {
            x_edges: (0..=nx).map(|i| m.origin[0] + i as f64 * m.bin).collect(),
            y_edges: (0..=ny).map(|i| m.origin[1] + i as f64 * m.bin).collect(),
            values,
        };
        for (name, values, what, bar) in [
            ("packing_fraction", &phi, "Packing fraction", "φ"),
            (
                "coordination",
                &z,
                "Coordination number",
                "Z (contacts per disc)",
            ),
        ] {
            let map = data(values.clone());
            let scale = SequentialScale::of_percentiles(values.iter().flatten().copied());
            let title = format!("{what} of {which}, {label} ({})", runs_text(runs));
            w.png(&format!("{name}_{tag}_{state}.png"), |p| {
                plot::map::field_map(p, &map, &title, (e.width, tips[slot]), &scale, bar)
            });
        }
        for iy in 0..ny {
            for ix in 0..nx {
                let k = iy * nx + ix;
                rows.push(StructureRow {
                    state,
                    x: m.origin[0] + (ix as f64 + 0.5) * m.bin,
                    y: m.origin[1] + (iy as f64 + 0.5) * m.bin,
                    packing_fraction: phi[k],
                    coordination: z[k],
                });
            }
        }
    }
    w.csv(&format!("structure_map_{tag}.csv"), &rows);
}
