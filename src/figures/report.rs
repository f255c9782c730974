//! `index.html`: the report of a `figures` pass that a person opens in a browser. It shows
//! the summary of every width with its errors over runs, every figure with a caption that
//! says what it shows and how it was made, the tables written beside them, and the settings
//! and provenance of the runs (versions, scenes, seeds, engine).
//!
//! The page is one self-contained file: the figures are embedded as data URIs, the style
//! is inline, and there is no script and no link to the network.

use crate::analysis::ensemble::Ensemble;
use crate::analysis::results::{Measured, Results, WidthResults};
use crate::output::run_folder::RunFolder;
use crate::output::run_record::{RunInfo, Source};
use base64::Engine as _;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What a file of the figures folder shows and how it was made, in one sentence; `None`
/// for a file the report does not know.
pub fn caption(file: &str) -> Option<String> {
    // A per-width figure is named `stem_TAG.ext`, its tag `D2.5`, `sim-D2.5` or `D2.5-scene`.
    let tagged = |stem: &str, ext: &str| {
        file.strip_prefix(stem)
            .and_then(|rest| rest.strip_suffix(ext))
            .map(tag_label)
    };
    if let Some(t) = tagged("displacement_map_", ".png") {
        return Some(format!(
            "{t}: the ensemble mean of each disc's vertical displacement between state 0 and \
             the last state, at the disc's initial position, on square bins (grey: no disc); \
             symmetric-logarithmic colour scale, d_g."
        ));
    }
    if let Some(t) = tagged("displacement_map_", ".csv") {
        return Some(format!(
            "{t}: the binned mean displacement of the map, with its count of discs per bin."
        ));
    }
    if let Some(t) = tagged("fit_residual_map_", ".png") {
        return Some(format!(
            "{t}: the mean displacement minus the headline fit of the kinematic model, above \
             the tip where the model is defined: where the model fails."
        ));
    }
    if let Some(t) = tagged("arch_series_", ".png") {
        return Some(format!(
            "{t}: for the run with the most arches, the standing arch's size, the free space's area and \
             height above the tip, and N_A against step."
        ));
    }
    if let Some(t) = tagged("intruder_load_", ".png") {
        return Some(format!(
            "{t}: for the run with the most avalanches above 100, the downward load of the discs \
             on the round tip and on the whole intruder (m_g g; negative: held up by the friction \
             along its sides), and N_A, against step."
        ));
    }
    if let Some(t) = tagged("intruder_load_", ".csv") {
        return Some(format!(
            "{t}: every run's loads at every rest state: on the tip and the intruder (m_g g), \
             the share of contacts at the Coulomb limit, the share of the weight the walls' \
             friction carries, and N_A of the step into the state."
        ));
    }
    for (stem, what) in [
        ("stress_yy_", "the vertical stress sigma_yy"),
        ("stress_xx_", "the horizontal stress sigma_xx"),
        ("stress_xy_", "the shear stress sigma_xy"),
    ] {
        if let Some(t) = tagged(stem, ".png") {
            return Some(format!(
                "{t}: {what} of the Love–Weber stress (compression positive, m_g g / d_g) on \
                 2 d_g bins in the frame of the tip (tip at y = 0), the mean over every rest \
                 state of every run, each bin over the states in which it lay within the pile, a bin clear of the floor and the lids."
            ));
        }
    }
    if let Some(t) = tagged("stress_map_", ".csv") {
        return Some(format!(
            "{t}: the bins of the stress maps: sigma_xx, sigma_yy and sigma_xy (m_g g / d_g) in \
             the tip's frame."
        ));
    }
    for (stem, what) in [
        (
            "packing_fraction_",
            "the local packing fraction (sampled coverage of each 2.5 d_g bin)",
        ),
        (
            "coordination_",
            "the mean number of contacts of the discs centred in each 2.5 d_g bin",
        ),
    ] {
        for (end, which) in [("_initial.png", "state 0"), ("_last.png", "the last state")] {
            if let Some(t) = tagged(stem, end) {
                return Some(format!(
                    "{t}: {what}, of {which}, over every run; the intruder outlined at its tip \
                     in that state."
                ));
            }
        }
    }
    if let Some(t) = tagged("structure_map_", ".csv") {
        return Some(format!(
            "{t}: the bins of the packing-fraction and coordination maps of state 0 and of the \
             last state."
        ));
    }
    if file == "sweep_alpha_arches.png" {
        return Some(
            "The avalanche-size tail exponent against the swept value with errors over runs \
             (left axis), its fitted step between two plateaus with the change point and its \
             16-84% interval, and the share of rest states holding an arch (right axis, \
             squares): the study's figure 4c."
                .into(),
        );
    }
    if let Some(name) = file
        .strip_prefix("sweep_")
        .and_then(|r| r.strip_suffix(".png"))
    {
        return Some(format!(
            "The sweep's {} against the swept value, with errors over runs.",
            name.replace('_', " ")
        ));
    }
    let text = match file {
        "profile_y3.png" => "The mean vertical displacement along the line y = 3 (discs within 0.5 d_g of it), every D, with the fitted kinematic model drawn over the data.",
        "profile_x0.png" => "The mean vertical displacement along the intruder's axis x = 0 (discs within 0.5 d_g of it), every D, with the fitted kinematic model drawn over the data.",
        "profile_y3.csv" | "profile_x0.csv" => "The profile's points: position, mean, standard error, count and the model's value.",
        "gamma0_vs_D.png" => "The headline fit's amplitude gamma_0 of the kinematic model against the intruder width D, with errors over runs.",
        "Dp_vs_D.png" => "The headline fit's diffusion length D_p of the kinematic model against the intruder width D, with errors over runs.",
        "alpha_vs_D.png" => "The avalanche-size tail exponent against the intruder width D with errors over runs (left axis), and the share of rest states holding an arch (right axis, squares): the study's figure 4c.",
        "fit_regions.png" => "gamma_0 and D_p fitted over every fit region (whole, profiles, band) against D, side by side.",
        "avalanche_series.png" => "N_A, the number of discs that moved farther than one step (d_g/16) in a step, against step, for the first run of each width.",
        "avalanche_pdf.png" => "The probability density of N_A in logarithmic bins, log-log, with the power-law tail fitted by maximum likelihood above its objectively chosen cut-off; the exponents are in the legend.",
        "avalanche_pdf.csv" => "The log-binned PDF of N_A of every width.",
        "waiting_above_mean.png" => "The survival function of the waiting times (steps) between avalanches larger than the mean <N_A>, log-linear and log-log, with the fitted exponential (solid) and power law (dashed) and each verdict's p-value in the legend.",
        "waiting_above_50.png" => "The survival function of the waiting times (steps) between avalanches with N_A > 50, log-linear and log-log, with the fitted exponential (solid) and power law (dashed) and each verdict's p-value in the legend.",
        "waiting_above_mean_pdf_loglog.png" | "waiting_above_50_pdf_loglog.png" => "The probability of each waiting time (steps) between the large avalanches, in logarithmic bins on log-log axes (each bin's share over the whole numbers it holds), with the power law fitted with the run's window taken into account: the histogram holds the complete waits, which a run's end thins at long times, so the line lies above it there.",
        "waiting_above_mean_pdf_linlog.png" | "waiting_above_50_pdf_linlog.png" => "The density of the waiting times (steps) between the large avalanches in linear bins on lin-log axes, where an exponential is a straight line, with both forms fitted with the run's window taken into account (solid: exponential, dashed: power law).",
        "waiting_above_mean_pdf.csv" | "waiting_above_50_pdf.csv" => "The binned PDF of the waiting times (1-step bins).",
        "waiting_above_mean_survival.csv" | "waiting_above_50_survival.csv" => "The survival function of the waiting times with both fitted forms.",
        "arch_size_pdf.png" => "The probability density of the arch size (discs from base to base) over the rest states with an arch.",
        "arch_size_pdf.csv" => "The PDF of arch sizes.",
        "arch_lifetime_pdf.png" => "The probability density of the lifetimes (rest states) of the arches that collapsed, log-log.",
        "arch_lifetime_pdf.csv" => "The PDF of arch lifetimes.",
        "arch_lives.csv" => "Every arch's life: the state it formed, its last state, the tip's travel, its size at formation, largest and last, how it ended, the step of its collapse, that step's N_A and the discs that moved.",
        "series.csv" => "Every rest state of every run: N_A, the standing arch's size, base separation, id and age, and the free space above the tip.",
        "sweep_change_points.csv" => "Where each fitted quantity steps along the swept field.",
        "force_pdf.png" => "The probability density of the normal forces between discs over every rest state, f over the mean of its state's 5 d_g band of depth, log-linear, with the exponential tail fitted by maximum likelihood above f = <f>; the decay rate beta is in the legend.",
        "force_pdf.csv" => "The PDF of f / <f> of every width (bins of 0.1).",
        "janssen.png" => "The vertical stress sigma_yy of state 0 in horizontal slices of the whole width, 2 d_g high, against depth below the lids, mean over runs with its standard error, and Janssen's profile fitted to it above the tip (weight per area as measured; below the tip the intruder holds up weight too); its saturation length lambda is in the legend.",
        "janssen.csv" => "The slices of Janssen's profile: depth, sigma_yy with its error, sigma_xx, the discs' weight per area, and the fitted profile.",
        "pressure_axis.png" => "The pressure (sigma_xx + sigma_yy) / 2 in the 2 d_g column of bins over the intruder's axis against height above the tip, mean over states and runs, with its standard error over runs.",
        "pressure_axis.csv" => "The pressure along the axis above the tip.",
        "results.ron" => "Every fitted value with its errors, per width (Rust's RON; the fields: docs/results.md).",
        "results.json" => "The same results as results.ron, as JSON for Python's json (docs/python.md).",
        _ => return None,
    };
    Some(text.to_string())
}

