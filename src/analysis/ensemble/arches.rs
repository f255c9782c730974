//! The arches of an ensemble: how often one stands, its size and shape, its life and
//! its end, and what the large avalanches do to the arches before them.

use super::{Ensemble, RunSummary};
use crate::analysis::arches::life::avalanches_ending_arches;
use crate::analysis::avalanches::sizes::LARGE_AVALANCHE;
use crate::analysis::avalanches::waiting::MIN_WAITING_TIMES;
use crate::analysis::avalanches::waiting::{analyse_waiting_times, ThresholdRule};
use crate::analysis::field::kinematic_fit::Estimate;
use crate::analysis::resample::bootstrap_over_runs;
use crate::analysis::results::{ArchResults, AvalancheArchEnds, CollapseWaits};
use serde::{Deserialize, Serialize};

/// Per-state arch measurement of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArchRow {
    /// Rest state.
    pub state: usize,
    /// Number of discs in the standing arch (0: none).
    pub size: usize,
    /// Distance between the centres of the two base discs, `d_g` (NaN: no arch).
    pub base_separation: f64,
    /// Id of the standing arch in its run (see [`crate::analysis::arches::life::ArchLife`]).
    pub arch_id: Option<usize>,
    /// Age of the standing arch in rest states (0 at formation).
    pub age_states: Option<usize>,
    /// Age of the standing arch in tip travel, `d_g`.
    pub age_travel: Option<f64>,
    /// Height of the arch's highest disc centre above its bases' centres, `d_g` (NaN: no
    /// arch).
    pub rise: f64,
    /// Widest horizontal extent of the space the arch holds open, `d_g` (NaN: no arch).
    pub span: f64,
    /// Area of the free space above the tip, `d_g^2` (0: none; NaN: not judged)
    /// ([`crate::analysis::arches::free_space`]).
    pub free_area: f64,
    /// Height of the free space's highest point above the tip, `d_g` (0: none).
    pub free_height: f64,
    /// Whether the free space is held open (no probe can leave it).
    pub held_open: bool,
}

impl RunSummary {
    /// The arch measurement of every state, as table rows.
    pub fn arch_rows(&self) -> Vec<ArchRow> {
        self.history
            .states
            .iter()
            .enumerate()
            .map(|(state, a)| ArchRow {
                state,
                size: a.as_ref().map_or(0, |a| a.arch.size),
                base_separation: a.as_ref().map_or(f64::NAN, |a| a.arch.base_separation),
                arch_id: a.as_ref().map(|a| a.id),
                age_states: a.as_ref().map(|a| a.age_states),
                age_travel: a.as_ref().map(|a| a.age_travel),
                rise: a.as_ref().map_or(f64::NAN, |a| a.arch.rise),
                span: a.as_ref().map_or(f64::NAN, |a| a.arch.span),
                free_area: self
                    .history
                    .free_space
                    .get(state)
                    .map_or(f64::NAN, |f| f.area),
                free_height: self
                    .history
                    .free_space
                    .get(state)
                    .map_or(f64::NAN, |f| f.height),
                held_open: self
                    .history
                    .free_space
                    .get(state)
                    .is_some_and(|f| f.held_open),
            })
            .collect()
    }
}

impl Ensemble {
    /// Share of the avalanches with `N_A > 100` that end an arch standing before them,
    /// over every run, without errors (`None` without such avalanches): the cheap form of
    /// [`ArchResults::above_100`]'s `ending_an_arch`.
    pub fn share_of_large_avalanches_ending_an_arch(&self) -> Option<f64> {
        let (n, k) = self.runs.iter().fold((0, 0), |(n, k), r| {
            let c = avalanches_ending_arches(&r.history, &r.avalanche_sizes, LARGE_AVALANCHE);
            (n + c.0, k + c.1)
        });
        (n > 0).then(|| k as f64 / n as f64)
    }

