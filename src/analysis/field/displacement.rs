//! The long-term vertical displacement field (SPEC.md, "What is measured", 1).
//!
//! For each run and each disc, `dy = y_final - y_initial` is attributed to the disc's
//! initial position `(x0, y0)` (a Lagrangian field: where the material came from, not
//! where it went). Displacements are accumulated over the ensemble in square bins; the
//! mean of a bin is the average over every disc of every run whose initial centre lies
//! in it. A bin that no disc ever started in has no mean: it is reported as empty
//! (`None`, an empty CSV field), never as zero displacement.

use crate::analysis::field::kinematic_fit::FieldSample;
use serde::{Deserialize, Serialize};

/// Default bin side: one small-disc diameter.
pub const DEFAULT_BIN: f64 = 1.0;

/// Rectangle covered by the grid, in the frame of the intruder (`d_g`). Lower edges are
/// included, upper edges excluded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Extent {
    /// Left edge.
    pub x_min: f64,
    /// Right edge.
    pub x_max: f64,
    /// Bottom edge.
    pub y_min: f64,
    /// Top edge.
    pub y_max: f64,
}

/// One point of a displacement profile along a line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ProfilePoint {
    /// Bin centre along the profile, `d_g`.
    pub pos: f64,
    /// Mean vertical displacement of the discs in the bin, `d_g`.
    pub mean: f64,
    /// Standard error of `mean` (sample standard deviation over `sqrt(count)`); `None`
    /// for a single disc.
    pub std_error: Option<f64>,
    /// Number of disc displacements averaged (over all runs).
    pub count: usize,
}

/// One grid bin as a CSV row; `mean` is empty for a bin with no disc.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridRecord {
    /// Bin centre, `d_g`.
    pub x_centre: f64,
    /// Bin centre, `d_g`.
    pub y_centre: f64,
    /// Ensemble-mean vertical displacement, `d_g`; `None` when `count` is 0.
    pub mean: Option<f64>,
    /// Number of disc displacements in the bin, over all runs.
    pub count: u32,
}

/// One disc's long-term displacement, kept for the profiles.
#[derive(Debug, Clone, Copy, PartialEq)]
struct DiscDisplacement {
    x0: f64,
    y0: f64,
    dy: f64,
}

/// Ensemble-averaged long-term vertical displacement on a square grid, indexed by the
/// discs' initial positions.
#[derive(Debug, Clone, PartialEq)]
pub struct DisplacementGrid {
    extent: Extent,
    bin: f64,
    nx: usize,
    ny: usize,
    sum: Vec<f64>,
    count: Vec<u32>,
    discs: Vec<DiscDisplacement>,
    /// Index into `discs` of each run's first disc, in the order the runs were added.
    run_starts: Vec<usize>,
}

/// Number of bins of side `bin` covering `len`; a last partial bin counts.
fn bins_over(len: f64, bin: f64) -> usize {
    // The tolerance keeps 125 / 1 at 125 bins despite rounding in the subtraction.
    (len / bin - 1e-9).ceil().max(0.0) as usize
}

impl DisplacementGrid {
    /// An empty grid of square bins of side `bin` over `extent`. `None` when `bin` is not
    /// positive and finite, or the extent is empty or not finite.
    pub fn new(extent: Extent, bin: f64) -> Option<Self> {
        let e = extent;
        let finite = [e.x_min, e.x_max, e.y_min, e.y_max, bin]
            .iter()
            .all(|v| v.is_finite());
        if !finite || bin <= 0.0 || e.x_max <= e.x_min || e.y_max <= e.y_min {
            return None;
        }
        let nx = bins_over(e.x_max - e.x_min, bin);
        let ny = bins_over(e.y_max - e.y_min, bin);
        // Refuse absurd grids (a tiny bin over the cell) rather than allocate without end.
        if nx == 0 || ny == 0 || nx.checked_mul(ny)? > 100_000_000 {
            return None;
        }
        Some(Self {
            extent,
            bin,
            nx,
            ny,
            sum: vec![0.0; nx * ny],
            count: vec![0; nx * ny],
            discs: Vec::new(),
            run_starts: Vec::new(),
        })
    }

