//! Avalanche sizes between consecutive rest states, and binned probability densities.
//!
//! `N_A(k)` is the number of discs whose displacement between rest states `k-1` and `k`
//! is larger than the intruder's step, `d_g/16` (SPEC.md, "What is measured", 3). The
//! displacement is the Euclidean length of the change of the disc centre, so a disc that
//! moves by less than the step along each axis but more than it diagonally counts.

use serde::{Deserialize, Serialize};

/// Avalanches larger than this many discs are "large": checked against arch ends and the
/// load on the tip before them.
pub const LARGE_AVALANCHE: u32 = 100;

/// The intruder's step, `d_g/16`: a disc that moved further than this between two rest
/// states took part in the avalanche between them.
pub const DEFAULT_AVALANCHE_THRESHOLD: f64 = 1.0 / 16.0;

/// Number of discs whose centre moved (Euclidean distance) strictly more than
/// `threshold` between the rest states `prev` and `next`.
///
/// Discs are matched by index. If the two states have different lengths (a caller
/// error: the disc set is constant over a run) only the common prefix is compared.
/// Non-finite positions never count (a NaN distance is not larger than anything).
pub fn avalanche_size(prev: &[[f32; 2]], next: &[[f32; 2]], threshold: f64) -> u32 {
    // Compare squared lengths: avoids a square root per disc on ~5500 discs per step.
    let t2 = threshold * threshold;
    let strict_positive = threshold >= 0.0;
    prev.iter()
        .zip(next)
        .filter(|(a, b)| {
            let dx = f64::from(b[0]) - f64::from(a[0]);
            let dy = f64::from(b[1]) - f64::from(a[1]);
            let d2 = dx * dx + dy * dy;
            // A negative threshold is exceeded by every finite displacement.
            if strict_positive {
                d2 > t2
            } else {
                d2.is_finite()
            }
        })
        .count() as u32
}

/// The avalanche-size series of one run: element `k-1` is `N_A(k)`, the number of discs
/// that moved more than `threshold` between rest states `k-1` and `k`.
///
/// A run of `m` states gives `m-1` sizes; fewer than two states give an empty series.
pub fn avalanche_sizes(states: &[Vec<[f32; 2]>], threshold: f64) -> Vec<u32> {
    states
        .windows(2)
        .map(|w| avalanche_size(&w[0], &w[1], threshold))
        .collect()
}

/// One bin of an estimated probability density.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PdfPoint {
    /// Bin centre: geometric centre `sqrt(lo * hi)` for logarithmic bins, arithmetic
    /// centre for linear bins.
    pub x: f64,
    /// `count / (n * (hi - lo))`, with `n` the number of samples that were binned, so
    /// that the densities times the bin widths sum to 1.
    pub density: f64,
    /// Number of samples in the bin (never 0: empty bins are left out).
    pub count: usize,
    /// Lower bin edge (included).
    pub lo: f64,
    /// Upper bin edge (excluded).
    pub hi: f64,
}

/// One bin of a width's density as a row of the figures' tables (`*_pdf.csv`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PdfRow {
    /// Intruder width, `d_g`.
    #[serde(rename = "D")]
    pub width: f64,
    /// Bin centre.
    pub x: f64,
    /// Lower bin edge.
    pub lo: f64,
    /// Upper bin edge.
    pub hi: f64,
    /// Probability density.
    pub density: f64,
    /// Samples in the bin.
    pub count: usize,
}

/// The bins `points` of the density of width `width` as table rows.
pub fn pdf_rows(width: f64, points: &[PdfPoint]) -> Vec<PdfRow> {
    points
        .iter()
        .map(|p| PdfRow {
            width,
            x: p.x,
            lo: p.lo,
            hi: p.hi,
            density: p.density,
            count: p.count,
        })
        .collect()
}

