//! The stress that holds the packing: the Love–Weber stress of the contact forces, coarse-
//! grained on bins, along the axis above the tip, and in horizontal slices against depth,
//! where Janssen's saturating profile is fitted.
//!
//! A disc `p` whose contacts `c` sit at points `x_c` and push on it with forces `f_c` carries
//! the stress moment `s_p = -sum_c (x_c - x_p) f_c` (a 2x2 tensor; the minus makes
//! compression positive, the convention of granular mechanics). The Love–Weber stress of a
//! region of area `A` is `sigma = (1/A) sum_{p in A} s_p`, the discs counted by their
//! centres. In 2D a stress is a force per length: here `m_g g / d_g`. Static equilibrium
//! makes `s_p` symmetric up to the disc's residual torque.
//!
//! **Janssen.** In a silo of width `W` whose walls carry friction `mu_w` at a ratio `K` of
//! horizontal to vertical stress, the mean vertical stress at depth `z` below the top,
//! loaded there by `q_0`, obeys `d sigma_v / dz = rho g - 2 mu_w K sigma_v / W`, so
//! `sigma_v(z) = rho g lambda (1 - e^{-z/lambda}) + q_0 e^{-z/lambda}`, with the saturation
//! length `lambda = W / (2 mu_w K)`. The fit takes `rho g` as measured (the weight of the
//! discs per area) and fits `lambda` and `q_0`.

use crate::output::contacts::Contact;
use serde::{Deserialize, Serialize};

/// The stress moment of every disc, `m_g g d_g`: `[xx, xy, yx, yy]` with `s_ij = -sum_c
/// (x_c - x_p)_i f_j`, from the recorded contacts of one state.
pub fn stress_moments(contacts: &[Contact], positions: &[[f32; 2]]) -> Vec<[f64; 4]> {
    let mut s = vec![[0.0; 4]; positions.len()];
    for c in contacts {
        for id in [c.a, c.b] {
            let Some(i) = usize::try_from(id).ok().filter(|&i| i < positions.len()) else {
                continue;
            };
            let f = c.force_on(id);
            let r = [
                c.point[0] as f64 - positions[i][0] as f64,
                c.point[1] as f64 - positions[i][1] as f64,
            ];
            s[i][0] -= r[0] * f[0];
            s[i][1] -= r[0] * f[1];
            s[i][2] -= r[1] * f[0];
            s[i][3] -= r[1] * f[1];
        }
    }
    s
}

/// The Love–Weber stress on square bins, summed over the states added: `sigma_xx`,
/// `sigma_yy` and the shear stress `sigma_xy` (the symmetric part), `m_g g / d_g`.
#[derive(Debug, Clone, PartialEq)]
pub struct StressMaps {
    /// Left and bottom edges of the bins, `d_g`.
    pub origin: [f64; 2],
    /// Side of a bin, `d_g`.
    pub bin: f64,
    /// Bins along `x`.
    pub nx: usize,
    /// Bins along `y`.
    pub ny: usize,
    /// States added.
    pub states: usize,
    sums: Vec<[f64; 3]>,
    discs: Vec<u64>,
    /// States in which each bin lay wholly within the pile.
    inside: Vec<u64>,
}

impl StressMaps {
    /// Empty maps over `x in [x0, x0 + nx bin]`, `y in [y0, y0 + ny bin]`.
    pub fn new(origin: [f64; 2], bin: f64, nx: usize, ny: usize) -> StressMaps {
        StressMaps {
            origin,
            bin,
            nx,
            ny,
            states: 0,
            sums: vec![[0.0; 3]; nx * ny],
            discs: vec![0; nx * ny],
            inside: vec![0; nx * ny],
        }
    }

    /// Adds one state: the stress moments `moments` of discs centred at `positions`,
    /// shifted by `offset` (for maps in the frame of the tip), the pile reaching from
    /// `pile.0` to `pile.1` in height (before the shift). A bin's mean is taken over the
    /// states in which it lay wholly within the pile.
    pub fn add(
        &mut self,
        positions: &[[f32; 2]],
        moments: &[[f64; 4]],
        offset: [f64; 2],
        pile: (f64, f64),
    ) {
        for iy in 0..self.ny {
            let y0 = self.origin[1] + iy as f64 * self.bin + offset[1];
            if y0 >= pile.0 && y0 + self.bin <= pile.1 {
                for k in iy * self.nx..(iy + 1) * self.nx {
                    self.inside[k] += 1;
                }
            }
        }
        for (p, s) in positions.iter().zip(moments) {
            let x = p[0] as f64 - offset[0] - self.origin[0];
            let y = p[1] as f64 - offset[1] - self.origin[1];
            let (ix, iy) = ((x / self.bin).floor(), (y / self.bin).floor());
            if !(ix >= 0.0 && iy >= 0.0 && (ix as usize) < self.nx && (iy as usize) < self.ny) {
                continue;
            }
            let k = iy as usize * self.nx + ix as usize;
            self.sums[k][0] += s[0];
            self.sums[k][1] += s[3];
            self.sums[k][2] += 0.5 * (s[1] + s[2]);
            self.discs[k] += 1;
        }
        self.states += 1;
    }