    /// Adds one run: the state before the first step and the final state, disc by disc.
    ///
    /// Discs are matched by index; if the two states differ in length only the common
    /// prefix is used. Discs with a non-finite position are skipped; discs starting
    /// outside the extent are kept for nothing (neither grid nor profiles).
    pub fn add_run(&mut self, initial: &[[f32; 2]], final_: &[[f32; 2]]) {
        self.run_starts.push(self.discs.len());
        for (a, b) in initial.iter().zip(final_) {
            let (x0, y0) = (f64::from(a[0]), f64::from(a[1]));
            let dy = f64::from(b[1]) - y0;
            if x0.is_finite() && dy.is_finite() {
                self.add_disc(DiscDisplacement { x0, y0, dy });
            }
        }
    }

    fn add_disc(&mut self, d: DiscDisplacement) {
        if let Some((ix, iy)) = self.index(d.x0, d.y0) {
            let k = iy * self.nx + ix;
            self.sum[k] += d.dy;
            self.count[k] += 1;
            self.discs.push(d);
        }
    }

    /// The grid of the runs `runs` (indices in the order they were added, repeats
    /// allowed): one resample of a bootstrap over runs. Unknown indices are skipped.
    pub fn resampled(&self, runs: &[usize]) -> DisplacementGrid {
        let mut out = DisplacementGrid {
            sum: vec![0.0; self.sum.len()],
            count: vec![0; self.count.len()],
            discs: Vec::new(),
            run_starts: Vec::new(),
            ..*self
        };
        for &r in runs {
            let Some(&start) = self.run_starts.get(r) else {
                continue;
            };
            let end = self
                .run_starts
                .get(r + 1)
                .copied()
                .unwrap_or(self.discs.len());
            out.run_starts.push(out.discs.len());
            for &d in &self.discs[start..end] {
                out.add_disc(d);
            }
        }
        out
    }

    /// Bin `(ix, iy)` that contains the point, or `None` outside the extent.
    pub fn index(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let ix = self.axis_index(x, self.extent.x_min, self.nx)?;
        let iy = self.axis_index(y, self.extent.y_min, self.ny)?;
        Some((ix, iy))
    }

    fn axis_index(&self, v: f64, lo: f64, n: usize) -> Option<usize> {
        let f = ((v - lo) / self.bin).floor();
        (f >= 0.0 && f < n as f64).then_some(f as usize)
    }

    /// Number of bins along x.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Number of bins along y.
    pub fn ny(&self) -> usize {
        self.ny
    }

    /// Bin side, `d_g`.
    pub fn bin(&self) -> f64 {
        self.bin
    }

    /// The rectangle the grid covers.
    pub fn extent(&self) -> Extent {
        self.extent
    }

    /// Disc displacements in the grid, over all runs.
    pub fn discs(&self) -> usize {
        self.discs.len()
    }

    /// Number of runs added.
    pub fn runs(&self) -> usize {
        self.run_starts.len()
    }

    /// Centre of bin `(ix, iy)`, `d_g`.
    pub fn centre(&self, ix: usize, iy: usize) -> (f64, f64) {
        (
            self.extent.x_min + (ix as f64 + 0.5) * self.bin,
            self.extent.y_min + (iy as f64 + 0.5) * self.bin,
        )
    }

    /// Number of disc displacements in bin `(ix, iy)` over all runs (0 outside the grid).
    pub fn count(&self, ix: usize, iy: usize) -> u32 {
        if ix < self.nx && iy < self.ny {
            self.count[iy * self.nx + ix]
        } else {
            0
        }
    }

    /// Ensemble-mean vertical displacement of the discs that started in bin `(ix, iy)`;
    /// `None` for a bin with no disc or an index outside the grid.
    pub fn mean(&self, ix: usize, iy: usize) -> Option<f64> {
        let c = self.count(ix, iy);
        (c > 0).then(|| self.sum[iy * self.nx + ix] / f64::from(c))
    }