/// Probability density of positive samples in logarithmic bins, `bins_per_decade` bins
/// per factor 10, edges at `10^(j / bins_per_decade)` for integer `j`.
///
/// Zero, negative and non-finite samples are skipped (an avalanche of size 0 has no place
/// on a log axis); `n` in the density is the number of samples kept. Empty bins are left
/// out, not reported as zero density. Returns an empty vector when no sample is positive
/// or `bins_per_decade` is 0.
pub fn log_binned_pdf(samples: &[f64], bins_per_decade: usize) -> Vec<PdfPoint> {
    if bins_per_decade == 0 {
        return Vec::new();
    }
    let kept: Vec<f64> = samples
        .iter()
        .copied()
        .filter(|x| x.is_finite() && *x > 0.0)
        .collect();
    if kept.is_empty() {
        return Vec::new();
    }
    let b = bins_per_decade as f64;
    let edge = |j: i64| 10f64.powf(j as f64 / b);
    // Bin index with a correction step: log10 rounding must not put a sample that sits
    // exactly on an edge (e.g. 10 with 5 bins per decade) in the bin below it.
    let index = |x: f64| {
        let mut j = (x.log10() * b).floor() as i64;
        while edge(j) > x {
            j -= 1;
        }
        while edge(j + 1) <= x {
            j += 1;
        }
        j
    };
    let mut counts: std::collections::BTreeMap<i64, usize> = std::collections::BTreeMap::new();
    for &x in &kept {
        *counts.entry(index(x)).or_insert(0) += 1;
    }
    let n = kept.len() as f64;
    counts
        .into_iter()
        .map(|(j, count)| {
            let (lo, hi) = (edge(j), edge(j + 1));
            PdfPoint {
                x: (lo * hi).sqrt(),
                density: count as f64 / (n * (hi - lo)),
                count,
                lo,
                hi,
            }
        })
        .collect()
}

/// Probability of whole-number samples (`>= 1`) in logarithmic bins, `bins_per_decade`
/// per factor 10: each bin's share of the samples over the whole numbers it holds, so that
/// a bin holding one integer gives that integer's probability, as a discrete law states it
/// (a continuous density over the bin's width would raise the first bins, narrower than
/// a step, above it). Bins holding no whole number are merged into the next; each point
/// sits at the geometric mean of its bin's smallest and largest whole numbers.
pub fn log_binned_pmf(samples: &[u32], bins_per_decade: usize) -> Vec<PdfPoint> {
    let kept: Vec<u32> = samples.iter().copied().filter(|&x| x >= 1).collect();
    if bins_per_decade == 0 || kept.is_empty() {
        return Vec::new();
    }
    let b = bins_per_decade as f64;
    let largest = *kept.iter().max().expect("not empty");
    // Whole-number edges: the first integer at or above each logarithmic edge, repeated
    // edges (bins with no integer) dropped.
    let mut edges: Vec<u32> = vec![1];
    let mut j = 1i64;
    while *edges.last().expect("not empty") <= largest {
        let e = 10f64.powf(j as f64 / b).ceil() as u32;
        if e > *edges.last().expect("not empty") {
            edges.push(e);
        }
        j += 1;
    }
    let n = kept.len() as f64;
    edges
        .windows(2)
        .filter_map(|w| {
            let (lo, hi) = (w[0], w[1]);
            let count = kept.iter().filter(|&&x| x >= lo && x < hi).count();
            (count > 0).then(|| PdfPoint {
                x: (f64::from(lo) * f64::from(hi - 1)).sqrt(),
                density: count as f64 / (n * f64::from(hi - lo)),
                count,
                lo: f64::from(lo),
                hi: f64::from(hi),
            })
        })
        .collect()
}

