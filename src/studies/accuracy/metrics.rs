//! What a rung measured: the errors of its ensemble against the reference's, the noise
//! floor (the same errors between halves of the reference's seeds), and its cost and rest
//! from the step rows of its runs.

use super::{AccuracyError, Rung, RungReport};
use crate::analysis::arches::arch::Arch;
use crate::analysis::ensemble::{AnalysisOptions, Ensemble};
use crate::output::run_folder::RecordedRun;
use crate::output::run_record::StepRow;

/// The errors of one ensemble against another.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Errors {
    /// Relative L2 error of the mean vertical displacement field over the bins both have
    /// data in: `sqrt(sum (a - b)^2 / sum b^2)`.
    pub field: f64,
    /// Kolmogorov-Smirnov distance between the pooled `N_A` distributions.
    pub ks: f64,
    /// `|gamma_0(a) - gamma_0(b)| / |gamma_0(b)|` (NaN if a fit failed).
    pub gamma_0: f64,
    /// `|D_p(a) - D_p(b)| / |D_p(b)|` (NaN if a fit failed).
    pub d_p: f64,
    /// `|f(a) - f(b)|`, where `f` is the share of rest states with an arch above the tip:
    /// what a rest rule that stops the pile too early loses first on a narrow intruder.
    /// 0 where neither has an arch (wide intruders).
    pub arch_share: f64,
    /// Kolmogorov-Smirnov distance between the sizes of the arches found (0 where neither
    /// has an arch, 1 where only one has).
    pub arch_ks: f64,
    /// `|alpha(a) - alpha(b)| / alpha(b)`, the maximum-likelihood exponent of the pooled
    /// avalanche-size tail (NaN if a fit failed).
    pub tail: f64,
    /// `|s(a) - s(b)|`, where `s` is the share of the avalanches with `N_A > 100` that end
    /// an arch: whether the large avalanches come from the same breaking arches. 0 where
    /// neither has such an avalanche, NaN where only one has.
    pub arch_ends: f64,
}

impl Errors {
    /// The errors in the order of [`ERROR_NAMES`].
    pub(crate) fn values(&self) -> [f64; ERRORS] {
        [
            self.field,
            self.ks,
            self.gamma_0,
            self.d_p,
            self.arch_share,
            self.arch_ks,
            self.tail,
            self.arch_ends,
        ]
    }

    /// The errors from values in the order of [`ERROR_NAMES`].
    pub(crate) fn from_values(v: [f64; ERRORS]) -> Errors {
        Errors {
            field: v[0],
            ks: v[1],
            gamma_0: v[2],
            d_p: v[3],
            arch_share: v[4],
            arch_ks: v[5],
            tail: v[6],
            arch_ends: v[7],
        }
    }
}

/// Number of errors an ensemble is judged by.
pub const ERRORS: usize = 8;

/// Names of the errors, for the table and the figure.
pub const ERROR_NAMES: [&str; ERRORS] = [
    "field error (rel. L2)",
    "KS distance of N_A",
    "|Δγ₀| / γ₀",
    "|ΔD_p| / D_p",
    "change of the share of states with an arch",
    "KS distance of arch sizes",
    "|Δα| / α of the N_A tail",
    "change of the share of N_A > 100 ending an arch",
];

/// The report of every rung (its errors against the reference, the first rung) and the
/// noise floor, from the runs of each rung (in the order of `rungs`).
pub(super) fn rung_reports(
    rungs: &[Rung],
    runs: &[Vec<RecordedRun>],
) -> Result<(Vec<RungReport>, Errors), AccuracyError> {
    let reference = ensemble(&runs[0].iter().collect::<Vec<_>>())?;
    let floor = noise_floor(&runs[0])?;
    let mut reports = Vec::new();
    for (rung, runs) in rungs.iter().zip(runs) {
        let e = errors(&ensemble(&runs.iter().collect::<Vec<_>>())?, &reference);
        reports.push(summarise(rung, runs, e));
    }
    Ok((reports, floor))
}

/// The arch (or none) of every rest state of every run of `e`.
fn arch_states(e: &Ensemble) -> Vec<&Option<Arch>> {
    e.runs.iter().flat_map(|r| r.arches.iter()).collect()
}