    /// The non-empty bins as field samples for the kinematic fit: bin centre, mean, and
    /// the number of discs as weight.
    pub fn samples(&self) -> Vec<FieldSample> {
        let mut out = Vec::new();
        for iy in 0..self.ny {
            for ix in 0..self.nx {
                if let Some(m) = self.mean(ix, iy) {
                    let (x, y) = self.centre(ix, iy);
                    out.push(FieldSample {
                        x,
                        y,
                        value: m,
                        weight: f64::from(self.count(ix, iy)),
                    });
                }
            }
        }
        out
    }

    /// Every bin, empty ones included, as CSV rows, row by row from the bottom.
    pub fn records(&self) -> Vec<GridRecord> {
        let mut out = Vec::with_capacity(self.nx * self.ny);
        for iy in 0..self.ny {
            for ix in 0..self.nx {
                let (x_centre, y_centre) = self.centre(ix, iy);
                out.push(GridRecord {
                    x_centre,
                    y_centre,
                    mean: self.mean(ix, iy),
                    count: self.count(ix, iy),
                });
            }
        }
        out
    }

    /// Profile along the horizontal line at height `y`: the discs whose initial height is
    /// within `half_width` of `y`, binned in `x0` with the grid's bins. Empty bins are
    /// left out.
    pub fn profile_horizontal(&self, y: f64, half_width: f64) -> Vec<ProfilePoint> {
        self.profile(
            |d| (d.y0 - y).abs() <= half_width,
            |d| d.x0,
            self.extent.x_min,
            self.nx,
        )
    }

    /// Profile along the vertical line at `x` (the axis for `x = 0`): the discs whose
    /// initial horizontal position is within `half_width` of `x`, binned in `y0` with
    /// the grid's bins. Empty bins are left out.
    pub fn profile_vertical(&self, x: f64, half_width: f64) -> Vec<ProfilePoint> {
        self.profile(
            |d| (d.x0 - x).abs() <= half_width,
            |d| d.y0,
            self.extent.y_min,
            self.ny,
        )
    }