/// Probability density in linear bins of width `bin_width`, centred on the multiples of
/// `bin_width` (bin `m` is `[(m - 1/2) w, (m + 1/2) w)`), so that for integer data such
/// as waiting times with `bin_width = 1` every integer has its own bin centred on it.
///
/// All finite samples are binned (zero and negative ones too); non-finite ones are
/// skipped. Empty bins are left out. Returns an empty vector when there is no finite
/// sample or `bin_width` is not a positive finite number.
pub fn linear_binned_pdf(samples: &[f64], bin_width: f64) -> Vec<PdfPoint> {
    if !(bin_width.is_finite() && bin_width > 0.0) {
        return Vec::new();
    }
    let mut counts: std::collections::BTreeMap<i64, usize> = std::collections::BTreeMap::new();
    let mut n = 0usize;
    for &x in samples.iter().filter(|x| x.is_finite()) {
        let m = (x / bin_width + 0.5).floor() as i64;
        *counts.entry(m).or_insert(0) += 1;
        n += 1;
    }
    counts
        .into_iter()
        .map(|(m, count)| {
            let lo = (m as f64 - 0.5) * bin_width;
            let hi = (m as f64 + 0.5) * bin_width;
            PdfPoint {
                x: m as f64 * bin_width,
                density: count as f64 / (n as f64 * bin_width),
                count,
                lo,
                hi,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whole_numbers_in_log_bins_give_their_probabilities() {
        // 1 twice, 2 once, 4, 5, 6 once each, 12 once: 8 samples.
        let p = log_binned_pmf(&[1, 1, 2, 4, 5, 6, 12, 0], 5);
        let as_tuples: Vec<(f64, f64, usize)> =
            p.iter().map(|p| (p.lo, p.density, p.count)).collect();
        // Bins [1,2), [2,3), [4,7), [11,16): 1 holds 2/7 of the kept samples; {4,5,6}
        // share 3/7 over three integers.
        assert_eq!(as_tuples[0], (1.0, 2.0 / 7.0, 2));
        assert_eq!(as_tuples[1], (2.0, 1.0 / 7.0, 1));
        assert_eq!(as_tuples[2], (4.0, 1.0 / 7.0, 3));
        assert_eq!(p.last().unwrap().count, 1);
        // Probabilities times the integers of each bin sum to one.
        let total: f64 = p.iter().map(|p| p.density * (p.hi - p.lo)).sum();
        assert!((total - 1.0).abs() < 1e-12);
        assert_eq!(p[0].x, 1.0);
    }

    #[test]
    fn avalanche_sizes_of_three_constructed_states() {
        let s0 = vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]];
        // Step 1: disc 0 falls by exactly the threshold (not counted: strictly larger),
        // disc 1 falls by 0.1 (counted), disc 2 moves 0.05 along both axes: 0.0707 > 1/16
        // (counted although each component is below it), disc 3 does not move.
        let s1 = vec![[0.0, -0.0625], [1.0, -0.1], [2.05, -0.05], [3.0, 0.0]];
        // Step 2: every disc falls by 0.5.
        let s2: Vec<[f32; 2]> = s1.iter().map(|p| [p[0], p[1] - 0.5]).collect();
        let sizes = avalanche_sizes(&[s0.clone(), s1.clone(), s2], DEFAULT_AVALANCHE_THRESHOLD);
        assert_eq!(sizes, vec![2, 4]);
        assert_eq!(avalanche_size(&s0, &s1, 0.2), 0);
        assert!(avalanche_sizes(&[s0], 0.1).is_empty());
        assert!(avalanche_sizes(&[], 0.1).is_empty());
    }

    #[test]
    fn log_binned_pdf_is_normalised_and_skips_non_positive() {
        let mut samples: Vec<f64> = (1..=1000).map(|i| (i as f64).powf(1.3)).collect();
        samples.extend([0.0, -3.0, f64::NAN]);
        let pdf = log_binned_pdf(&samples, 5);
        let total: f64 = pdf.iter().map(|p| p.density * (p.hi - p.lo)).sum();
        assert!((total - 1.0).abs() < 1e-12, "total = {total}");
        assert_eq!(pdf.iter().map(|p| p.count).sum::<usize>(), 1000);
        for p in &pdf {
            assert!((p.x - (p.lo * p.hi).sqrt()).abs() < 1e-9 * p.x);
            assert!(p.count > 0);
        }
        assert!(log_binned_pdf(&[0.0, -1.0], 5).is_empty());
        assert!(log_binned_pdf(&[1.0], 0).is_empty());
    }

    #[test]
    fn log_bins_put_edge_values_in_the_upper_bin_and_skip_empty_bins() {
        // 1 and 10 with one bin per decade: [1, 10) and [10, 100); 1000 leaves a gap.
        let pdf = log_binned_pdf(&[1.0, 10.0, 1000.0], 1);
        assert_eq!(pdf.len(), 3);
        assert!((pdf[0].lo - 1.0).abs() < 1e-12 && pdf[0].count == 1);
        assert!((pdf[1].lo - 10.0).abs() < 1e-9 && pdf[1].count == 1);
        assert!((pdf[2].lo - 1000.0).abs() < 1e-6);
        assert!((pdf[1].density - 1.0 / (3.0 * 90.0)).abs() < 1e-12);
    }

    #[test]
    fn linear_binned_pdf_centres_integers() {
        let pdf = linear_binned_pdf(&[1.0, 1.0, 2.0, 5.0], 1.0);
        let xs: Vec<f64> = pdf.iter().map(|p| p.x).collect();
        assert_eq!(xs, vec![1.0, 2.0, 5.0]);
        assert!((pdf[0].density - 0.5).abs() < 1e-12);
        let total: f64 = pdf.iter().map(|p| p.density * (p.hi - p.lo)).sum();
        assert!((total - 1.0).abs() < 1e-12);
        assert!(linear_binned_pdf(&[1.0], 0.0).is_empty());
        assert!(linear_binned_pdf(&[], 1.0).is_empty());
    }
}