/// Share of the rest states with an arch above the tip, and the sizes of those arches.
fn arches(states: &[&Option<Arch>]) -> (f64, Vec<u32>) {
    let sizes: Vec<u32> = states
        .iter()
        .filter_map(|a| a.as_ref().map(|a| a.size as u32))
        .collect();
    (sizes.len() as f64 / states.len().max(1) as f64, sizes)
}

/// Median, NaN for an empty sample (a rung with no settled step has no rest speed).
fn median(v: Vec<f64>) -> f64 {
    crate::analysis::median(v).unwrap_or(f64::NAN)
}

/// Two-sample Kolmogorov-Smirnov distance: the largest gap between the empirical
/// distribution functions (1 if one sample is empty and the other not, 0 if both are).
pub fn ks_distance(a: &[u32], b: &[u32]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return if a.is_empty() && b.is_empty() {
            0.0
        } else {
            1.0
        };
    }
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    a.sort_unstable();
    b.sort_unstable();
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let (mut i, mut j, mut d) = (0usize, 0usize, 0.0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] == x {
            i += 1;
        }
        while j < b.len() && b[j] == x {
            j += 1;
        }
        d = d.max((i as f64 / na - j as f64 / nb).abs());
    }
    d
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The errors of ensemble `a` against ensemble `b` (same scene geometry).
pub fn errors(a: &Ensemble, b: &Ensemble) -> Errors {
    let ks = ks_distance(&a.pooled_avalanche_sizes(), &b.pooled_avalanche_sizes());
    let (gamma_0, d_p) = match (a.kinematic_fit(), b.kinematic_fit()) {
        (Some(fa), Some(fb)) => (
            relative(fa.gamma_0.value, fb.gamma_0.value),
            relative(fa.d_p.value, fb.d_p.value),
        ),
        _ => (f64::NAN, f64::NAN),
    };
    let (arch_share, arch_ks) = arch_errors(&arch_states(a), &arch_states(b));
    let tail = match (a.tail_exponent(), b.tail_exponent()) {
        (Some(x), Some(y)) => relative(x, y),
        _ => f64::NAN,
    };
    let arch_ends = match (
        a.share_of_large_avalanches_ending_an_arch(),
        b.share_of_large_avalanches_ending_an_arch(),
    ) {
        (Some(x), Some(y)) => (x - y).abs(),
        (None, None) => 0.0,
        _ => f64::NAN,
    };
    Errors {
        field: field_error(a, b),
        ks,
        gamma_0,
        d_p,
        arch_share,
        arch_ks,
        tail,
        arch_ends,
    }
}

/// Relative L2 error of the mean vertical displacement field of `a` against `b` over the
/// bins both have data in (NaN where `b`'s field is 0 there).
fn field_error(a: &Ensemble, b: &Ensemble) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    let (nx, ny) = (a.grid.nx().min(b.grid.nx()), a.grid.ny().min(b.grid.ny()));
    for ix in 0..nx {
        for iy in 0..ny {
            if let (Some(x), Some(y)) = (a.grid.mean(ix, iy), b.grid.mean(ix, iy)) {
                num += (x - y) * (x - y);
                den += y * y;
            }
        }
    }
    if den > 0.0 {
        (num / den).sqrt()
    } else {
        f64::NAN
    }
}

/// The change of the share of states with an arch, and the KS distance of arch sizes,
/// between the rest states `a` and `b`.
fn arch_errors(a: &[&Option<Arch>], b: &[&Option<Arch>]) -> (f64, f64) {
    let ((share_a, sizes_a), (share_b, sizes_b)) = (arches(a), arches(b));
    ((share_a - share_b).abs(), ks_distance(&sizes_a, &sizes_b))
}

/// The ensemble of `runs`, analysed with the default options.
pub fn ensemble(runs: &[&RecordedRun]) -> Result<Ensemble, AccuracyError> {
    let first = runs.first().ok_or(AccuracyError::NoRun)?;
    let mut e = Ensemble::new(first, AnalysisOptions::default())?;
    for r in runs {
        e.add_run(r)?;
    }
    Ok(e)
}