    /// Whether a bin inside the pile in `m` of the states added is measured: in at least
    /// half of them, so that a bin the pile reaches only in the deepest states (near the
    /// lids, in the tip's frame) does not stand for the mean of a few.
    fn covered(&self, m: u64) -> bool {
        m > 0 && 2 * m >= self.states as u64
    }

    /// Adds another set of maps of the same bins.
    pub fn merge(&mut self, other: &StressMaps) {
        if (self.nx, self.ny) != (other.nx, other.ny) {
            return;
        }
        for (a, b) in self.sums.iter_mut().zip(&other.sums) {
            for (x, y) in a.iter_mut().zip(b) {
                *x += y;
            }
        }
        for (a, b) in self.discs.iter_mut().zip(&other.discs) {
            *a += b;
        }
        for (a, b) in self.inside.iter_mut().zip(&other.inside) {
            *a += b;
        }
        self.states += other.states;
    }

    /// The mean stress component `component` (0: `sigma_xx`, 1: `sigma_yy`, 2: `sigma_xy`)
    /// of each bin over the states in which it lay within the pile, row-major from the
    /// bottom; `None` for a bin within it in fewer than half the states, or that no disc
    /// centre entered.
    pub fn mean(&self, component: usize) -> Vec<Option<f64>> {
        let a = self.bin * self.bin;
        self.sums
            .iter()
            .zip(&self.discs)
            .zip(&self.inside)
            .map(|((s, &n), &m)| (n > 0 && self.covered(m)).then(|| s[component] / (a * m as f64)))
            .collect()
    }

    /// The mean pressure `(sigma_xx + sigma_yy) / 2` of the bins of column `ix` against the
    /// height of each bin's centre, `(y, p)`.
    pub fn column_pressure(&self, ix: usize) -> Vec<(f64, f64)> {
        let a = self.bin * self.bin;
        (0..self.ny)
            .filter_map(|iy| {
                let k = iy * self.nx + ix.min(self.nx - 1);
                (self.discs[k] > 0 && self.covered(self.inside[k])).then(|| {
                    (
                        self.origin[1] + (iy as f64 + 0.5) * self.bin,
                        0.5 * (self.sums[k][0] + self.sums[k][1]) / (a * self.inside[k] as f64),
                    )
                })
            })
            .collect()
    }
}

/// The mean stress of horizontal slices of the whole cell width, against depth below the
/// top of the pile: `(z, sigma_yy, sigma_xx, weight per area)` for slices of height `h`
/// from `top` down to `bottom`, the weights `weights` of the discs in `m_g g`.
pub fn slice_profile(
    positions: &[[f32; 2]],
    moments: &[[f64; 4]],
    weights: &[f64],
    width: f64,
    top: f64,
    bottom: f64,
    h: f64,
) -> Vec<[f64; 4]> {
    let n = (((top - bottom) / h).floor().max(0.0)) as usize;
    let mut sums = vec![[0.0f64; 3]; n];
    for ((p, s), &w) in positions.iter().zip(moments).zip(weights) {
        let z = top - p[1] as f64;
        let k = (z / h).floor();
        if k >= 0.0 && (k as usize) < n {
            let k = k as usize;
            sums[k][0] += s[3];
            sums[k][1] += s[0];
            sums[k][2] += w;
        }
    }
    let area = width * h;
    sums.iter()
        .enumerate()
        .map(|(k, s)| [(k as f64 + 0.5) * h, s[0] / area, s[1] / area, s[2] / area])
        .collect()
}

