//! The local operators of a contact: how the bodies' velocities make the relative velocity
//! at the contact (`u = H v`, normal and tangential), how an impulse at the contact changes
//! the bodies' velocities (`dv = M^-1 H^T r`), and the 2x2 local Delassus block `W = H M^-1
//! H^T` that ties the two: an impulse `r` changes the contact's own relative velocity by
//! `W r`.
//!
//! `u` is the velocity of `b`'s material point at the contact relative to `a`'s: `u_n > 0`
//! separates the bodies, `u_t` is the slip along `t = (-n_y, n_x)`. A rotation only enters
//! the tangential part (a disc's surface point lies on the normal through its centre), with
//! the lever arms of [`super::detect::Candidates::lever`]. With a diagonal mass matrix per
//! body, `W_nn = sum (m_x^-1 n_x^2 + m_y^-1 n_y^2)`, `W_nt` likewise with `n t`, and `W_tt =
//! sum (m_x^-1 t_x^2 + m_y^-1 t_y^2 + I^-1 lever^2)` over the two bodies: for two discs
//! `W_nn = 1/m_a + 1/m_b`, `W_nt = 0`, `W_tt = 3 W_nn`. Only a lid's contact off its faces'
//! axes has `W_nt != 0` (its single vertical freedom couples the two directions).

/// One contact of the contact problem, laid out for the solver's sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// First body's slot.
    pub a: u32,
    /// Second body's slot.
    pub b: u32,
    /// Unit normal from `a` towards `b`.
    pub n: [f64; 2],
    /// Lever arms `(rho_a x t, rho_b x t)` of the two bodies' rotations, `d_g`.
    pub lever: [f64; 2],
    /// The Delassus block `[W_nn, W_nt, W_tt]`.
    pub w: [f64; 3],
    /// Coulomb coefficient.
    pub mu: f64,
    /// The impulse `[r_n, r_t]` on `b`, mass unit times `d_g`/s.
    pub r: [f64; 2],
}

impl Row {
    /// The contact between slots `a < b` with normal `n` and levers `lever`, its Delassus
    /// block from the inverse masses, no impulse yet.
    pub fn new(
        a: u32,
        b: u32,
        n: [f64; 2],
        lever: [f64; 2],
        inv_mass: &[[f64; 3]],
        mu: f64,
    ) -> Row {
        let t = [-n[1], n[0]];
        let mut w = [0.0; 3];
        for (slot, l) in [(a, lever[0]), (b, lever[1])] {
            let [mx, my, mi] = inv_mass[slot as usize];
            w[0] += mx * n[0] * n[0] + my * n[1] * n[1];
            w[1] += mx * n[0] * t[0] + my * n[1] * t[1];
            w[2] += mx * t[0] * t[0] + my * t[1] * t[1] + mi * l * l;
        }
        Row {
            a,
            b,
            n,
            lever,
            w,
            mu,
            r: [0.0; 2],
        }
    }

    /// The relative velocity `[u_n, u_t]` of the contact under velocities `v`.
    #[inline(always)]
    pub fn velocity(&self, v: &[[f64; 3]]) -> [f64; 2] {
        let va = v[self.a as usize];
        let vb = v[self.b as usize];
        let (dx, dy) = (vb[0] - va[0], vb[1] - va[1]);
        let [nx, ny] = self.n;
        [
            nx * dx + ny * dy,
            -ny * dx + nx * dy + self.lever[1] * vb[2] - self.lever[0] * va[2],
        ]
    }

    /// Applies the impulse `d = [d_n, d_t]` of this contact to the velocities `v`: `d` on
    /// `b`, its opposite on `a`.
    #[inline(always)]
    pub fn apply(&self, d: [f64; 2], v: &mut [[f64; 3]], inv_mass: &[[f64; 3]]) {
        let [nx, ny] = self.n;
        let px = d[0] * nx - d[1] * ny;
        let py = d[0] * ny + d[1] * nx;
        let (a, b) = (self.a as usize, self.b as usize);
        let ma = inv_mass[a];
        let mb = inv_mass[b];
        let va = &mut v[a];
        va[0] -= ma[0] * px;
        va[1] -= ma[1] * py;
        va[2] -= ma[2] * self.lever[0] * d[1];
        let vb = &mut v[b];
        vb[0] += mb[0] * px;
        vb[1] += mb[1] * py;
        vb[2] += mb[2] * self.lever[1] * d[1];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `W` is what it claims: the change of the contact's relative velocity per unit
    /// impulse, for two discs, a disc on a lid's corner and a disc on a fixed box.
    #[test]
    fn the_delassus_block_is_the_response_to_a_unit_impulse() {
        let inv_mass = [
            [0.5, 0.5, 1.0],   // a disc of mass 2, radius 1 (inertia m r^2 / 2)
            [0.25, 0.25, 0.5], // a disc of mass 4, radius 1
            [0.0, 0.125, 0.0], // a lid of mass 8
            [0.0, 0.0, 0.0],   // a fixed box
        ];
        let s = 0.5f64.sqrt();
        let cases = [
            Row::new(0, 1, [0.6, 0.8], [1.0, -1.0], &inv_mass, 0.1),
            Row::new(0, 2, [s, -s], [1.0, 0.0], &inv_mass, 0.1),
            Row::new(1, 3, [0.0, -1.0], [1.0, 0.0], &inv_mass, 0.1),
        ];
        for row in cases {
            for (k, d) in [[1.0, 0.0], [0.0, 1.0]].into_iter().enumerate() {
                let mut v = [
                    [0.3, -0.2, 0.7],
                    [0.1, 0.4, -0.5],
                    [0.0, 0.2, 0.0],
                    [0.0; 3],
                ];
                let before = row.velocity(&v);
                row.apply(d, &mut v, &inv_mass);
                let after = row.velocity(&v);
                let du = [after[0] - before[0], after[1] - before[1]];
                let w = row.w;
                let expected = if k == 0 { [w[0], w[1]] } else { [w[1], w[2]] };
                assert!(
                    (du[0] - expected[0]).abs() < 1e-12 && (du[1] - expected[1]).abs() < 1e-12,
                    "{row:?} {d:?}: {du:?} against {expected:?}"
                );
            }
        }
        // Two discs: W_tt = 3 W_nn and no coupling.
        let w = cases[0].w;
        assert!((w[0] - 0.75).abs() < 1e-12 && w[1].abs() < 1e-12);
        assert!((w[2] - 2.25).abs() < 1e-12, "{w:?}");
        // The lid's corner couples the normal and the slip.
        assert!(cases[1].w[1].abs() > 0.01);
    }
}
