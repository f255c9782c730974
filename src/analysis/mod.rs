//! Measurements on recorded rest states, never on the engine, one folder per concept of
//! SPEC.md, "What is measured":
//!
//! - [`field`]: the long-term displacement field, its profiles, and the kinematic silo
//!   model fitted to it.
//! - [`avalanches`]: the avalanche size `N_A(k)`, power-law and exponential tails, the
//!   waiting times between large avalanches, and where a quantity steps along a sweep.
//! - [`arches`]: the free space above the tip, the arch that bounds it, and arches
//!   followed over their life.
//! - [`forces`]: the loads on the supports, the balance of every body, the stress and
//!   Janssen's profile, and a run's forces reduced for its ensemble.
//! - [`packing`]: the structure of a rest state.
//! - [`results`]: every result an ensemble writes (`results.ron`/`.json`): the schema
//!   that [`ensemble`] fills and nothing else defines.
//! - [`ensemble`]: the accumulator that gathers a width's runs and reduces them, concept
//!   by concept, into its [`results::WidthResults`].
//! - [`resample`] and [`neighbours`], with [`median`] here: the statistics and the
//!   neighbour grid that every concept may use.
//!
//! The concept folders use only the shared statistics and each other, never `results` or
//! `ensemble`. All statistics are in `f64`; lengths in `d_g`; times in steps. No function
//! panics on any input: empty or degenerate data give `None`, `Err` or an empty result.

pub mod arches;
pub mod avalanches;
pub mod ensemble;
pub mod field;
pub mod forces;
pub mod neighbours;
pub mod packing;
pub mod resample;
pub mod results;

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