/// Janssen's profile fitted to a vertical stress against depth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JanssenFit {
    /// Saturation length `lambda`, `d_g`.
    pub saturation_length: f64,
    /// The ratio of horizontal to vertical stress at the walls, `W / (2 mu_w lambda)`.
    #[serde(rename = "K")]
    pub k: f64,
    /// Fitted load at the top, `m_g g / d_g`.
    pub top_load: f64,
    /// The weight per area used, `m_g g / d_g^2`.
    pub weight_density: f64,
    /// Root-mean-square residual of the fit, `m_g g / d_g`.
    pub residual_rms: f64,
}

/// Longest saturation length tried, `d_g`: a profile that stays hydrostatic over the pile
/// fits any longer one as well. A fit that ends there gives an infinite saturation length
/// and `K = 0`: the walls hold nothing up.
pub const JANSSEN_LAMBDA_MAX: f64 = 1.0e5;

/// Fits Janssen's profile `sigma_v(z) = rho_g lambda (1 - e^{-z/lambda}) + q_0 e^{-z/lambda}`
/// to `(z, sigma_v)` by least squares over `lambda` (scanned on a log grid from 0.1 to
/// [`JANSSEN_LAMBDA_MAX`] `d_g`, then refined) and `q_0` (linear), with the weight per area
/// `rho_g`; `K = width / (2 mu_w lambda)`. `None` with fewer than three finite points.
pub fn fit_janssen(points: &[(f64, f64)], rho_g: f64, width: f64, mu_w: f64) -> Option<JanssenFit> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    if pts.len() < 3 || !rho_g.is_finite() {
        return None;
    }
    // For a given lambda, q_0 is linear: minimise sum (r_i - q_0 e_i)^2.
    let solve = |lambda: f64| {
        let (mut se, mut sr) = (0.0, 0.0);
        for &(z, s) in &pts {
            let e = (-z / lambda).exp();
            let r = s - rho_g * lambda * (1.0 - e);
            se += e * e;
            sr += r * e;
        }
        let q0 = if se > 0.0 { sr / se } else { 0.0 };
        let sse: f64 = pts
            .iter()
            .map(|&(z, s)| {
                let e = (-z / lambda).exp();
                (s - rho_g * lambda * (1.0 - e) - q0 * e).powi(2)
            })
            .sum();
        (sse, q0)
    };
    let (lo, hi) = (0.1f64.ln(), JANSSEN_LAMBDA_MAX.ln());
    let steps = 400;
    let mut best = (f64::INFINITY, lo);
    for i in 0..=steps {
        let l = lo + (hi - lo) * i as f64 / steps as f64;
        let (sse, _) = solve(l.exp());
        if sse < best.0 {
            best = (sse, l);
        }
    }
    // Golden-section refinement on the bracket around the best grid point.
    let h = (hi - lo) / steps as f64;
    let (mut a, mut b) = ((best.1 - h).max(lo), (best.1 + h).min(hi));
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if solve(c.exp()).0 < solve(d.exp()).0 {
            b = d;
        } else {
            a = c;
        }
    }
    let lambda = (0.5 * (a + b)).exp();
    if lambda >= 0.99 * JANSSEN_LAMBDA_MAX {
        // At the scan's end the profile is hydrostatic (or bends the other way): no finite
        // saturation length, the walls hold nothing up. Its limit, sigma = rho_g z + q_0.
        let q0 = pts.iter().map(|&(z, s)| s - rho_g * z).sum::<f64>() / pts.len() as f64;
        let sse: f64 = pts.iter().map(|&(z, s)| (s - rho_g * z - q0).powi(2)).sum();
        return Some(JanssenFit {
            saturation_length: f64::INFINITY,
            k: 0.0,
            top_load: q0,
            weight_density: rho_g,
            residual_rms: (sse / pts.len() as f64).sqrt(),
        });
    }
    let (sse, q0) = solve(lambda);
    Some(JanssenFit {
        saturation_length: lambda,
        k: width / (2.0 * mu_w * lambda),
        top_load: q0,
        weight_density: rho_g,
        residual_rms: (sse / pts.len() as f64).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::contacts::body;

    #[test]
    fn a_disc_squeezed_from_both_sides_carries_its_compression() {
        // A unit disc at the origin pushed by 2 m_g g from the left and the right: s_xx = 2
        // (compression positive: two forces of 2 at lever arms of 0.5), nothing else.
        let push = |x: f32, n: [f32; 2]| Contact {
            a: body::LEFT_WALL,
            b: 0,
            point: [x, 0.0],
            normal: n,
            normal_force: 2.0,
            tangential_force: 0.0,
        };
        let s = stress_moments(
            &[push(-0.5, [1.0, 0.0]), push(0.5, [-1.0, 0.0])],
            &[[0.0; 2]],
        );
        assert_eq!(s[0], [2.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn a_column_under_gravity_has_the_hydrostatic_stress() {
        // A column of unit discs of weight 1 stacked on the floor, in a cell one d_g wide:
        // the disc k from the top carries k - 1/2 weights through its centre on average, so
        // the slice stress at depth z is the weight above it per width.
        let n = 20usize;
        let positions: Vec<[f32; 2]> = (0..n).map(|i| [0.0, 0.5 + i as f32]).collect();
        let mut contacts = Vec::new();
        for i in 0..n {
            // Disc i rests on disc i - 1 (or the floor) with the weight of discs i..n.
            let load = (n - i) as f32;
            contacts.push(Contact {
                a: if i == 0 { body::FLOOR } else { i as i32 - 1 },
                b: i as i32,
                point: [0.0, i as f32],
                normal: [0.0, 1.0],
                normal_force: load,
                tangential_force: 0.0,
            });
        }
        let m = stress_moments(&contacts, &positions);
        let w = vec![1.0; n];
        let prof = slice_profile(&positions, &m, &w, 1.0, n as f64, 0.0, 1.0);
        for (k, row) in prof.iter().enumerate() {
            // Disc at depth k + 1/2: (load below + load above) / 2 = k + 1/2.
            assert!((row[1] - (k as f64 + 0.5)).abs() < 1e-9, "{k}: {row:?}");
            assert_eq!(row[3], 1.0);
        }
    }

    #[test]
    fn the_janssen_fit_recovers_a_synthetic_profile() {
        let (rho_g, lambda, q0) = (0.9, 40.0, 3.0);
        let pts: Vec<(f64, f64)> = (0..60)
            .map(|i| {
                let z = i as f64 + 0.5;
                let e = (-z / lambda).exp();
                (z, rho_g * lambda * (1.0 - e) + q0 * e)
            })
            .collect();
        let f = fit_janssen(&pts, rho_g, 100.0, 0.25).unwrap();
        assert!(
            (f.saturation_length - lambda).abs() < 1e-3 * lambda,
            "{f:?}"
        );
        assert!((f.top_load - q0).abs() < 1e-3, "{f:?}");
        assert!((f.k - 100.0 / (2.0 * 0.25 * lambda)).abs() < 1e-2, "{f:?}");
        // A hydrostatic profile has no saturation length.
        let flat: Vec<(f64, f64)> = (0..60).map(|i| (i as f64, rho_g * i as f64 + q0)).collect();
        let f = fit_janssen(&flat, rho_g, 100.0, 0.25).unwrap();
        assert_eq!((f.saturation_length, f.k), (f64::INFINITY, 0.0), "{f:?}");
        assert!((f.top_load - q0).abs() < 1e-9, "{f:?}");
    }

    #[test]
    fn the_maps_average_over_states_and_bin_area() {
        let mut maps = StressMaps::new([-1.0, -1.0], 1.0, 2, 2);
        let pos = [[0.5f32, 0.5]];
        maps.add(&pos, &[[2.0, 1.0, 1.0, 4.0]], [0.0, 0.0], (-1.0, 1.0));
        maps.add(&pos, &[[0.0, 0.0, 0.0, 0.0]], [0.0, 0.0], (-1.0, 1.0));
        // A third state whose pile stops below the upper bins: they keep their mean.
        maps.add(&pos, &[[0.0, 0.0, 0.0, 0.0]], [0.0, 0.0], (-1.0, 0.0));
        assert_eq!(maps.mean(0)[3], Some(1.0));
        assert_eq!(maps.mean(1)[3], Some(2.0));
        assert_eq!(maps.mean(2)[3], Some(0.5));
        assert_eq!(maps.mean(1)[0], None);
        assert_eq!(maps.column_pressure(1), vec![(0.5, 1.5)]);
        // Within the pile in 2 of 4 states: still measured; in 2 of 5, not.
        maps.add(&pos, &[[0.0, 0.0, 0.0, 0.0]], [0.0, 0.0], (-1.0, 0.0));
        assert_eq!(maps.mean(1)[3], Some(2.0));
        maps.add(&pos, &[[0.0, 0.0, 0.0, 0.0]], [0.0, 0.0], (-1.0, 0.0));
        assert_eq!(maps.mean(1)[3], None);
    }
}
