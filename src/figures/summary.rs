//! The text summary `figures` prints and the report shows: per width, each headline
//! number with its error over runs, in the words of the study.

use crate::analysis::field::kinematic_fit::Estimate;
use crate::analysis::results::{FitRegion, Results};

/// Label of a width in legends and file names: "10", "2.5".
pub(crate) fn width_label(d: f64) -> String {
    let s = format!("{d:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A force quantity with its error over runs, as the summary prints it.
fn over_runs(m: &crate::analysis::results::OverRuns) -> String {
    crate::plot::style::format_with_error(m.value, m.error)
}

/// The summary's line of the intruder's load: its mean, the tip's share and fluctuation,
/// the tip load before the avalanches with `N_A > 100` against other steps, and the
/// correlation of the load's drop with `N_A`.
fn intruder_load_line(f: &crate::analysis::results::ForceResults) -> String {
    let e = over_runs;
    let before_large = if f.large_avalanches == 0 {
        format!(
            "tip load {} before every step (no avalanche with N_A > 100)",
            e(&f.tip_load_before_other)
        )
    } else {
        format!(
            "tip load before N_A > 100 {} against {} before other steps ({} avalanche{})",
            e(&f.tip_load_before_large),
            e(&f.tip_load_before_other),
            f.large_avalanches,
            crate::plot::style::plural(f.large_avalanches),
        )
    };
    format!(
        "  forces           {} run{}; load on the intruder {} m_g g, on the tip {} m_g g (fluctuation {}); {before_large}; drop-N_A correlation at lag 0 {}\n",
        f.runs,
        crate::plot::style::plural(f.runs),
        e(&f.intruder_load),
        e(&f.tip_load),
        e(&f.tip_load_fluctuation),
        f.drop_correlation
            .iter()
            .find(|c| c.0 == 0)
            .map_or("-".into(), |c| crate::plot::style::format_with_error(c.1, c.2)),
    )
}

/// A value with its error over runs (and, where given, the fit's own error), as the
/// summary prints it; with one run there is no error over runs, and it says so.
fn with_errors(value: f64, over_runs: f64, fit: Option<f64>) -> String {
    let fit = fit.map_or(String::new(), |f| format!(", fit ± {f:.2}"));
    if !value.is_finite() {
        "none".to_string()
    } else if over_runs.is_finite() {
        format!("{value:.2} ± {over_runs:.2} over runs{fit}")
    } else {
        format!("{value:.2} (one run: no error over runs{fit})")
    }
}

/// An estimate with its error over runs, as [`with_errors`] writes it.
fn estimate(e: &Estimate) -> String {
    with_errors(e.value, e.error, None)
}

/// The text summary printed at the end of `figures`.
pub fn summary(results: &Results) -> String {
    let mut s = String::new();
    for r in &results.widths {
        let a = &r.arches;
        let t = &r.avalanche_tail;
        s.push_str(&format!(
            "{}D = {} d_g: {} run{}\n",
            r.group.as_ref().map_or(String::new(), |g| format!("{g}: ")),
            width_label(r.width),
            r.runs,
            if r.runs == 1 { "" } else { "s" },
        ));
        let whole_points = r
            .fits
            .iter()
            .find(|f| f.region == FitRegion::Whole)
            .map(|f| f.points);
        for f in &r.fits {
            // A band as wide as the cell fits the very bins of `whole`; say so rather than
            // let two equal lines look like two measurements.
            let same_as_whole = f.region == FitRegion::Band && Some(f.points) == whole_points;
            s.push_str(&format!(
                "  kinematic model  {:<8}{} gamma_0 = {} d_g, D_p = {} d_g{}\n",
                f.region.name(),
                if f.region == r.fit_region { "*" } else { " " },
                with_errors(f.gamma_0.value, f.gamma_0.error, Some(f.gamma_0.fit_error)),
                with_errors(f.d_p.value, f.d_p.error, Some(f.d_p.fit_error)),
                if same_as_whole {
                    " (the band holds every bin of the field: the fit of whole)"
                } else {
                    ""
                },
            ));
        }
        s.push_str(&format!(
            "  avalanches       tail alpha = {} (N_A >= {}, {} avalanches); least-squares slope of the log-binned PDF {:.2} ± {:.2}\n",
            with_errors(t.alpha, t.error, Some(t.fit_error)),
            t.x_min,
            t.n_tail,
            t.least_squares_slope.value,
            t.least_squares_slope.error,
        ));
        for (name, w) in [
            ("<N_A>", &r.waiting_above_mean),
            ("50", &r.waiting_above_50),
        ] {
            if w.count == 0 {
                s.push_str(&format!(
                    "  waiting times    N_A > {name} ({:.1}): none\n",
                    w.threshold
                ));
                continue;
            }
            s.push_str(&format!(
                "  waiting times    N_A > {name} ({:.1}): {} times, mean {:.1} steps, {}{}\n",
                w.threshold,
                w.count,
                w.mean,
                verdict(w),
                if w.p_value.is_finite() {
                    format!(" at level {}", w.significance)
                } else {
                    String::new()
                },
            ));
            s.push_str(&waiting_order_line(w));
        }
        if a.arches == 0 {
            s.push_str("  arches           none\n");
        } else {
            s.push_str(&format!(
            "  arches           {} states with an arch (share {}); {} arches: {} collapsed, {} gave way, {} standing at the end{}; lifetime in states: median {} (range {}..{}), tip travel median {:.2} d_g, outliving a tip travel of D/2 {}, of D {}; size mode {}, median {}, range {}..{}; base separation {:.2} d_g, rise {:.2} d_g, span {:.2} d_g (means); {}\n",
            a.states_with_arch,
            estimate(&a.share_of_states),
            a.arches,
            a.collapsed,
            a.gave_way,
            a.standing_at_end,
            if a.lost_from_view > 0 {
                format!(", {} lost from view", a.lost_from_view)
            } else {
                String::new()
            },
            estimate(&a.lifetime_median),
            a.lifetime_min,
            a.lifetime_max,
            a.lifetime_travel_median,
            estimate(&a.outlived_tip_radius),
            estimate(&a.outlived_tip_diameter),
            a.size_mode,
            a.size_median,
            a.size_min,
            a.size_max,
            a.base_separation_mean,
            a.rise_mean,
            a.span_mean,
            match a.waiting_between_collapses.count {
                0 => "no waits between collapses".to_string(),
                1 => format!("1 wait between collapses, {:.1} steps", a.waiting_between_collapses.mean),
                n => format!(
                    "{n} waits between collapses, mean {:.1} steps",
                    a.waiting_between_collapses.mean
                ),
            },
        ));
        }
        for e in [&a.above_100, &a.above_50] {
            s.push_str(&format!(
                "  N_A > {:<3}        {} avalanches; share at an arch's collapse {}, at a full collapse {}; held open before {}; free space before: median area {:.2} d_g^2, height median {:.2} d_g (range {:.2}..{:.2})\n",
                e.threshold,
                e.avalanches,
                estimate(&e.ending_an_arch),
                estimate(&e.breaking_one_fully),
                e.held_open_before,
                e.free_area_before_median,
                e.free_space_before_median,
                e.free_space_before_min,
                e.free_space_before_max,
            ));
        }
        if let Some(f) = &r.forces {
            let e = over_runs;
            s.push_str(&intruder_load_line(f));
            s.push_str(&format!(
                "  forces           f/<f> tail decay beta = {}; at the Coulomb limit {}; balance residual median {:.1e}, p99 {:.1e}, max {:.2}; supports within {:.1e}\n",
                e(&f.force_decay),
                e(&f.at_coulomb_limit),
                f.balance.median,
                f.balance.p99,
                f.balance.max,
                f.balance.supports_error,
            ));
            if let Some(j) = &f.janssen {
                s.push_str(&format!(
                    "  Janssen          saturation length {}, top load {} m_g g/d_g (the lids: {:.2}); K = {} with the walls' full friction, {} as sigma_xx/sigma_yy in the bulk ({} in the last state); mobilised wall friction {} (mu_w {:.3}); the walls' friction carries {} of the weight\n",
                    if j.saturation_length.value.is_infinite() {
                        "unbounded (hydrostatic)".to_string()
                    } else {
                        format!("{} d_g", e(&j.saturation_length))
                    },
                    e(&j.top_load),
                    j.lid_load,
                    e(&j.k),
                    e(&j.k_direct),
                    e(&j.k_direct_last),
                    e(&j.mobilised_wall_friction),
                    j.wall_mu,
                    e(&j.wall_friction_share),
                ));
            }
        }
        if let Some(p) = &r.packing {
            let e = over_runs;
            for (name, st) in [("state 0", &p.initial), ("last state", &p.last)] {
                s.push_str(&format!(
                    "  packing          {name}: phi = {}, Z = {} ({} without rattlers), rattlers {}, fabric anisotropy {}{}\n",
                    e(&st.packing_fraction),
                    e(&st.coordination),
                    e(&st.coordination_without_rattlers),
                    e(&st.rattlers),
                    e(&st.fabric_anisotropy),
                    if p.contacts_from_forces { "" } else { " (contacts from gaps)" },
                ));
            }
        }
    }
    s.push_str("  (* the headline fit region)\n");
    s
}

/// The second line of a waiting-time threshold in the summary: the verdict blind to the
/// run's window, the clustering of the events against their order shuffled in each run and
/// in each quarter, and the rate by quarter.
fn waiting_order_line(w: &crate::analysis::results::WaitingResult) -> String {
    let mut parts = Vec::new();
    if w.uncensored_p_value.is_finite() {
        parts.push(format!(
            "blind to the window: {} ({}), alpha {:.2} against {:.2}",
            w.uncensored_leaning.replace('_', " "),
            vuong_p_text(w.uncensored_p_value),
            w.uncensored_power_law_alpha,
            w.power_law_alpha
        ));
    }
    if let Some(c) = &w.clustering {
        parts.push(format!(
            "an event followed by another in {:.2} of cases (rate {:.2}), against {:.2} shuffled in runs (p {}) and {:.2} in quarters (p {})",
            c.followed,
            c.rate,
            c.followed_shuffled_in_runs,
            p_value_text(c.p_in_runs),
            c.followed_shuffled_in_quarters,
            p_value_text(c.p_in_quarters)
        ));
    }
    if w.rate_by_quarter.iter().any(|q| q.0.is_finite()) {
        let q: Vec<String> = w
            .rate_by_quarter
            .iter()
            .map(|&(v, e)| crate::plot::style::format_with_error(v, e))
            .collect();
        parts.push(format!("share of steps by quarter {}", q.join(", ")));
    }
    if parts.is_empty() {
        return String::new();
    }
    format!("                   {}\n", parts.join("; "))
}

/// A permutation p-value after `p`: `= 0.009`, or `< 0.0010` at its resolution (one over
/// the permutations).
fn p_value_text(p: f64) -> String {
    let floor = 1.0 / (crate::analysis::avalanches::waiting::CLUSTERING_PERMUTATIONS + 1) as f64;
    if p <= floor * 1.0001 {
        format!("< {:.4}", 2.0 * floor)
    } else {
        format!("= {p:.3}")
    }
}

/// Vuong's p-value as the summary, legends and report say it: two decimals, or below the
/// smallest two decimals can show.
pub(crate) fn vuong_p_text(p: f64) -> String {
    if p < 0.005 {
        "p < 0.005".into()
    } else {
        format!("p = {p:.2}")
    }
}

/// A waiting-time verdict with its p-value, as said in legends and the summary.
pub(crate) fn verdict(r: &crate::analysis::results::WaitingResult) -> String {
    use crate::analysis::avalanches::waiting::MIN_WAITING_TIMES;
    if r.p_value.is_finite() {
        format!("{} ({})", r.verdict_in_words(), vuong_p_text(r.p_value))
    } else if r.count < MIN_WAITING_TIMES {
        format!(
            "{}: fewer than {MIN_WAITING_TIMES} times, neither form fitted",
            r.verdict_in_words()
        )
    } else {
        r.verdict_in_words()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::results::{Balance, ForceResults, OverRuns};

    fn forces(runs: usize, large_avalanches: usize) -> ForceResults {
        let m = |value| OverRuns { value, error: 1.0 };
        ForceResults {
            runs,
            intruder_load: m(190.0),
            tip_load: m(228.0),
            tip_load_fluctuation: m(0.357),
            tip_load_before_large: if large_avalanches == 0 {
                OverRuns::unmeasured()
            } else {
                m(347.0)
            },
            tip_load_before_other: m(245.0),
            large_avalanches,
            drop_correlation: vec![(0, -0.25, 0.03)],
            force_decay: m(1.4),
            at_coulomb_limit: m(0.02),
            balance: Balance {
                median: 0.01,
                p99: 0.07,
                max: 1.5,
                supports_error: 0.03,
            },
            janssen: None,
        }
    }

    /// A p-value too small for two decimals is said as a bound, never as "p = 0.00".
    #[test]
    fn a_tiny_p_value_is_said_as_a_bound() {
        assert_eq!(vuong_p_text(1e-9), "p < 0.005");
        assert_eq!(vuong_p_text(0.004), "p < 0.005");
        assert_eq!(vuong_p_text(0.06), "p = 0.06");
    }

    #[test]
    fn a_run_without_a_large_avalanche_has_no_tip_load_before_one() {
        let line = intruder_load_line(&forces(1, 0));
        assert!(line.contains("  forces           1 run;"), "{line}");
        assert!(
            line.contains("tip load 245 ± 1 before every step (no avalanche with N_A > 100)"),
            "{line}"
        );
        assert!(!line.contains("NaN"), "{line}");
    }

    #[test]
    fn the_tip_load_before_large_avalanches_is_set_against_other_steps() {
        let line = intruder_load_line(&forces(8, 1));
        assert!(line.contains("8 runs;"), "{line}");
        assert!(
            line.contains("tip load before N_A > 100 347 ± 1 against 245 ± 1 before other steps (1 avalanche)"),
            "{line}"
        );
        let line = intruder_load_line(&forces(8, 6));
        assert!(line.contains("(6 avalanches)"), "{line}");
    }
}
