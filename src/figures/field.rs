//! The displacement field's figures: the maps of the mean displacement and of the
//! model's residual, the profiles with the fitted model, and the fitted parameters
//! against the width.

use super::names::Drawn;
use crate::analysis::ensemble::PROFILE_Y;
use crate::analysis::field::displacement::ProfilePoint;
use crate::analysis::results::{FitRegion, Results, WidthResults};
use crate::plot::folder::Writer;
use crate::plot::map::{MapData, MapScale};
use crate::plot::scatter::RegionSeries;
use crate::plot::{self, profile::ProfileCurve};
use serde::Serialize;

#[derive(Serialize)]
pub(super) struct ProfileRow {
    #[serde(rename = "D")]
    width: f64,
    pos: f64,
    mean: f64,
    std_error: Option<f64>,
    count: usize,
    model: Option<f64>,
}

pub(super) fn profile_points(points: &[ProfilePoint]) -> Vec<(f64, f64, f64)> {
    points
        .iter()
        .map(|p| (p.pos, p.mean, p.std_error.unwrap_or(0.0)))
        .collect()
}

/// A grid's bins as map data, each bin's value given by `value(ix, iy)`.
pub(super) fn map_data(
    g: &crate::analysis::field::displacement::DisplacementGrid,
    value: impl Fn(usize, usize) -> Option<f64>,
) -> MapData {
    let ext = g.extent();
    MapData {
        x_edges: (0..=g.nx())
            .map(|i| ext.x_min + i as f64 * g.bin())
            .collect(),
        y_edges: (0..=g.ny())
            .map(|i| ext.y_min + i as f64 * g.bin())
            .collect(),
        values: (0..g.ny())
            .flat_map(|iy| (0..g.nx()).map(move |ix| (ix, iy)))
            .map(|(ix, iy)| value(ix, iy))
            .collect(),
    }
}

/// Maps of the mean vertical displacement, one per width, and of the residual of the
/// headline fit (data minus model, where the model is defined: above the tip).
pub(super) fn draw_maps(widths: &[Drawn], map_scale: MapScale, w: &mut Writer) {
    for d in widths {
        let (e, tag) = (d.ensemble, &d.tag);
        let g = &e.grid;
        let name = &d.heading;
        let runs = format!(
            "{} run{}",
            e.runs.len(),
            if e.runs.len() == 1 { "" } else { "s" }
        );
        let title = format!("Mean vertical displacement, {name} ({runs})");
        let map = map_data(g, |ix, iy| g.mean(ix, iy));
        w.png(&format!("displacement_map_{tag}.png"), |p| {
            plot::map::displacement_map(p, &map, &title, e.width, map_scale, "Δy (d_g)")
        });
        w.csv(&format!("displacement_map_{tag}.csv"), &g.records());
        let Some((gamma_0, d_p)) = d.model() else {
            continue;
        };
        let residual = map_data(g, |ix, iy| {
            let (x, y) = g.centre(ix, iy);
            let m = crate::analysis::field::kinematic_fit::model(x, y, e.width, gamma_0, d_p);
            g.mean(ix, iy).map(|v| v - m).filter(|r| r.is_finite())
        });
        let title = format!(
            "Residual of the kinematic fit ({} region), {name} ({runs})",
            e.options().fit_region.name()
        );
        w.png(&format!("fit_residual_map_{tag}.png"), |p| {
            plot::map::displacement_map(
                p,
                &residual,
                &title,
                e.width,
                map_scale,
                "data − model (d_g)",
            )
        });
    }
}