/// A figure's tag in words: `sim-D2.5` is "sim, D = 2.5", `D10-d10` is "D = 10, scene d10".
fn tag_label(tag: &str) -> String {
    tag.split('-')
        .map(|part| match part.strip_prefix('D') {
            Some(d) if d.starts_with(|c: char| c.is_ascii_digit()) => format!("D = {d}"),
            _ => part.to_string(),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The report's file name, written last of a `figures` pass.
pub const INDEX: &str = "index.html";

/// Writes `index.html` into `out` from the results, the ensembles they came from and the
/// files written beside it (in the order written), and returns its path.
pub fn write(
    out: &Path,
    results: &Results,
    ensembles: &[Ensemble],
    written: &[PathBuf],
    skipped: &[String],
) -> Result<PathBuf, crate::output::atomic::WriteError> {
    let path = out.join(INDEX);
    let html = page(results, ensembles, written, skipped);
    crate::output::atomic::write_atomic(&path, |w| std::io::Write::write_all(w, html.as_bytes()))?;
    Ok(path)
}

/// The page.
fn page(
    results: &Results,
    ensembles: &[Ensemble],
    written: &[PathBuf],
    skipped: &[String],
) -> String {
    let mut s = String::new();
    s.push_str(concat!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n",
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n",
        "<title>intruder: figures</title>\n<style>\n",
        "body{font-family:system-ui,-apple-system,'Segoe UI',Helvetica,Arial,sans-serif;",
        "max-width:1200px;margin:0 auto;padding:1em 1.5em;color:#111;line-height:1.4}\n",
        "h1{font-size:1.6em}h2{margin-top:1.8em;border-bottom:1px solid #ccc}\n",
        "table{border-collapse:collapse;margin:0.5em 0;font-size:0.92em}\n",
        "th,td{border:1px solid #ccc;padding:0.25em 0.6em;text-align:left;vertical-align:top}\n",
        "th{background:#f3f3f3}td.n{text-align:right;font-variant-numeric:tabular-nums}\n",
        "figure{margin:1.5em 0;border-top:1px solid #eee;padding-top:0.8em}\n",
        "figure img{max-width:100%;height:auto;display:block;margin:0 auto}\n",
        "figcaption{margin-top:0.4em}code{font-size:0.95em}\n",
        "pre{background:#f7f7f7;padding:0.8em;overflow-x:auto;font-size:0.85em}\n",
        "</style>\n</head>\n<body>\n<h1>intruder: figures</h1>\n",
    ));
    let _ = writeln!(
        s,
        "<p>{} width{} analysed by intruder {}. Lengths in <i>d<sub>g</sub></i>, the small \
         disc's diameter; an error after ± is the standard error over runs.</p>",
        results.widths.len(),
        if results.widths.len() == 1 { "" } else { "s" },
        escape(crate::output::run_record::INTRUDER_VERSION),
    );
    summary_table(&mut s, results);
    let _ = writeln!(
        s,
        "<details><summary>The full summary, as <code>intruder figures</code> printed \
         it</summary>\n<pre>{}</pre></details>",
        escape(&super::summary::summary(results))
    );

    s.push_str("<h2>Figures</h2>\n");
    for file in written.iter().filter(|p| extension(p) == "png") {
        figure(&mut s, file);
    }
    s.push_str("<h2>Tables</h2>\n<table>\n<tr><th>file</th><th>content</th></tr>\n");
    for file in written.iter().filter(|p| extension(p) != "png") {
        let name = file_name(file);
        let _ = writeln!(
            s,
            "<tr><td><a href=\"{0}\"><code>{0}</code></a></td><td>{1}</td></tr>",
            escape(&name),
            with_subscripts(&escape(
                &caption(&name).unwrap_or_else(|| "(no caption)".into())
            ))
        );
    }
    s.push_str("</table>\n");

    provenance(&mut s, ensembles, skipped);
    s.push_str("</body>\n</html>\n");
    s
}

/// The headline numbers of every width, one row each.
fn summary_table(s: &mut String, results: &Results) {
    let grouped = results.widths.iter().any(|w| w.group.is_some());
    s.push_str("<h2>Summary</h2>\n<table>\n<tr>");
    if grouped {
        s.push_str("<th>group</th>");
    }
    s.push_str(concat!(
        "<th>D</th><th>scene</th><th>runs</th><th>fit region</th>",
        "<th>gamma_0 (d<sub>g</sub>)</th><th>D_p (d<sub>g</sub>)</th>",
        "<th>tail exponent alpha</th><th>waiting times, N_A &gt; &lt;N_A&gt;</th>",
        "<th>waiting times, N_A &gt; 50</th><th>share of states with an arch</th>",
        "<th>share of N_A &gt; 100 ending an arch</th></tr>\n"
    ));
    for w in &results.widths {
        s.push_str("<tr>");
        if grouped {
            let _ = write!(s, "<td>{}</td>", escape(w.group.as_deref().unwrap_or("")));
        }
        let _ = writeln!(
            s,
            "<td class=n>{}</td><td>{}</td><td class=n>{}</td><td>{}</td><td class=n>{}</td>\
             <td class=n>{}</td><td class=n>{}</td><td>{}</td><td>{}</td><td class=n>{}</td>\
             <td class=n>{}</td></tr>",
            w.width,
            escape(&w.scene),
            w.runs,
            w.fit_region.name(),
            measured(&w.gamma_0, 3),
            measured(&w.d_p, 3),
            plus_minus(w.avalanche_tail.alpha, w.avalanche_tail.error, 2),
            waiting(w, false),
            waiting(w, true),
            plus_minus(
                w.arches.share_of_states.value,
                w.arches.share_of_states.error,
                2
            ),
            plus_minus(
                w.arches.above_100.ending_an_arch.value,
                w.arches.above_100.ending_an_arch.error,
                2
            ),
        );
    }
    s.push_str("</table>\n");
}

/// A waiting-time verdict: the preferred form and its p-value, with the count.
fn waiting(w: &WidthResults, above_50: bool) -> String {
    let r = if above_50 {
        &w.waiting_above_50
    } else {
        &w.waiting_above_mean
    };
    let p = if r.p_value.is_finite() {
        format!(", {}", super::summary::vuong_p_text(r.p_value))
    } else {
        String::new()
    };
    format!("{} ({} waits{p})", escape(&r.verdict_in_words()), r.count)
}

fn measured(m: &Measured, decimals: usize) -> String {
    plus_minus(m.value, m.error, decimals)
}

/// `value ± error`, `-` for a value the data cannot give.
fn plus_minus(value: f64, error: f64, decimals: usize) -> String {
    if !value.is_finite() {
        "-".into()
    } else if error.is_finite() {
        format!("{value:.decimals$} ± {error:.decimals$}")
    } else {
        format!("{value:.decimals$}")
    }
}

/// One figure, embedded, with its caption.
fn figure(s: &mut String, file: &Path) {
    let name = file_name(file);
    let Ok(bytes) = std::fs::read(file) else {
        let _ = writeln!(
            s,
            "<p><code>{}</code>: could not be read</p>",
            escape(&name)
        );
        return;
    };
    let caption = caption(&name).unwrap_or_else(|| "(no caption)".into());
    let _ = writeln!(
        s,
        "<figure id=\"{0}\"><img src=\"data:image/png;base64,{1}\" alt=\"{0}\">\n\
         <figcaption><code>{0}</code>: {2}</figcaption></figure>",
        escape(&name),
        base64::engine::general_purpose::STANDARD.encode(bytes),
        with_subscripts(&escape(&caption))
    );
}

/// Where the runs came from: per ensemble, the scene, the engine and its settings, the
/// versions and the seeds; then the runs left out.
fn provenance(s: &mut String, ensembles: &[Ensemble], skipped: &[String]) {
    let grouped = ensembles.iter().any(|e| e.group.is_some());
    s.push_str("<h2>Runs</h2>\n<table>\n<tr>");
    if grouped {
        s.push_str("<th>group</th>");
    }
    s.push_str(concat!(
        "<th>D</th><th>scene</th><th>source</th>",
        "<th>versions</th><th>packing</th><th>settings</th><th>seeds</th><th>folders</th></tr>\n"
    ));
    for e in ensembles {
        let infos: Vec<RunInfo> = e
            .runs
            .iter()
            .filter_map(|r| RunFolder::new(&r.dir).read_info().ok())
            .collect();
        let mut versions: Vec<String> = infos
            .iter()
            .map(|i| {
                format!(
                    "intruder {}, rapier2d {}",
                    i.intruder_version, i.rapier2d_version
                )
            })
            .collect();
        versions.sort();
        versions.dedup();
        let mut sources: Vec<String> = infos.iter().map(|i| source(&i.source)).collect();
        sources.sort();
        sources.dedup();
        let settings = infos.first().map_or(String::new(), |i| {
            let v = &i.scene;
            format!(
                "{} discs, cell {} x {}, {} steps of {}, {} lids of total weight {} x the discs', \
                 friction {} (walls {}); solver dt {} s, {} iterations, contacts {} Hz (walls {} \
                 Hz), rest below {} d_g/s for {} s",
                v.discs.count,
                v.cell.width,
                v.cell.height,
                v.intruder.steps,
                v.intruder.step,
                v.lids.count,
                v.lids.weight,
                v.material.friction,
                v.material.wall_friction,
                v.solver.dt,
                v.solver.iterations,
                v.solver.contact_frequency,
                v.solver.static_contact_frequency,
                v.solver.sleep_velocity,
                v.solver.sleep_time
            )
        });
        let mut packings: Vec<String> = infos.iter().map(|i| i.scene.packing.in_words()).collect();
        packings.sort();
        packings.dedup();
        let mut seeds: Vec<u64> = e.runs.iter().map(|r| r.seed).collect();
        seeds.sort_unstable();
        let folders: Vec<String> = {
            let mut f: Vec<String> = e
                .runs
                .iter()
                .map(|r| r.dir.parent().unwrap_or(&r.dir).display().to_string())
                .collect();
            f.sort();
            f.dedup();
            f
        };
        s.push_str("<tr>");
        if grouped {
            let _ = write!(s, "<td>{}</td>", escape(e.group.as_deref().unwrap_or("")));
        }
        let _ = writeln!(
            s,
            "<td class=n>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td>{}</td><td><code>{}</code></td></tr>",
            e.width,
            escape(&e.scene_name),
            escape(&sources.join("; ")),
            escape(&versions.join("; ")),
            escape(&packings.join("; ")),
            escape(&settings),
            escape(&seed_ranges(&seeds)),
            escape(&folders.join(", ")),
        );
    }
    s.push_str("</table>\n");
    if !skipped.is_empty() {
        s.push_str("<p>Runs left out:</p>\n<ul>\n");
        for r in skipped {
            let _ = writeln!(s, "<li>{}</li>", escape(r));
        }
        s.push_str("</ul>\n");
    }
}

/// Where a run's states came from, in words.
fn source(source: &Source) -> String {
    match source {
        Source::Simulation => "simulation (rapier2d)".into(),
        Source::Experiment { tracks, .. } => format!("experiment (tracks {tracks})"),
        Source::Dem {
            engine, version, ..
        } => format!("DEM ({engine} {version})"),
        Source::ContactDynamics { settings } => {
            format!(
                "contact dynamics (dt {} s, tolerance {})",
                settings.dt, settings.tolerance
            )
        }
    }
}

/// Seeds as ranges: `1..8, 10, 12..13`.
pub fn seed_ranges(seeds: &[u64]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < seeds.len() {
        let mut j = i;
        while j + 1 < seeds.len() && seeds[j + 1] == seeds[j] + 1 {
            j += 1;
        }
        parts.push(if j > i {
            format!("{}..{}", seeds[i], seeds[j])
        } else {
            seeds[i].to_string()
        });
        i = j + 1;
    }
    parts.join(", ")
}

fn extension(p: &Path) -> String {
    p.extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_default()
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Text as HTML shows it.
/// Escaped text with the units written as the figures write them: the `g` of `d_g` and
/// `m_g` as a subscript.
fn with_subscripts(escaped: &str) -> String {
    crate::plot::subscripts::UNITS
        .iter()
        .fold(escaped.to_string(), |text, unit| {
            let (base, sub) = unit.split_once('_').expect("a unit holds `_`");
            text.replace(unit, &format!("{base}<sub>{sub}</sub>"))
        })
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_are_written_as_ranges() {
        assert_eq!(seed_ranges(&[1, 2, 3, 5, 7, 8]), "1..3, 5, 7..8");
        assert_eq!(seed_ranges(&[4]), "4");
        assert_eq!(seed_ranges(&[]), "");
    }

    #[test]
    fn every_figure_family_has_a_caption_and_others_none() {
        for f in [
            "displacement_map_D2.5.png",
            "displacement_map_sim-D10.png",
            "fit_residual_map_D5.png",
            "arch_series_D2.5.png",
            "sweep_gamma0.png",
            "sweep_alpha_arches.png",
            "alpha_vs_D.png",
            "profile_y3.png",
            "waiting_above_50.png",
            "results.json",
        ] {
            assert!(caption(f).is_some(), "{f}");
        }
        assert!(caption("displacement_map_D2.5.png")
            .unwrap()
            .starts_with("D = 2.5:"));
        assert!(caption("displacement_map_sim-D10.png")
            .unwrap()
            .starts_with("sim, D = 10:"));
        assert_eq!(caption("unknown.png"), None);
    }

    #[test]
    fn text_is_escaped() {
        assert_eq!(escape("<N_A> & \"x\""), "&lt;N_A&gt; &amp; &quot;x&quot;");
    }
}
