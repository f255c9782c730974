//! The waiting times' figures: the survival of the waits between large avalanches
//! with the two fitted forms, and their densities on log-log and lin-log axes.

use super::names::Drawn;
use super::summary::verdict;
use crate::analysis::avalanches::sizes::pdf_rows;
use crate::analysis::avalanches::waiting::WaitingAnalysis;
use crate::plot::folder::Writer;
use crate::plot::survival::SurvivalCurve;
use crate::plot::{self, pdf};
use serde::Serialize;

#[derive(Serialize)]
pub(super) struct SurvivalRow {
    #[serde(rename = "D")]
    width: f64,
    t: f64,
    survival: f64,
    exponential: Option<f64>,
    power_law: Option<f64>,
}

/// The survival function `P(T >= t)` of waiting times at each distinct `t`, with the
/// fitted exponential and power law's (both fitted from `t = 1`).
pub(super) fn survival_rows(width: f64, wa: &WaitingAnalysis) -> Vec<SurvivalRow> {
    let mut times: Vec<u32> = wa.times.clone();
    times.sort_unstable();
    let n = times.len();
    let mut rows = Vec::new();
    let mut i = 0;
    while i < n {
        let t = times[i];
        let survival = (n - i) as f64 / n as f64;
        let (exponential, power_law) = match &wa.comparison {
            Some(c) => {
                let tf = f64::from(t);
                let z0 =
                    crate::analysis::avalanches::powerlaw::hurwitz_zeta(c.power_law_alpha, c.x_min);
                (
                    Some((-c.exponential_lambda * (tf - c.x_min)).exp()),
                    Some(
                        crate::analysis::avalanches::powerlaw::hurwitz_zeta(c.power_law_alpha, tf)
                            / z0,
                    ),
                )
            }
            None => (None, None),
        };
        rows.push(SurvivalRow {
            width,
            t: f64::from(t),
            survival,
            exponential,
            power_law,
        });
        while i < n && times[i] == t {
            i += 1;
        }
    }
    rows
}

/// Waiting times above <N_A> and above 50: survival functions with both fitted forms
/// (PNG), the binned PDF and the survival function (CSV).
pub(super) fn draw_waiting(widths: &[Drawn], w: &mut Writer) {
    for (name, above_50) in [("waiting_above_mean", false), ("waiting_above_50", true)] {
        let mut curves = Vec::new();
        let mut pdf = Vec::new();
        let mut survival = Vec::new();
        let analyses: Vec<&WaitingAnalysis> = widths
            .iter()
            .map(|d| d.ensemble.waiting(above_50))
            .collect();
        for (d, wa) in widths.iter().zip(&analyses) {
            let (e, r) = (d.ensemble, d.results);
            pdf.extend(pdf_rows(e.width, &wa.pdf(1.0)));
            let rows = survival_rows(e.width, wa);
            let res = if above_50 {
                &r.waiting_above_50
            } else {
                &r.waiting_above_mean
            };
            let fitted = |pick: fn(&SurvivalRow) -> Option<f64>| {
                let v: Vec<(f64, f64)> = rows
                    .iter()
                    .filter_map(|row| pick(row).map(|s| (row.t, s)))
                    .collect();
                (v.len() >= 2).then_some(v)
            };
            curves.push(SurvivalCurve {
                label: format!(
                    "{} (N_A > {:.1}): {} times, {}",
                    d.label,
                    res.threshold,
                    res.count,
                    verdict(res)
                ),
                points: rows.iter().map(|row| (row.t, row.survival)).collect(),
                exponential: fitted(|row| row.exponential),
                power_law: fitted(|row| row.power_law),
            });
            survival.extend(rows);
        }
        let title = if above_50 {
            "Waiting times between avalanches with N_A > 50".to_string()
        } else {
            "Waiting times between avalanches with N_A > <N_A>".to_string()
        };
        w.png(&format!("{name}.png"), |p| {
            plot::survival::survival(p, &title, "waiting time t (steps)", &curves)
        });
        draw_waiting_pdfs(widths, &analyses, above_50, name, &title, w);
        w.csv(&format!("{name}_pdf.csv"), &pdf);
        w.csv(&format!("{name}_survival.csv"), &survival);
    }
}

/// The PDF of the waits as the study draws it, on log-log axes (log bins; a power law is a
/// line) and on lin-log axes (bins of a few steps; an exponential is a line), each width,
/// with the two forms fitted with the run's window taken into account. The histogram holds
/// the complete waits, which a run's end thins at long times: the fitted forms lie above
/// it there by as much as the window hides.
pub(super) fn draw_waiting_pdfs(
    widths: &[Drawn],
    analyses: &[&WaitingAnalysis],
    above_50: bool,
    name: &str,
    title: &str,
    w: &mut Writer,
) {
    let mut log_curves = Vec::new();
    let mut lin_curves = Vec::new();
    for (d, wa) in widths.iter().zip(analyses) {
        let r = d.results;
        let times: Vec<f64> = wa.times.iter().map(|&t| f64::from(t)).collect();
        let longest = times.iter().copied().fold(0.0, f64::max);
        let c = wa.comparison.as_ref();
        let power_law = c.map(|c| pdf::PowerLawTail {
            alpha: c.power_law_alpha,
            alpha_err: f64::NAN,
            x_min: 1.0,
            x_max: longest.max(2.0),
            density_at_x_min: 1.0
                / crate::analysis::avalanches::powerlaw::hurwitz_zeta(c.power_law_alpha, 1.0),
        });
        let exponential = c.map(|c| pdf::ExponentialFit {
            mean: 1.0 / c.exponential_lambda,
            mean_err: f64::NAN,
            x_min: 1.0,
            x_max: longest.max(2.0),
            density_at_x_min: -(-c.exponential_lambda).exp_m1(),
        });
        let label = format!(
            "{} ({} waits, {})",
            d.label,
            wa.count,
            verdict(if above_50 {
                &r.waiting_above_50
            } else {
                &r.waiting_above_mean
            },)
        );
        log_curves.push(pdf::PdfCurve {
            label: label.clone(),
            points: crate::analysis::avalanches::sizes::log_binned_pmf(&wa.times, 5)
                .iter()
                .map(|p| (p.x, p.density))
                .collect(),
            fit: power_law,
            line: false,
        });
        // Bins of a twentieth of the longest wait, at least a step.
        let bin = (longest / 20.0).ceil().max(1.0);
        lin_curves.push(pdf::WaitingCurve {
            label,
            as_rate: false,
            points: crate::analysis::avalanches::sizes::linear_binned_pdf(&times, bin)
                .iter()
                .map(|p| (p.x, p.density))
                .collect(),
            exponential,
            power_law,
        });
    }
    w.png(&format!("{name}_pdf_loglog.png"), |p| {
        pdf::pdf_loglog(
            p,
            &format!("{title} (line: power law fitted with the window)"),
            "waiting time t (steps)",
            &log_curves,
        )
    });
    w.png(&format!("{name}_pdf_linlog.png"), |p| {
        pdf::pdf_semilog(
            p,
            &format!("{title} (lines: fits with the window)"),
            "waiting time t (steps)",
            &lin_curves,
        )
    });
}
