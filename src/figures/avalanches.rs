//! The avalanches' figures: `N_A` against step for each run, and the densities of the
//! sizes with the fitted tail; `series.csv`, every run's steps with their arches.

use super::names::Drawn;
use crate::analysis::avalanches::sizes::pdf_rows;
use crate::analysis::results::WidthResults;
use crate::plot::folder::Writer;
use crate::plot::{self, pdf, series::Panel};
use serde::Serialize;

#[derive(Serialize)]
pub(super) struct SeriesRow {
    #[serde(rename = "D")]
    width: f64,
    seed: u64,
    step: usize,
    avalanche_size: u32,
    arch_size: usize,
    base_separation: Option<f64>,
    arch_id: Option<usize>,
    arch_age_states: Option<usize>,
    arch_age_travel: Option<f64>,
    arch_rise: Option<f64>,
    arch_span: Option<f64>,
    free_area: Option<f64>,
    free_height: Option<f64>,
    held_open: bool,
}

/// The power-law tail drawn over a log-binned density: `p(x) = (n_tail/n) (alpha-1)/x_min
/// (x/x_min)^-alpha` (continuous approximation of the fitted discrete tail).
pub(super) fn tail_curve(r: &WidthResults, n: usize, x_max: f64) -> Option<pdf::PowerLawTail> {
    let t = &r.avalanche_tail;
    if !(t.alpha.is_finite() && t.x_min > 0.0 && n > 0 && x_max > t.x_min) {
        return None;
    }
    Some(pdf::PowerLawTail {
        alpha: t.alpha,
        alpha_err: t.error,
        x_min: t.x_min,
        x_max,
        density_at_x_min: t.n_tail as f64 / n as f64 * (t.alpha - 1.0) / t.x_min,
    })
}

/// N_A against step, the table of every run, and the PDF of N_A with the fitted tails.
pub(super) fn draw_avalanches(widths: &[Drawn], w: &mut Writer) {
    let panels: Vec<Panel> = widths
        .iter()
        .filter_map(|d| d.ensemble.runs.first().map(|r| (d, r)))
        .map(|(d, r)| {
            Panel::avalanches(format!("{}, seed {}", d.label, r.seed), &r.avalanche_sizes)
        })
        .collect();
    w.png("avalanche_series.png", |p| {
        plot::series::time_series(p, "Avalanche size N_A at each step", &panels)
    });
    let mut rows = Vec::new();
    for e in widths.iter().map(|d| d.ensemble) {
        for r in &e.runs {
            for (state, a) in r.arch_rows().iter().enumerate() {
                rows.push(SeriesRow {
                    width: e.width,
                    seed: r.seed,
                    step: state,
                    avalanche_size: if state == 0 {
                        0
                    } else {
                        r.avalanche_sizes.get(state - 1).copied().unwrap_or(0)
                    },
                    arch_size: a.size,
                    base_separation: a.base_separation.is_finite().then_some(a.base_separation),
                    arch_id: a.arch_id,
                    arch_age_states: a.age_states,
                    arch_age_travel: a.age_travel,
                    arch_rise: a.rise.is_finite().then_some(a.rise),
                    arch_span: a.span.is_finite().then_some(a.span),
                    free_area: a.free_area.is_finite().then_some(a.free_area),
                    free_height: a.free_height.is_finite().then_some(a.free_height),
                    held_open: a.held_open,
                });
            }
        }
    }
    w.csv("series.csv", &rows);

    // 5. PDF of N_A with the fitted tails.
    let mut curves = Vec::new();
    let mut rows = Vec::new();
    for d in widths {
        let (e, r) = (d.ensemble, d.results);
        let points = e.avalanche_pdf();
        let n = e.pooled_avalanche_sizes().len();
        let x_max = points.iter().map(|p| p.hi).fold(0.0, f64::max);
        rows.extend(pdf_rows(e.width, &points));
        curves.push(pdf::PdfCurve {
            line: d.line,
            label: d.label.clone(),
            points: points.iter().map(|p| (p.x, p.density)).collect(),
            fit: tail_curve(r, n, x_max),
        });
    }
    w.png("avalanche_pdf.png", |p| {
        pdf::pdf_loglog(
            p,
            "Avalanche sizes (lines: power-law tails)",
            "N_A",
            &curves,
        )
    });
    w.csv("avalanche_pdf.csv", &rows);
}
