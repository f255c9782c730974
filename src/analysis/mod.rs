//! Measurements on recorded rest states, never on the engine: one file per measurement of
//! SPEC.md, "What is measured".
//!
//! - [`displacement`]: the long-term vertical displacement field on a grid, and its
//!   profiles along horizontal and vertical lines.
//! - [`kinematic_fit`]: the diffusive kinematic model of quasistatic silo flow and its
//!   weighted least-squares fit to the displacement field above the tip.
//! - [`avalanche`]: the avalanche size `N_A(k)` between consecutive rest states and
//!   binned probability densities.
//! - [`powerlaw`]: maximum-likelihood power-law tails with an objective lower cut-off
//!   (Clauset, Shalizi & Newman 2009), exponential tails, and their comparison.
//! - [`waiting`]: waiting times between avalanches larger than a threshold.
//! - [`change_point`]: where a quantity steps between two plateaus along a swept
//!   parameter (the critical width).
//! - [`free_space`]: the free space above the tip, where a probe disc fits, held open
//!   or not, on a fine grid.
//! - [`arch`]: the arch above a narrow intruder's tip in one rest state: the ceiling of
//!   the held-open free space, base to base.
//! - [`arch_life`]: arches followed over their whole life, from formation to the step
//!   that breaks them.
//! - [`forces`]: the loads on the supports from a contact network, the balance of every
//!   disc and lid, and the contacts at the Coulomb limit.
//! - [`stress`]: the Love–Weber stress of the contact forces on bins and slices, and
//!   Janssen's profile fitted to the vertical stress against depth.
//! - [`packing_state`]: the structure of a rest state: packing fraction, coordination
//!   number, rattlers, fabric of the contact normals.
//! - [`force_stats`]: a run's forces reduced for its ensemble, and the ensemble's force
//!   and structure results with errors over runs.
//! - [`resample`]: errors of ensemble quantities by resampling whole runs.
//! - [`neighbours`]: the one neighbour grid over disc centres.
//!
//! All statistics are in `f64`; lengths in `d_g`; times in steps. No function panics on
//! any input: empty or degenerate data give `None`, `Err` or an empty result.

pub mod arch;
pub mod arch_life;
pub mod avalanche;
pub mod change_point;
pub mod displacement;
pub mod ensemble;
pub mod force_stats;
pub mod forces;
pub mod free_space;
pub mod kinematic_fit;
pub mod neighbours;
pub mod packing_state;
pub mod powerlaw;
pub mod resample;
pub mod stress;
pub mod waiting;

/// Median of a sample (the mean of the two middle values for an even count); `None` when
/// the sample is empty. NaN values sort last.
pub fn median(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    let mut v: Vec<f64> = values.into_iter().collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn median_of_odd_even_and_empty_samples() {
        assert_eq!(super::median([3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(super::median([4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(super::median(std::iter::empty()), None);
    }
}