    pub(super) fn arch_results(&self) -> ArchResults {
        let all: Vec<usize> = (0..self.runs.len()).collect();
        let arches = || self.runs.iter().flat_map(|r| r.arches.iter().flatten());
        let sizes: Vec<usize> = arches().map(|a| a.size).collect();
        let mut counts = std::collections::BTreeMap::new();
        for &s in &sizes {
            *counts.entry(s).or_insert(0usize) += 1;
        }
        let size_mode = counts
            .iter()
            .max_by_key(|(s, c)| (**c, std::cmp::Reverse(**s)))
            .map_or(0, |(s, _)| *s);
        let separations: Vec<f64> = arches().map(|a| a.base_separation).collect();
        let mean = |v: Vec<f64>| {
            if v.is_empty() {
                f64::NAN
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            }
        };
        let width = self.width;
        let outlived = |factor: f64| {
            move |drawn: &[usize]| {
                let broken: Vec<f64> = drawn
                    .iter()
                    .flat_map(|&i| self.runs[i].history.lives.iter())
                    .filter(|l| l.collapsed())
                    .map(|l| l.tip_travel)
                    .collect();
                (!broken.is_empty()).then(|| {
                    broken
                        .iter()
                        .filter(|&&t| t >= factor * width - 1e-9)
                        .count() as f64
                        / broken.len() as f64
                })
            }
        };
        let lives = |drawn: &[usize]| -> Vec<&crate::analysis::arches::life::ArchLife> {
            drawn
                .iter()
                .flat_map(|&i| self.runs[i].history.lives.iter())
                .collect()
        };
        let broken_lifetimes = |drawn: &[usize]| -> Vec<f64> {
            lives(drawn)
                .iter()
                .filter(|l| l.collapsed())
                .map(|l| l.lifetime() as f64)
                .collect()
        };
        let state_share = |drawn: &[usize]| {
            let (with, total) = drawn.iter().fold((0usize, 0usize), |(w, t), &i| {
                let a = &self.runs[i].arches;
                (w + a.iter().flatten().count(), t + a.len())
            });
            (total > 0).then(|| with as f64 / total as f64)
        };
        let all_lives = lives(&all);
        let lifetimes = broken_lifetimes(&all);
        let travels: Vec<f64> = all_lives
            .iter()
            .filter(|l| l.collapsed())
            .map(|l| l.tip_travel)
            .collect();
        ArchResults {
            states_with_arch: sizes.len(),
            share_of_states: self.with_run_error(state_share),
            size_mode,
            size_min: sizes.iter().copied().min().unwrap_or(0),
            size_max: sizes.iter().copied().max().unwrap_or(0),
            size_median: crate::analysis::median(sizes.iter().map(|&s| s as f64))
                .unwrap_or(f64::NAN),
            base_separation_mean: mean(separations),
            rise_mean: mean(arches().map(|a| a.rise).collect()),
            span_mean: mean(arches().map(|a| a.span).collect()),
            arches: all_lives.len(),
            collapsed: lifetimes.len(),
            gave_way: all_lives
                .iter()
                .filter(|l| {
                    matches!(
                        l.end,
                        crate::analysis::arches::life::ArchEnd::GaveWay { .. }
                    )
                })
                .count(),
            standing_at_end: all_lives
                .iter()
                .filter(|l| l.end == crate::analysis::arches::life::ArchEnd::Standing)
                .count(),
            lost_from_view: all_lives
                .iter()
                .filter(|l| {
                    matches!(
                        l.end,
                        crate::analysis::arches::life::ArchEnd::Unobserved { .. }
                    )
                })
                .count(),
            lifetime_median: self.with_run_error(|d| crate::analysis::median(broken_lifetimes(d))),
            lifetime_min: lifetimes
                .iter()
                .copied()
                .reduce(f64::min)
                .unwrap_or(f64::NAN),
            lifetime_max: lifetimes
                .iter()
                .copied()
                .reduce(f64::max)
                .unwrap_or(f64::NAN),
            lifetime_travel_median: crate::analysis::median(travels).unwrap_or(f64::NAN),
            outlived_tip_radius: self.with_run_error(outlived(0.5)),
            outlived_tip_diameter: self.with_run_error(outlived(1.0)),
            size_at_collapse_median: crate::analysis::median(
                all_lives
                    .iter()
                    .filter(|l| l.collapsed())
                    .map(|l| l.size_last as f64),
            )
            .unwrap_or(f64::NAN),
            waiting_between_collapses: self.collapse_waits(),
            above_100: self.avalanche_arch_ends(LARGE_AVALANCHE),
            above_50: self.avalanche_arch_ends(
                crate::analysis::avalanches::waiting::ARCH_WAITING_THRESHOLD as u32,
            ),
        }
    }

