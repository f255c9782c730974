//! The contact problem of one time step and its solver, nonlinear Gauss–Seidel (NSGS).
//!
//! Unknowns: the impulse `r = (r_n, r_t)` of every active contact over the time step. At
//! each contact, with `u` the relative velocity at the end of the step (`u_n > 0`
//! separates):
//!
//! - Signorini at the velocity level (Moreau's inelastic impact law, restitution 0):
//!   `0 <= r_n  ⊥  u_n >= 0` — the normal impulse only pushes, and only while the bodies
//!   do not part;
//! - Coulomb: `|r_t| <= mu r_n`, and if `u_t != 0` then `r_t = -mu r_n u_t/|u_t|` — below
//!   the limit the contact sticks, at it the friction opposes the slip.
//!
//! NSGS sweeps the contacts one at a time: with every other impulse held, the contact's
//! velocity is `u = u_0 + W r` (its 2x2 Delassus block `W`, [`super::delassus`]), and this
//! local problem is solved exactly ([`local_coulomb`]: separate, stick, or slide one way or
//! the other). The bodies' velocities are kept up to date after each contact, so a sweep
//! costs O(contacts). Sweeps alternate forward and backward over the contacts (symmetric
//! Gauss–Seidel): with contacts ordered from the bottom of the pile up, the backward sweep
//! carries the weight down and the forward one the reactions up. The impulses are
//! converged when a sweep changes them by less than the tolerance relative to their size,
//! `|r_s - r_s-1| <= tol |r_s|` (Euclidean norms over all contacts), as Siconos's
//! `fc2d_nsgs` judges.

use super::delassus::Row;

/// The exact solution of one contact's local problem: the impulse `[r_n, r_t]` for which
/// the velocity `u = u0 + W r` (`W = [W_nn, W_nt, W_tt]`) and `r` satisfy Signorini and
/// Coulomb with coefficient `mu`. `u0` is the contact's velocity without its own impulse.
pub fn local_coulomb(u0: [f64; 2], w: [f64; 3], mu: f64) -> [f64; 2] {
    // Separation: the bodies part (or stay in touch) without any push.
    if u0[0] >= 0.0 {
        return [0.0, 0.0];
    }
    let [wnn, wnt, wtt] = w;
    // Stick: u = 0.
    let det = wnn * wtt - wnt * wnt;
    let mut s0 = 1.0;
    if det > 0.0 {
        let rn = -(wtt * u0[0] - wnt * u0[1]) / det;
        let rt = -(wnn * u0[1] - wnt * u0[0]) / det;
        if rn >= 0.0 && rt.abs() <= mu * rn {
            return [rn, rt];
        }
        // Sticking would take more friction than the cone holds: the contact slips the
        // other way round from the friction it would need.
        s0 = if rt > 0.0 { -1.0 } else { 1.0 };
    }
    // Slide with slip direction s: r_t = -s mu r_n, u_n = 0, s u_t >= 0.
    for s in [s0, -s0] {
        let denom = wnn - s * mu * wnt;
        if denom <= 0.0 {
            continue;
        }
        let rn = -u0[0] / denom;
        let ut = u0[1] + (wnt - s * mu * wtt) * rn;
        if s * ut >= 0.0 {
            return [rn, -s * mu * rn];
        }
    }
    // Only reached through rounding at the stick-slip boundary: the normal impulse alone.
    [-u0[0] / wnn, 0.0]
}

/// How the solver ended for one time step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SolveReport {
    /// Sweeps made.
    pub iterations: usize,
    /// Whether the tolerance was met (else the sweep bound was reached).
    pub converged: bool,
    /// Relative change of the impulses in the last sweep.
    pub change: f64,
}

/// The solver's knobs, from [`super::Settings`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverKnobs {
    /// Relative change of the impulses at which they are converged.
    pub tolerance: f64,
    /// Largest number of sweeps.
    pub max_iterations: usize,
    /// Over-relaxation of each contact's update (1: none).
    pub relaxation: f64,
}

/// Solves the contact problem of `rows` by NSGS, starting from their impulses `r` (warm
/// start) with the velocities `v` already holding those impulses' effect (and the free
/// motion of the step). On return `v` holds the end-of-step velocities and each row its
/// impulse.
pub fn solve(
    rows: &mut [Row],
    v: &mut [[f64; 3]],
    inv_mass: &[[f64; 3]],
    knobs: SolverKnobs,
) -> SolveReport {
    let mut report = SolveReport::default();
    if rows.is_empty() {
        report.converged = true;
        return report;
    }
    let tol2 = knobs.tolerance * knobs.tolerance;
    let omega = knobs.relaxation;
    for sweep in 0..knobs.max_iterations {
        let (mut change2, mut norm2) = (0.0f64, 0.0f64);
        let mut visit = |row: &mut Row| {
            let u = row.velocity(v);
            let [wnn, wnt, wtt] = row.w;
            let [rn, rt] = row.r;
            let u0 = [u[0] - wnn * rn - wnt * rt, u[1] - wnt * rn - wtt * rt];
            let exact = local_coulomb(u0, row.w, row.mu);
            let new = if omega == 1.0 {
                exact
            } else {
                relaxed(row.r, exact, omega, row.mu)
            };
            let d = [new[0] - rn, new[1] - rt];
            if d[0] != 0.0 || d[1] != 0.0 {
                row.apply(d, v, inv_mass);
                row.r = new;
            }
            change2 += d[0] * d[0] + d[1] * d[1];
            norm2 += new[0] * new[0] + new[1] * new[1];
        };
        if sweep % 2 == 0 {
            rows.iter_mut().rev().for_each(&mut visit);
        } else {
            rows.iter_mut().for_each(&mut visit);
        }
        report.iterations = sweep + 1;
        report.change = if norm2 > 0.0 {
            (change2 / norm2).sqrt()
        } else {
            0.0
        };
        if change2 <= tol2 * norm2 {
            report.converged = true;
            break;
        }
    }
    report
}

