//! Contact geometry of a recorded state: which discs touch, and by how much they overlap
//! one another and the cell. Works on positions and radii alone (never the engine), so the
//! same measure serves the live run, the tests and the analysis of recorded runs.

use crate::analysis::neighbours::NeighbourGrid;

/// Calls `f(i, j, gap)` once for every pair of discs `i < j` whose surfaces are closer than
/// `tolerance` (`gap` = centre distance minus the sum of radii; negative when they overlap).
pub fn for_each_disc_pair(
    positions: &[[f32; 2]],
    radii: &[f32],
    tolerance: f32,
    mut f: impl FnMut(usize, usize, f32),
) {
    let r_max = radii.iter().copied().fold(0.0, f32::max);
    let grid = NeighbourGrid::new(positions, 2.0 * r_max + tolerance.max(0.0));
    for (i, &p) in positions.iter().enumerate() {
        grid.for_each_near(p, |j| {
            if j > i {
                let q = positions[j];
                let dist = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
                let gap = dist - radii[i] - radii[j];
                if gap < tolerance {
                    f(i, j, gap);
                }
            }
        });
    }
}

/// The fixed and imposed boundaries a disc can press into, in the run's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Boundaries {
    /// Inner half-width of the cell, `d_g`.
    pub half_width: f32,
    /// Floor height, `d_g`.
    pub floor_y: f32,
    /// Intruder width `D`, `d_g`.
    pub intruder_width: f32,
    /// Tip height of the intruder, `d_g`.
    pub tip_y: f32,
    /// Lids as boxes `[x_min, x_max, y_min, y_max]`, `d_g`.
    pub lids: Vec<[f32; 4]>,
}

impl Boundaries {
    /// Signed distance from a point to the intruder's surface (negative inside). The bar is
    /// a vertical strip |x| <= D/2 below the centre of its round tip, capped by a half-disc.
    pub fn intruder_distance(&self, p: [f32; 2]) -> f32 {
        let r = self.intruder_width / 2.0;
        let cy = self.tip_y - r;
        if p[1] >= cy {
            (p[0].powi(2) + (p[1] - cy).powi(2)).sqrt() - r
        } else {
            p[0].abs() - r
        }
    }

    /// Largest overlap of disc `(p, r)` with any boundary (0 when it touches none), `d_g`.
    pub fn overlap(&self, p: [f32; 2], r: f32) -> f32 {
        let mut o = 0.0f32;
        o = o.max(r - (self.half_width - p[0]));
        o = o.max(r - (self.half_width + p[0]));
        // The floor exists only outside the slot |x| < D/2.
        if p[0].abs() > self.intruder_width / 2.0 {
            o = o.max(r - (p[1] - self.floor_y));
        }
        o = o.max(r - self.intruder_distance(p));
        for l in &self.lids {
            o = o.max(r - box_distance(p, l));
        }
        o.max(0.0)
    }
}

/// Signed distance from a point to an axis-aligned box `[x_min, x_max, y_min, y_max]`
/// (negative inside).
fn box_distance(p: [f32; 2], b: &[f32; 4]) -> f32 {
    let dx = (b[0] - p[0]).max(p[0] - b[1]);
    let dy = (b[2] - p[1]).max(p[1] - b[3]);
    if dx <= 0.0 && dy <= 0.0 {
        dx.max(dy)
    } else {
        (dx.max(0.0).powi(2) + dy.max(0.0).powi(2)).sqrt()
    }
}

/// Overlap statistics of a state at rest.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OverlapStats {
    /// Largest overlap between two discs or a disc and a boundary, `d_g`.
    pub max: f32,
    /// Mean overlap over all overlapping contacts, `d_g`.
    pub mean: f32,
    /// Number of overlapping contacts.
    pub contacts: usize,
}

/// Overlaps of a state: between discs, and between discs and the cell, lids and intruder.
pub fn overlaps(positions: &[[f32; 2]], radii: &[f32], bounds: &Boundaries) -> OverlapStats {
    let (mut max, mut sum, mut n) = (0.0f32, 0.0f64, 0usize);
    let mut add = |o: f32| {
        if o > 0.0 {
            max = max.max(o);
            sum += o as f64;
            n += 1;
        }
    };
    for_each_disc_pair(positions, radii, 0.0, |_, _, gap| add(-gap));
    for (p, &r) in positions.iter().zip(radii) {
        add(bounds.overlap(*p, r));
    }
    OverlapStats {
        max,
        mean: if n > 0 { (sum / n as f64) as f32 } else { 0.0 },
        contacts: n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_found_match_brute_force() {
        let mut pos = Vec::new();
        let mut radii = Vec::new();
        for i in 0..30 {
            for j in 0..20 {
                let jitter = ((i * 7 + j * 13) % 10) as f32 * 0.01;
                pos.push([i as f32 * 1.02 + jitter, j as f32 * 1.05 - jitter]);
                radii.push(if (i + j) % 3 == 0 { 0.625 } else { 0.5 });
            }
        }
        let mut fast = Vec::new();
        for_each_disc_pair(&pos, &radii, 0.05, |i, j, _| fast.push((i, j)));
        let mut slow = Vec::new();
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                let d = ((pos[i][0] - pos[j][0]).powi(2) + (pos[i][1] - pos[j][1]).powi(2)).sqrt();
                if d - radii[i] - radii[j] < 0.05 {
                    slow.push((i, j));
                }
            }
        }
        fast.sort();
        assert!(!slow.is_empty());
        assert_eq!(fast, slow);
    }

    #[test]
    fn boundary_overlaps() {
        let b = Boundaries {
            half_width: 10.0,
            floor_y: -5.0,
            intruder_width: 2.0,
            tip_y: 0.0,
            lids: vec![[-10.0, 10.0, 8.0, 10.0]],
        };
        assert!((b.overlap([9.6, 3.0], 0.5) - 0.1).abs() < 1e-6);
        assert!((b.overlap([5.0, -4.6], 0.5) - 0.1).abs() < 1e-6);
        // Above the slot there is no floor; beside the bar the intruder's side is the wall.
        assert_eq!(b.overlap([0.0, -4.6], 0.5), 0.5 + 1.0);
        assert!((b.overlap([1.4, -3.0], 0.5) - 0.1).abs() < 1e-6);
        // On the round tip: centre of the cap at (0, -1), radius 1.
        assert!((b.overlap([0.0, 0.4], 0.5) - 0.1).abs() < 1e-6);
        assert!((b.overlap([0.0, 7.6], 0.5) - 0.1).abs() < 1e-6);
        assert_eq!(b.overlap([3.0, 3.0], 0.5), 0.0);
        // Near a lid's corner only the circle counts, not its bounding box.
        let corner = Boundaries {
            lids: vec![[0.0, 5.0, 8.0, 10.0]],
            ..b
        };
        assert_eq!(corner.overlap([-0.45, 7.55], 0.5), 0.0);
        assert!((corner.overlap([-0.3, 7.7], 0.5) - (0.5 - 0.18f32.sqrt())).abs() < 1e-5);
    }
}
