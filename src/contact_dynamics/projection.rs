//! The gap correction: a projection of the positions (never the velocities) that removes
//! the overlaps the time stepping leaves, so that they cannot drift.
//!
//! The Signorini condition is imposed on velocities (`u_n >= 0` at the end of a step, see
//! [`super::stepper`]), so an overlap that a step makes — a contact closed between two
//! predictions, at most about `h/2` times the approach speed — is stopped from growing, but
//! never undone by the dynamics. When some overlap exceeds the slop, the positions are moved
//! by `dq = M^-1 H_n^T p`, with `p >= 0` the smallest pseudo-impulses that bring every
//! linearised gap `g + H_n dq` back to zero (`0 <= p ⊥ g + H_n dq >= 0`), solved by
//! projected Gauss–Seidel over every candidate contact (so a correction cannot push a disc
//! into a neighbour it only touches) until the largest overlap is below half the slop or the
//! sweep bound is reached. This is the post-stabilisation of Siconos's
//! `MoreauJeanCombinedProjectionOSI` in its simplest form. Velocities, and so the impulses,
//! forces and the rule of rest, are left as the step made them; at rest there is no overlap
//! to correct and the projection does nothing.

use super::bodies::Bodies;
use super::detect::Candidates;

/// What one projection did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ProjectionReport {
    /// Sweeps made (0: no overlap exceeded the slop).
    pub sweeps: usize,
    /// Largest overlap before, `d_g`.
    pub overlap_before: f64,
    /// Largest overlap seen in the last sweep, before its own correction, `d_g`.
    pub overlap_after: f64,
}

/// The buffers of the projection, kept between time steps.
#[derive(Debug, Clone, Default)]
pub struct Projector {
    p: Vec<f64>,
    w: Vec<f64>,
    dq: Vec<[f64; 2]>,
}

impl Projector {
    /// A projector with empty buffers.
    pub fn new() -> Projector {
        Projector::default()
    }

    /// Projects the positions of `bodies` out of the overlaps of `cand` (whose gaps,
    /// normals and points are updated to the moved positions, to first order).
    pub fn project(
        &mut self,
        bodies: &mut Bodies,
        cand: &mut Candidates,
        slop: f64,
        max_sweeps: usize,
    ) -> ProjectionReport {
        let overlap = cand.gap.iter().fold(0.0f64, |m, &g| m.max(-g));
        let mut report = ProjectionReport {
            sweeps: 0,
            overlap_before: overlap,
            overlap_after: overlap,
        };
        if overlap <= slop || max_sweeps == 0 {
            return report;
        }
        let m = cand.len();
        self.p.clear();
        self.p.resize(m, 0.0);
        self.w.clear();
        self.w.extend((0..m).map(|c| {
            let n = cand.normal[c];
            [cand.a[c], cand.b[c]]
                .iter()
                .map(|&s| {
                    let im = bodies.inv_mass[s as usize];
                    im[0] * n[0] * n[0] + im[1] * n[1] * n[1]
                })
                .sum::<f64>()
        }));
        self.dq.clear();
        self.dq.resize(bodies.len(), [0.0; 2]);
        let target = 0.5 * slop;
        for sweep in 0..max_sweeps {
            let mut worst = 0.0f64;
            for c in 0..m {
                let w = self.w[c];
                if w <= 0.0 {
                    continue;
                }
                let (a, b) = (cand.a[c] as usize, cand.b[c] as usize);
                let n = cand.normal[c];
                let (da, db) = (self.dq[a], self.dq[b]);
                let g = cand.gap[c] + n[0] * (db[0] - da[0]) + n[1] * (db[1] - da[1]);
                worst = worst.max(-g);
                let dp = (-g / w).max(-self.p[c]);
                if dp == 0.0 {
                    continue;
                }
                self.p[c] += dp;
                let (ia, ib) = (bodies.inv_mass[a], bodies.inv_mass[b]);
                self.dq[a][0] -= ia[0] * dp * n[0];
                self.dq[a][1] -= ia[1] * dp * n[1];
                self.dq[b][0] += ib[0] * dp * n[0];
                self.dq[b][1] += ib[1] * dp * n[1];
            }
            report.sweeps = sweep + 1;
            report.overlap_after = worst;
            if worst <= target {
                break;
            }
        }
        for (q, d) in bodies.pos.iter_mut().zip(&self.dq) {
            q[0] += d[0];
            q[1] += d[1];
        }
        for c in 0..m {
            let (a, b) = (cand.a[c] as usize, cand.b[c] as usize);
            let n = cand.normal[c];
            let (da, db) = (self.dq[a], self.dq[b]);
            cand.gap[c] += n[0] * (db[0] - da[0]) + n[1] * (db[1] - da[1]);
            let pt = &mut cand.point[c];
            pt[0] += 0.5 * (da[0] + db[0]);
            pt[1] += 0.5 * (da[1] + db[1]);
        }
        report
    }
}

#[cfg(test)]
mod tests {
    use super::super::bodies::Shape;
    use super::super::detect::Detector;
    use super::*;

    #[test]
    fn overlaps_are_projected_out_and_velocities_are_left_alone() {
        let mut b = Bodies::new();
        // A column of three discs sunk into each other and into the floor.
        for k in 0..3 {
            b.add_disc([0.0, 0.48 + 0.97 * k as f64], 0.5, 1.0, true, 0.0, k);
        }
        b.add_imposed([0.0, -1.0], Shape::Box { half: [5.0, 1.0] }, 0.0, -1);
        b.vel[1] = [0.1, 0.2, 0.3];
        let mut cand = Candidates::default();
        Detector::new().detect(&b, 0.05, &mut cand);
        let report = Projector::new().project(&mut b, &mut cand, 1e-4, 100);
        assert!(report.overlap_before > 0.029, "{report:?}");
        assert!(report.overlap_after <= 0.5e-4, "{report:?}");
        let mut fresh = Candidates::default();
        Detector::new().detect(&b, 0.05, &mut fresh);
        for g in &fresh.gap {
            assert!(*g > -1e-4, "{:?}", fresh.gap);
        }
        // The linearised gaps are the true ones (the normals are vertical).
        for (g, f) in cand.gap.iter().zip(&fresh.gap) {
            assert!((g - f).abs() < 1e-12);
        }
        assert_eq!(b.vel[1], [0.1, 0.2, 0.3]);
        // Nothing to correct: nothing moves.
        let before = b.pos.clone();
        let again = Projector::new().project(&mut b, &mut fresh, 1e-4, 100);
        assert_eq!(again.sweeps, 0);
        assert_eq!(b.pos, before);
    }
}