/// `old + omega (exact - old)`, projected back into the Coulomb cone (a relaxation above 1
/// can leave it).
fn relaxed(old: [f64; 2], exact: [f64; 2], omega: f64, mu: f64) -> [f64; 2] {
    let rn = (old[0] + omega * (exact[0] - old[0])).max(0.0);
    let rt = (old[1] + omega * (exact[1] - old[1])).clamp(-mu * rn, mu * rn);
    [rn, rt]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Checks Signorini and Coulomb at `u = u0 + W r`.
    fn assert_solves(u0: [f64; 2], w: [f64; 3], mu: f64) -> &'static str {
        let r = local_coulomb(u0, w, mu);
        let u = [
            u0[0] + w[0] * r[0] + w[1] * r[1],
            u0[1] + w[1] * r[0] + w[2] * r[1],
        ];
        let scale = u0[0].abs() + u0[1].abs() + 1e-300;
        let eps = 1e-12 * scale;
        let ctx = format!("u0 {u0:?} W {w:?} mu {mu}: r {r:?} u {u:?}");
        assert!(r[0] >= 0.0 && u[0] >= -eps, "{ctx}");
        assert!(
            (r[0] * u[0]).abs() <= eps * (r[0] + 1.0),
            "complementarity: {ctx}"
        );
        assert!(
            r[1].abs() <= mu * r[0] * (1.0 + 1e-12) + 1e-300,
            "cone: {ctx}"
        );
        if r[0] == 0.0 {
            return "separate";
        }
        if u[1].abs() <= eps {
            "stick"
        } else {
            // Sliding: at the limit, against the slip.
            assert!(
                (r[1].abs() - mu * r[0]).abs() <= 1e-12 * r[0],
                "limit: {ctx}"
            );
            assert!(r[1] * u[1] < 0.0, "against the slip: {ctx}");
            "slide"
        }
    }

    #[test]
    fn the_local_problem_is_solved_exactly_in_every_case() {
        let mut seen = std::collections::BTreeMap::new();
        let mut s = 7u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..20000 {
            // A symmetric positive definite block, coupled or not.
            let wnn = 0.1 + next().abs();
            let wtt = 0.1 + 3.0 * next().abs();
            let wnt = 0.9 * next() * (wnn * wtt).sqrt();
            let mu = 0.6 * next().abs();
            let u0 = [next(), next()];
            for w in [[wnn, 0.0, wtt], [wnn, wnt, wtt]] {
                *seen.entry(assert_solves(u0, w, mu)).or_insert(0) += 1;
            }
        }
        assert_eq!(seen.len(), 3, "{seen:?}");
        // Frictionless: the tangential impulse is always 0.
        assert_eq!(local_coulomb([-1.0, 3.0], [1.0, 0.0, 3.0], 0.0)[1], 0.0);
    }

    #[test]
    fn a_chain_of_contacts_converges_to_the_load_it_carries() {
        // A column of 10 equal point masses (mass 1) on a fixed support (slot 10), each
        // pressed by its own weight's impulse over a step: contact k (below mass k) carries
        // the weight of masses k .. 9.
        let n = 10;
        let mut inv_mass = vec![[1.0, 1.0, 0.0]; n];
        inv_mass.push([0.0; 3]);
        let mut v = vec![[0.0, -1.0, 0.0]; n];
        v.push([0.0; 3]);
        let mut rows = Vec::new();
        rows.push(Row::new(
            0,
            n as u32,
            [0.0, -1.0],
            [0.0, 0.0],
            &inv_mass,
            0.3,
        ));
        for k in 1..n {
            rows.push(Row::new(
                (k - 1) as u32,
                k as u32,
                [0.0, 1.0],
                [0.0, 0.0],
                &inv_mass,
                0.3,
            ));
        }
        let knobs = SolverKnobs {
            tolerance: 1e-10,
            max_iterations: 10000,
            relaxation: 1.0,
        };
        let report = solve(&mut rows, &mut v, &inv_mass, knobs);
        assert!(report.converged, "{report:?}");
        for (k, row) in rows.iter().enumerate() {
            assert!(
                (row.r[0] - (n - k) as f64).abs() < 1e-6 * (n - k) as f64,
                "{k}: {:?}",
                row.r
            );
        }
        for vk in &v[..n] {
            assert!(vk[1].abs() < 1e-6, "{vk:?}");
        }
    }
}
