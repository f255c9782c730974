//! The forces and the structure of an ensemble: its runs' reduced forces gathered into
//! the width's force and packing results.

use super::Ensemble;
use crate::analysis::avalanches::sizes::LARGE_AVALANCHE;
use crate::analysis::forces::statistics::{
    janssen_of, LogHistogram, RunForces, FORCE_BIN, FORCE_MAX, LAGS,
};
use crate::analysis::forces::stress::JanssenFit;
use crate::analysis::packing::state::Structure;
use crate::analysis::packing::structure::RunStructure;
use crate::analysis::resample::standard_deviation;
use crate::analysis::results::{
    Balance, ForceResults, JanssenResults, OverRuns, PackingResults, StructureResults,
};

impl Ensemble {
    /// The runs with force files, each with its avalanche sizes.
    pub fn runs_with_forces(
        &self,
    ) -> Vec<(&crate::analysis::forces::statistics::RunForces, &[u32])> {
        self.runs
            .iter()
            .filter_map(|r| r.forces.as_ref().map(|f| (f, &r.avalanche_sizes[..])))
            .collect()
    }

    /// The force results of the runs with force files (`None`: no run has them).
    pub fn force_results(&self) -> Option<crate::analysis::results::ForceResults> {
        force_results(
            &self.runs_with_forces(),
            self.lid_load.unwrap_or(f64::NAN),
            self.cell_width,
            self.wall_mu,
            self.options.bootstrap,
        )
    }

    /// The structure of the first and last states (`None`: no run could be measured).
    pub fn packing_results(&self) -> Option<crate::analysis::results::PackingResults> {
        let runs: Vec<_> = self
            .runs
            .iter()
            .filter_map(|r| r.structure.as_ref())
            .collect();
        packing_results(&runs, self.options.bootstrap)
    }

    /// The lids' weight per cell width, the disc–wall friction and the cell width:
    /// Janssen's inputs.
    pub fn janssen_inputs(&self) -> (f64, f64, f64) {
        (
            self.lid_load.unwrap_or(f64::NAN),
            self.wall_mu,
            self.cell_width,
        )
    }
}

fn mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (n, s) = v
        .filter(|x| x.is_finite())
        .fold((0usize, 0.0), |(n, s), x| (n + 1, s + x));
    (n > 0).then(|| s / n as f64)
}

/// The packing results of the runs' structures.
pub fn packing_results(runs: &[&RunStructure], bootstrap: usize) -> Option<PackingResults> {
    if runs.is_empty() {
        return None;
    }
    let n = runs.len();
    let of = |slot: usize, f: fn(&Structure) -> f64| {
        OverRuns::of(n, bootstrap, |drawn| {
            mean(drawn.iter().map(|&i| f(&runs[i].states[slot])))
        })
    };
    let state = |slot| StructureResults {
        packing_fraction: of(slot, |s| s.packing_fraction),
        coordination: of(slot, |s| s.coordination),
        coordination_without_rattlers: of(slot, |s| s.coordination_without_rattlers),
        rattlers: of(slot, |s| s.rattlers),
        fabric_anisotropy: of(slot, |s| s.fabric_anisotropy),
    };
    Some(PackingResults {
        runs: n,
        contacts_from_forces: runs.iter().all(|r| r.from_forces),
        initial: state(0),
        last: state(1),
    })
}

/// The tip load's drops `L(k-1) - L(k)` paired with `N_A(k + lag)`, `k` over the steps.
fn drop_pairs(f: &RunForces, sizes: &[u32], lag: i32) -> Vec<(f64, f64)> {
    let l = &f.tip_load;
    (1..l.len())
        .filter_map(|k| {
            let j = k as i64 + lag as i64;
            // N_A(j) is sizes[j - 1], for steps j = 1..=steps.
            let n = usize::try_from(j - 1).ok().and_then(|j| sizes.get(j))?;
            Some((l[k - 1] - l[k], *n as f64))
        })
        .collect()
}

