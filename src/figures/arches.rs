//! The arches' figures: the arch's size and base against step in each run, the
//! distribution of sizes, and the arches' lifetimes.

use super::names::Drawn;
use crate::analysis::avalanches::sizes::pdf_rows;
use crate::plot::folder::Writer;
use crate::plot::{self, pdf, series::Panel};
use serde::Serialize;

#[derive(Serialize)]
pub(super) struct LifeRow {
    #[serde(rename = "D")]
    width: f64,
    seed: u64,
    arch_id: usize,
    formed: usize,
    last: usize,
    lifetime: usize,
    tip_travel: f64,
    size_formed: usize,
    size_max: usize,
    size_last: usize,
    end: &'static str,
    broken_at_step: Option<usize>,
    avalanche_size: Option<u32>,
    members_moved: Option<usize>,
}

/// Arches: size and free space over N_A against step, the PDFs of sizes and lifetimes,
/// and the table of every arch's life.
pub(super) fn draw_arches(widths: &[Drawn], w: &mut Writer) {
    for d in widths {
        let _e = d.ensemble;
        draw_arch_series(d, w);
    }
    draw_arch_sizes(widths, w);
    draw_arch_lifetimes(widths, w);
}

/// Arch size, free space above the tip and N_A against step, for the run of `e` with the
/// most arch states (it shows arches best).
pub(super) fn draw_arch_series(d: &Drawn, w: &mut Writer) {
    let (e, tag, label) = (d.ensemble, &d.tag, d.label.clone());
    let Some(r) = e
        .runs
        .iter()
        .max_by_key(|r| (r.arches.iter().flatten().count(), std::cmp::Reverse(r.seed)))
    else {
        return;
    };
    let arch_rows = r.arch_rows();
    if !arch_rows.iter().any(|a| a.size > 0) {
        return;
    }
    let panels = vec![
        Panel {
            label: format!("{label}, seed {}: arch size", r.seed),
            y_label: "arch size (discs)".into(),
            series: arch_rows
                .iter()
                .map(|a| (a.state as f64, a.size as f64))
                .collect(),
            log_y: false,
        },
        Panel {
            label: "free space above the tip: area".into(),
            y_label: "area (d_g^2)".into(),
            series: arch_rows
                .iter()
                .map(|a| (a.state as f64, a.free_area))
                .collect(),
            log_y: false,
        },
        Panel {
            label: "free space above the tip: height".into(),
            y_label: "height (d_g)".into(),
            series: arch_rows
                .iter()
                .map(|a| (a.state as f64, a.free_height))
                .collect(),
            log_y: false,
        },
        Panel::avalanches("avalanche size".into(), &r.avalanche_sizes),
    ];
    w.png(&format!("arch_series_{tag}.png"), |p| {
        plot::series::time_series(p, &format!("Arches above the tip, {label}"), &panels)
    });
}

/// The PDF of arch sizes over the states with an arch, every width on one plot.
pub(super) fn draw_arch_sizes(widths: &[Drawn], w: &mut Writer) {
    let mut curves = Vec::new();
    let mut rows = Vec::new();
    for d in widths {
        let e = d.ensemble;
        let sizes: Vec<f64> = e
            .runs
            .iter()
            .flat_map(|r| r.arches.iter().flatten().map(|a| a.size as f64))
            .collect();
        if sizes.is_empty() {
            continue;
        }
        let points = crate::analysis::avalanches::sizes::linear_binned_pdf(&sizes, 1.0);
        rows.extend(pdf_rows(e.width, &points));
        curves.push(pdf::WaitingCurve {
            as_rate: false,
            label: format!("{} ({} states with an arch)", d.label.clone(), sizes.len()),
            points: points.iter().map(|p| (p.x, p.density)).collect(),
            exponential: None,
            power_law: None,
        });
    }
    if !curves.is_empty() {
        w.png("arch_size_pdf.png", |p| {
            pdf::pdf_semilog(p, "Arch sizes", "arch size (discs)", &curves)
        });
        w.csv("arch_size_pdf.csv", &rows);
    }
}

/// Every arch's life as a table row, and the PDF of the broken arches' lifetimes.
pub(super) fn draw_arch_lifetimes(widths: &[Drawn], w: &mut Writer) {
    use crate::analysis::arches::life::ArchEnd;
    let mut curves = Vec::new();
    let mut rows = Vec::new();
    let mut lives = Vec::new();
    for d in widths {
        let e = d.ensemble;
        let mut broken = Vec::new();
        for r in &e.runs {
            for l in &r.history.lives {
                let (step, size, moved) = match l.end {
                    ArchEnd::Broken {
                        step,
                        avalanche_size,
                        members_moved,
                        ..
                    } => (Some(step), Some(avalanche_size), Some(members_moved)),
                    _ => (None, None, None),
                };
                let end = match l.end {
                    ArchEnd::Broken { fully: true, .. } => "collapsed fully",
                    ArchEnd::Broken { fully: false, .. } => "collapsed in part",
                    ArchEnd::GaveWay { .. } => "gave way",
                    ArchEnd::Standing => "standing at the end",
                    ArchEnd::Unobserved { .. } => "lost from view",
                };
                if step.is_some() {
                    broken.push(l.lifetime() as f64);
                }
                lives.push(LifeRow {
                    width: e.width,
                    seed: r.seed,
                    arch_id: l.id,
                    formed: l.formed,
                    last: l.last,
                    lifetime: l.lifetime(),
                    tip_travel: l.tip_travel,
                    size_formed: l.size_formed,
                    size_max: l.size_max,
                    size_last: l.size_last,
                    end,
                    broken_at_step: step,
                    avalanche_size: size,
                    members_moved: moved,
                });
            }
        }
        if broken.is_empty() {
            continue;
        }
        let unbroken = e.runs.iter().map(|r| r.history.lives.len()).sum::<usize>() - broken.len();
        let points = crate::analysis::avalanches::sizes::log_binned_pdf(&broken, 5);
        rows.extend(pdf_rows(e.width, &points));
        curves.push(pdf::PdfCurve {
            line: d.line,
            label: format!(
                "{} ({} arches collapsed, {unbroken} not)",
                d.label.clone(),
                broken.len()
            ),
            points: points.iter().map(|p| (p.x, p.density)).collect(),
            fit: None,
        });
    }
    if !curves.is_empty() {
        w.png("arch_lifetime_pdf.png", |p| {
            pdf::pdf_loglog(
                p,
                "Lifetimes of the collapsed arches",
                "lifetime (rest states)",
                &curves,
            )
        });
        w.csv("arch_lifetime_pdf.csv", &rows);
    }
    if !lives.is_empty() {
        w.csv("arch_lives.csv", &lives);
    }
}