    fn profile(
        &self,
        select: impl Fn(&DiscDisplacement) -> bool,
        along: impl Fn(&DiscDisplacement) -> f64,
        lo: f64,
        n: usize,
    ) -> Vec<ProfilePoint> {
        // Per bin: count, sum, sum of squares about a shift (the first value) to keep
        // the variance accurate when the displacements are large and alike.
        let mut acc: Vec<(usize, f64, f64, f64)> = vec![(0, 0.0, 0.0, 0.0); n];
        for d in self.discs.iter().filter(|d| select(d)) {
            if let Some(i) = self.axis_index(along(d), lo, n) {
                let a = &mut acc[i];
                if a.0 == 0 {
                    a.3 = d.dy;
                }
                let v = d.dy - a.3;
                a.0 += 1;
                a.1 += v;
                a.2 += v * v;
            }
        }
        acc.iter()
            .enumerate()
            .filter(|(_, a)| a.0 > 0)
            .map(|(i, &(c, s, s2, shift))| {
                let cf = c as f64;
                let mean = s / cf;
                let std_error = (c > 1).then(|| {
                    let var = ((s2 - s * mean) / (cf - 1.0)).max(0.0);
                    (var / cf).sqrt()
                });
                ProfilePoint {
                    pos: lo + (i as f64 + 0.5) * self.bin,
                    mean: mean + shift,
                    std_error,
                    count: c,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> DisplacementGrid {
        DisplacementGrid::new(
            Extent {
                x_min: -2.0,
                x_max: 2.0,
                y_min: 0.0,
                y_max: 3.0,
            },
            1.0,
        )
        .unwrap()
    }

    #[test]
    fn bin_means_over_runs_and_empty_bins() {
        let mut g = grid();
        assert_eq!((g.nx(), g.ny()), (4, 3));
        // Run 1: a disc at (-1.5, 0.5) falls by 1, one at (0.5, 0.5) by 2, one at
        // (0.7, 2.2) by 0.5, one outside the grid (ignored).
        g.add_run(
            &[[-1.5, 0.5], [0.5, 0.5], [0.7, 2.2], [10.0, 1.0]],
            &[[-1.5, -0.5], [0.4, -1.5], [0.7, 1.7], [10.0, 0.0]],
        );
        // Run 2: different packing; a disc at (0.2, 0.9) falls by 4.
        g.add_run(&[[0.2, 0.9]], &[[0.2, -3.1]]);
        assert_eq!(g.runs(), 2);
        assert_eq!(g.mean(0, 0), Some(-1.0));
        // Bin (2, 0): the discs of both runs, (-2 - 4) / 2.
        assert_eq!(g.count(2, 0), 2);
        assert!((g.mean(2, 0).unwrap() + 3.0).abs() < 1e-6);
        assert!((g.mean(2, 2).unwrap() + 0.5).abs() < 1e-6);
        // Never reached: empty, not zero.
        assert_eq!(g.mean(1, 1), None);
        assert_eq!(g.mean(3, 0), None);
        assert_eq!(g.mean(9, 9), None);
        assert_eq!(g.centre(2, 0), (0.5, 0.5));

        let s = g.samples();
        assert_eq!(s.len(), 3);
        assert_eq!((s[1].x, s[1].y, s[1].weight), (0.5, 0.5, 2.0));

        let rec = g.records();
        assert_eq!(rec.len(), 12);
        assert_eq!(rec.iter().filter(|r| r.mean.is_none()).count(), 9);
        let mut w = csv::Writer::from_writer(vec![]);
        for r in &rec[..2] {
            w.serialize(r).unwrap();
        }
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(
            text,
            "x_centre,y_centre,mean,count\n-1.5,0.5,-1.0,1\n-0.5,0.5,,0\n"
        );
    }

    #[test]
    fn profiles_average_discs_near_the_line() {
        let mut g = grid();
        // Three discs near y = 0.5 at x in bin 2, falling 1, 2, 3; one near y = 2.5.
        g.add_run(
            &[[0.1, 0.4], [0.2, 0.6], [0.3, 0.5], [0.1, 2.5]],
            &[[0.1, -0.6], [0.2, -1.4], [0.3, -2.5], [0.1, 2.0]],
        );
        let h = g.profile_horizontal(0.5, 0.25);
        assert_eq!(h.len(), 1);
        assert_eq!(h[0].count, 3);
        assert!((h[0].pos - 0.5).abs() < 1e-12);
        assert!((h[0].mean + 2.0).abs() < 1e-6);
        // Sample std 1, so standard error 1 / sqrt(3).
        assert!((h[0].std_error.unwrap() - 1.0 / 3f64.sqrt()).abs() < 1e-6);

        let v = g.profile_vertical(0.0, 0.5);
        assert_eq!(v.len(), 2);
        assert_eq!((v[0].count, v[1].count), (3, 1));
        assert!((v[1].pos - 2.5).abs() < 1e-12 && (v[1].mean + 0.5).abs() < 1e-6);
        assert_eq!(v[1].std_error, None);
        assert!(g.profile_vertical(1.8, 0.1).is_empty());
    }

    #[test]
    fn invalid_grids_and_mismatched_states() {
        let e = Extent {
            x_min: 0.0,
            x_max: 1.0,
            y_min: 0.0,
            y_max: 1.0,
        };
        assert!(DisplacementGrid::new(e, 0.0).is_none());
        assert!(DisplacementGrid::new(e, f64::NAN).is_none());
        assert!(DisplacementGrid::new(Extent { x_max: 0.0, ..e }, 1.0).is_none());
        let cell = Extent {
            x_min: -62.5,
            x_max: 62.5,
            y_min: -10.0,
            y_max: 65.0,
        };
        let g = DisplacementGrid::new(cell, DEFAULT_BIN).unwrap();
        assert_eq!((g.nx(), g.ny()), (125, 75));
        let mut g = DisplacementGrid::new(e, 0.5).unwrap();
        g.add_run(&[[0.1, 0.1], [0.6, 0.6]], &[[0.1, 0.0]]);
        assert_eq!(g.count(0, 0), 1);
        assert_eq!(g.count(1, 1), 0);
        g.add_run(&[], &[]);
        assert_eq!(g.runs(), 2);
    }
}