    /// The waiting times between consecutive collapses within each run, pooled.
    fn collapse_waits(&self) -> CollapseWaits {
        // Each run as a series with 1 at the steps of a collapse: the waiting times above
        // a threshold of one half are the times between collapses.
        let per_run: Vec<Vec<u32>> = self
            .runs
            .iter()
            .map(|r| {
                let mut series = vec![0u32; r.avalanche_sizes.len()];
                for step in r.history.collapse_steps() {
                    if let Some(s) = step.checked_sub(1).and_then(|i| series.get_mut(i)) {
                        *s = 1;
                    }
                }
                series
            })
            .collect();
        let w = analyse_waiting_times(&per_run, ThresholdRule::Fixed(0.5), 1);
        let c = w
            .comparison
            .as_ref()
            .filter(|_| w.count >= MIN_WAITING_TIMES);
        CollapseWaits {
            count: w.count,
            mean: w.mean().unwrap_or(f64::NAN),
            median: crate::analysis::median(w.times.iter().map(|&t| f64::from(t)))
                .unwrap_or(f64::NAN),
            log_likelihood_ratio: c.map_or(f64::NAN, |c| c.log_likelihood_ratio),
            p_value: c.map_or(f64::NAN, |c| c.p_value),
        }
    }

    /// The value of `statistic` over every run, with its standard deviation over
    /// resamples of the runs.
    fn with_run_error(&self, statistic: impl Fn(&[usize]) -> Option<f64>) -> Estimate {
        let all: Vec<usize> = (0..self.runs.len()).collect();
        Estimate {
            value: statistic(&all).unwrap_or(f64::NAN),
            error: bootstrap_over_runs(self.runs.len(), self.options.bootstrap, statistic)
                .unwrap_or(f64::NAN),
        }
    }

    /// What the avalanches with `N_A > large` did to the arches standing before them.
    fn avalanche_arch_ends(&self, large: u32) -> AvalancheArchEnds {
        let counts: Vec<(usize, usize, usize)> = self
            .runs
            .iter()
            .map(|r| avalanches_ending_arches(&r.history, &r.avalanche_sizes, large))
            .collect();
        let counts = &counts;
        let share = |pick: fn(&(usize, usize, usize)) -> usize| {
            move |drawn: &[usize]| {
                let n: usize = drawn.iter().map(|&i| counts[i].0).sum();
                let k: usize = drawn.iter().map(|&i| pick(&counts[i])).sum();
                (n > 0).then(|| k as f64 / n as f64)
            }
        };
        let before: Vec<crate::analysis::arches::life::FreeSpaceRow> = self
            .runs
            .iter()
            .flat_map(|r| {
                r.avalanche_sizes
                    .iter()
                    .enumerate()
                    .filter(|(_, &n)| n > large)
                    .filter_map(|(i, _)| r.history.free_space.get(i).copied())
            })
            .collect();
        let heights: Vec<f64> = before.iter().map(|f| f.height).collect();
        AvalancheArchEnds {
            threshold: large,
            avalanches: counts.iter().map(|c| c.0).sum(),
            ending_an_arch: self.with_run_error(share(|c| c.1)),
            breaking_one_fully: self.with_run_error(share(|c| c.2)),
            held_open_before: before.iter().filter(|f| f.held_open).count(),
            free_area_before_median: crate::analysis::median(before.iter().map(|f| f.area))
                .unwrap_or(f64::NAN),
            free_space_before_median: crate::analysis::median(heights.iter().copied())
                .unwrap_or(f64::NAN),
            free_space_before_min: heights.iter().copied().reduce(f64::min).unwrap_or(f64::NAN),
            free_space_before_max: heights.iter().copied().reduce(f64::max).unwrap_or(f64::NAN),
        }
    }
}