/// Profiles along y = 3 and x = 0 with the fitted model.
pub(super) fn draw_profiles(widths: &[Drawn], w: &mut Writer) {
    for (vertical, name, x_label) in [
        (false, "profile_y3", "x (d_g)"),
        (true, "profile_x0", "y (d_g)"),
    ] {
        let mut curves = Vec::new();
        let mut rows = Vec::new();
        for d in widths {
            let (e, fit) = (d.ensemble, d.model());
            let points = if vertical {
                e.vertical_profile()
            } else {
                e.horizontal_profile()
            };
            let model = fit.map(|(gamma_0, d_p)| {
                if vertical {
                    e.model_vertical(gamma_0, d_p)
                } else {
                    e.model_horizontal(gamma_0, d_p)
                }
            });
            for p in &points {
                let m = fit.and_then(|(gamma_0, d_p)| {
                    let (x, y) = if vertical {
                        (0.0, p.pos)
                    } else {
                        (p.pos, PROFILE_Y)
                    };
                    let v =
                        crate::analysis::field::kinematic_fit::model(x, y, e.width, gamma_0, d_p);
                    v.is_finite().then_some(v)
                });
                rows.push(ProfileRow {
                    width: e.width,
                    pos: p.pos,
                    mean: p.mean,
                    std_error: p.std_error,
                    count: p.count,
                    model: m,
                });
            }
            curves.push(ProfileCurve {
                line: d.line,
                label: d.label.clone(),
                points: profile_points(&points),
                model,
            });
        }
        let title = if vertical {
            "Vertical displacement along the axis x = 0 (lines: kinematic model)".to_string()
        } else {
            format!("Vertical displacement along y = {PROFILE_Y} d_g (lines: kinematic model)")
        };
        w.png(&format!("{name}.png"), |p| {
            plot::profile::profiles(p, &title, x_label, &curves)
        });
        w.csv(&format!("{name}.csv"), &rows);
    }
}

/// One quantity of each width as `(D, value, error)`, in the order of the widths.
fn against_width(
    results: &Results,
    of: impl Fn(&WidthResults) -> (f64, f64),
) -> Vec<(f64, f64, f64)> {
    results
        .widths
        .iter()
        .map(|r| {
            let (value, error) = of(r);
            (r.width, value, error)
        })
        .collect()
}

/// `gamma_0` and `D_p` against D: the headline region with its errors over runs, and
/// every region side by side.
pub(super) fn draw_parameters(results: &Results, w: &mut Writer) {
    if results.widths.len() < 2 {
        return;
    }
    let g = against_width(results, |r| (r.gamma_0.value, r.gamma_0.error));
    let dp = against_width(results, |r| (r.d_p.value, r.d_p.error));
    w.png("gamma0_vs_D.png", |p| {
        plot::scatter::parameter_vs_width(
            p,
            "Kinematic model: amplitude (error bars: over runs)",
            "γ₀ (d_g)",
            &g,
        )
    });
    w.png("Dp_vs_D.png", |p| {
        plot::scatter::parameter_vs_width(
            p,
            "Kinematic model: diffusion length (error bars: over runs)",
            "D_p (d_g)",
            &dp,
        )
    });
    // The tail exponent against D with the share of states holding an arch at the right:
    // the study's figure 4c, where the arches take over as the tail flattens.
    let alpha = against_width(results, |r| {
        (r.avalanche_tail.alpha, r.avalanche_tail.error)
    });
    let arches: Vec<_> = results
        .widths
        .iter()
        .map(|r| {
            let s = &r.arches.share_of_states;
            (r.width, s.value, s.error)
        })
        .collect();
    w.png("alpha_vs_D.png", |p| {
        plot::scatter::parameter_vs(
            p,
            "Avalanche-size tail exponent and arches (error bars: over runs)",
            &plot::style::length_label("D"),
            "tail exponent α",
            &alpha,
            None,
            Some(plot::scatter::Share {
                label: "share of states with an arch",
                points: &arches,
            }),
        )
    });
    let series =
        |pick: fn(&crate::analysis::results::RegionFit) -> crate::analysis::results::Measured| {
            FitRegion::ALL
                .iter()
                .map(|&region| RegionSeries {
                    label: region.name().to_string(),
                    points: results
                        .widths
                        .iter()
                        .filter_map(|r| {
                            r.fits
                                .iter()
                                .find(|f| f.region == region)
                                .map(|f| (r.width, f))
                        })
                        .map(|(d, f)| (d, pick(f).value, pick(f).error))
                        .collect(),
                })
                .collect::<Vec<_>>()
        };
    let panels = vec![
        ("γ₀ (d_g)".to_string(), series(|f| f.gamma_0)),
        ("D_p (d_g)".to_string(), series(|f| f.d_p)),
    ];
    w.png("fit_regions.png", |p| {
        plot::scatter::regions_vs_width(
            p,
            "Kinematic model fitted over each region (error bars: over runs)",
            &panels,
        )
    });
}