fn pearson(pairs: &[(f64, f64)]) -> Option<f64> {
    let pairs: Vec<&(f64, f64)> = pairs
        .iter()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    if pairs.len() < 3 {
        return None;
    }
    let n = pairs.len() as f64;
    let (mx, my) = (
        pairs.iter().map(|p| p.0).sum::<f64>() / n,
        pairs.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for p in pairs {
        sxy += (p.0 - mx) * (p.1 - my);
        sxx += (p.0 - mx).powi(2);
        syy += (p.1 - my).powi(2);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// The force results of runs `runs`, each with its avalanche sizes `N_A(1..=steps)`, and the
/// lids' weight per cell width `lid_load`.
pub fn force_results(
    runs: &[(&RunForces, &[u32])],
    lid_load: f64,
    width: f64,
    mu_w: f64,
    bootstrap: usize,
) -> Option<ForceResults> {
    if runs.is_empty() {
        return None;
    }
    let n = runs.len();
    let pooled_mean = |drawn: &[usize], f: &dyn Fn(&RunForces) -> &[f64]| {
        mean(drawn.iter().flat_map(|&i| f(runs[i].0).iter().copied()))
    };
    let intruder_load = OverRuns::of(n, bootstrap, |d| pooled_mean(d, &|f| &f.intruder_load));
    let tip_load = OverRuns::of(n, bootstrap, |d| pooled_mean(d, &|f| &f.tip_load));
    let fluctuation = |r: &RunForces| {
        let m = mean(r.tip_load.iter().copied())?;
        Some(standard_deviation(&r.tip_load)? / m)
    };
    let tip_load_fluctuation = OverRuns::of(n, bootstrap, |d| {
        mean(d.iter().filter_map(|&i| fluctuation(runs[i].0)))
    });
    let before = |large: bool| {
        move |d: &[usize]| {
            mean(d.iter().flat_map(|&i| {
                let (f, sizes) = runs[i];
                sizes
                    .iter()
                    .enumerate()
                    .filter(move |(_, &s)| (s > LARGE_AVALANCHE) == large)
                    .filter_map(move |(k, _)| f.tip_load.get(k).copied())
            }))
        }
    };
    let large_avalanches = runs
        .iter()
        .map(|(_, s)| s.iter().filter(|&&s| s > LARGE_AVALANCHE).count())
        .sum();
    let drop_correlation = LAGS
        .map(|lag| {
            let c = |d: &[usize]| {
                let pairs: Vec<(f64, f64)> = d
                    .iter()
                    .flat_map(|&i| drop_pairs(runs[i].0, runs[i].1, lag))
                    .collect();
                pearson(&pairs)
            };
            let v = OverRuns::of(n, bootstrap, c);
            (lag, v.value, v.error)
        })
        .collect();
    let force_decay = OverRuns::of(n, bootstrap, |d| {
        let (k, s) = d.iter().fold((0u64, 0.0), |(k, s), &i| {
            (k + runs[i].0.tail.0, s + runs[i].0.tail.1)
        });
        (s > 0.0).then(|| k as f64 / s)
    });
    let at_coulomb_limit = OverRuns::of(n, bootstrap, |d| pooled_mean(d, &|f| &f.at_coulomb_limit));
    let mut residuals = LogHistogram::new();
    for (f, _) in runs {
        residuals.merge(&f.residuals);
    }
    let balance = Balance {
        median: residuals.quantile(0.5),
        p99: residuals.quantile(0.99),
        max: residuals.max,
        supports_error: runs
            .iter()
            .map(|(f, _)| f.supports_error)
            .fold(0.0, f64::max),
    };
    let janssen = runs.iter().any(|(f, _)| f.janssen.is_some()).then(|| {
        let fit = |d: &[usize]| {
            let above = mean(d.iter().map(|&i| runs[i].0.tip_depth))?;
            janssen_of(&mean_slices(runs, d), above, width, mu_w)
        };
        let field =
            |g: fn(&JanssenFit) -> f64| OverRuns::of(n, bootstrap, |d| fit(d).map(|f| g(&f)));
        JanssenResults {
            k: field(|f| f.k),
            saturation_length: field(|f| f.saturation_length),
            top_load: field(|f| f.top_load),
            lid_load,
            wall_mu: mu_w,
            k_direct: OverRuns::of(n, bootstrap, |d| {
                mean(d.iter().map(|&i| runs[i].0.k_direct))
            }),
            k_direct_last: OverRuns::of(n, bootstrap, |d| {
                mean(d.iter().map(|&i| runs[i].0.k_direct_last))
            }),
            wall_friction_share: OverRuns::of(n, bootstrap, |d| {
                pooled_mean(d, &|f| &f.wall_friction_share)
            }),
            mobilised_wall_friction: OverRuns::of(n, bootstrap, |d| {
                let lambda = fit(d)?.saturation_length;
                let k = mean(d.iter().map(|&i| runs[i].0.k_direct))?;
                Some(width / (2.0 * k * lambda))
            }),
        }
    });
    Some(ForceResults {
        runs: n,
        intruder_load,
        tip_load,
        tip_load_fluctuation,
        tip_load_before_large: OverRuns::of(n, bootstrap, before(true)),
        tip_load_before_other: OverRuns::of(n, bootstrap, before(false)),
        large_avalanches,
        drop_correlation,
        force_decay,
        at_coulomb_limit,
        balance,
        janssen,
    })
}

/// The slices of state 0 averaged over the runs `drawn` (slice by slice, as deep as the
/// shallowest run's pile).
pub fn mean_slices(runs: &[(&RunForces, &[u32])], drawn: &[usize]) -> Vec<[f64; 4]> {
    let depth = drawn
        .iter()
        .map(|&i| runs[i].0.slices.len())
        .min()
        .unwrap_or(0);
    (0..depth)
        .map(|k| {
            let mut s = [0.0; 4];
            for &i in drawn {
                for (a, b) in s.iter_mut().zip(runs[i].0.slices[k]) {
                    *a += b;
                }
            }
            s.map(|v| v / drawn.len() as f64)
        })
        .collect()
}

/// The pooled density of `f / <f>` over `runs`: `(bin centre, density)` of the bins with
/// contacts.
pub fn force_pdf(runs: &[&RunForces]) -> Vec<(f64, f64)> {
    let bins = (FORCE_MAX / FORCE_BIN) as usize;
    let mut counts = vec![0u64; bins];
    for r in runs {
        for (a, b) in counts.iter_mut().zip(&r.force_counts) {
            *a += b;
        }
    }
    let total: u64 = counts.iter().sum();
    counts
        .iter()
        .enumerate()
        .filter(|(_, &c)| c > 0)
        .map(|(k, &c)| {
            (
                (k as f64 + 0.5) * FORCE_BIN,
                c as f64 / (total as f64 * FORCE_BIN),
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::forces::statistics::{empty_stress_maps, LogHistogram, RunForces};

    #[test]
    fn a_load_that_drops_at_each_avalanche_correlates_with_it() {
        let sizes: Vec<u32> = (1..=40).map(|k| if k % 5 == 0 { 500 } else { 3 }).collect();
        // The load builds by 1 a step and falls to 0 at every large avalanche.
        let mut load = vec![0.0];
        for &s in &sizes {
            let last = *load.last().unwrap();
            load.push(if s > 100 { 0.0 } else { last + 1.0 });
        }
        let f = RunForces {
            intruder_load: load.clone(),
            tip_load: load,
            at_coulomb_limit: vec![0.0; 41],
            wall_friction_share: vec![0.0; 41],
            supports_error: 0.0,
            network_states: 0,
            residuals: LogHistogram::new(),
            force_counts: vec![],
            tail: (0, 0.0),
            stress: empty_stress_maps(),
            slices: vec![],
            tip_depth: f64::NAN,
            janssen: None,
            k_direct: f64::NAN,
            k_direct_last: f64::NAN,
        };
        let r = force_results(&[(&f, &sizes[..]), (&f, &sizes[..])], 0.0, 1.0, 0.1, 20).unwrap();
        let at = |lag: i32| r.drop_correlation.iter().find(|c| c.0 == lag).unwrap().1;
        assert!(at(0) > 0.99, "{:?}", r.drop_correlation);
        assert!(at(1).abs() < 0.5, "{:?}", r.drop_correlation);
        assert_eq!(r.large_avalanches, 16);
        // Before a large avalanche the load has built for four steps.
        assert_eq!(r.tip_load_before_large.value, 4.0);
    }
}