/// The noise floor: the errors between two disjoint halves of the reference's seeds,
/// averaged (ignoring NaN) over every split of `floor(n/2)` seeds against the rest.
/// NaN everywhere with fewer than two seeds.
pub fn noise_floor(reference: &[RecordedRun]) -> Result<Errors, AccuracyError> {
    let n = reference.len();
    if n < 2 {
        return Ok(Errors::from_values([f64::NAN; ERRORS]));
    }
    let k = n / 2;
    let mut sums = [0.0; ERRORS];
    let mut counts = [0usize; ERRORS];
    // Subsets of size k as bit masks (n is small: a handful of seeds); at most 64 splits.
    let mut splits = 0;
    for mask in 0u64..(1u64 << n.min(20)) {
        if mask.count_ones() as usize != k || splits >= 64 {
            continue;
        }
        splits += 1;
        let half = |inside: bool| -> Vec<&RecordedRun> {
            (0..n)
                .filter(|i| (mask & (1 << i) != 0) == inside)
                .map(|i| &reference[i])
                .collect()
        };
        let e = errors(&ensemble(&half(true))?, &ensemble(&half(false))?);
        for (q, v) in e.values().iter().enumerate() {
            if v.is_finite() {
                sums[q] += v;
                counts[q] += 1;
            }
        }
    }
    Ok(Errors::from_values(std::array::from_fn(|q| {
        if counts[q] > 0 {
            sums[q] / counts[q] as f64
        } else {
            f64::NAN
        }
    })))
}

/// A rung's cost and rest from the step rows of its runs (state 0, the packing, left
/// out), with its errors.
pub(super) fn summarise(rung: &Rung, runs: &[RecordedRun], errors: Errors) -> RungReport {
    let rows: Vec<&StepRow> = runs.iter().flat_map(|r| r.steps.iter().skip(1)).collect();
    let settled: Vec<&&StepRow> = rows.iter().filter(|r| r.settled).collect();
    RungReport {
        rung: rung.clone(),
        median_step_wall_time: median(rows.iter().map(|r| r.wall_time).collect()),
        total_wall_time: rows.iter().map(|r| r.wall_time).sum(),
        median_substeps: median(rows.iter().map(|r| r.substeps as f64).collect()),
        max_overlap: rows
            .iter()
            .map(|r| r.max_overlap as f64)
            .fold(0.0, f64::max),
        mean_overlap: rows.iter().map(|r| r.mean_overlap as f64).sum::<f64>()
            / rows.len().max(1) as f64,
        max_rest_speed: settled.iter().map(|r| r.rest_speed).fold(0.0, f64::max),
        median_rest_speed: median(settled.iter().map(|r| r.rest_speed).collect()),
        unsettled_steps: rows.iter().filter(|r| !r.settled).count(),
        steps: rows.len(),
        runs: runs.len(),
        errors,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ks_distance_of_samples() {
        assert_eq!(ks_distance(&[1, 2, 3], &[1, 2, 3]), 0.0);
        assert_eq!(ks_distance(&[1, 1], &[5, 5]), 1.0);
        assert!((ks_distance(&[1, 2, 3, 4], &[3, 4, 5, 6]) - 0.5).abs() < 1e-12);
        assert_eq!(ks_distance(&[], &[]), 0.0);
    }

    #[test]
    fn arch_errors_of_synthetic_states() {
        let arch = |size: usize| {
            Some(Arch {
                size,
                members: (0..size).collect(),
                base_separation: 3.0,
                rise: 1.0,
                span: 2.5,
                bridges: 0,
            })
        };
        let a = [None, arch(5), arch(7), None];
        let b = [None, None, arch(5), None];
        let (a, b): (Vec<_>, Vec<_>) = (a.iter().collect(), b.iter().collect());
        // Shares 1/2 and 1/4; sizes {5, 7} against {5}: the CDFs differ by 1/2 at 5.
        assert_eq!(arch_errors(&a, &b), (0.25, 0.5));
        assert_eq!(arch_errors(&a, &a), (0.0, 0.0));
        // No arch on either side (a wide intruder): no error; an arch on one side only: KS 1.
        let none = [&None, &None];
        assert_eq!(arch_errors(&none, &none), (0.0, 0.0));
        assert_eq!(arch_errors(&a, &none), (0.5, 1.0));
    }
}
