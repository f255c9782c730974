//! The forces of a run, reduced to what its ensemble needs: the load on the intruder
//! against step, the distribution of contact forces, the balance of every disc, the
//! Coulomb limit, the stress maps and Janssen's profile. The ensemble gathers them
//! ([`crate::analysis::ensemble`]).
//!
//! The **load** on the intruder is the downward force the discs put on it, `-F_y` in `m_g g`;
//! the **tip load** is the part carried by the round tip (contacts above the cap's centre).

use crate::analysis::forces::loads::{balance_residuals, disc_weight};
use crate::analysis::forces::stress::{
    fit_janssen, slice_profile, stress_moments, JanssenFit, StressMaps,
};
use crate::analysis::packing::state::BulkRegion;
use crate::analysis::packing::structure::cell_of;
use crate::output::contacts::Contact;
use crate::output::run_folder::RecordedRun;

/// Width of the bins of `f / <f>`.
pub const FORCE_BIN: f64 = 0.1;

/// Largest `f / <f>` binned.
pub const FORCE_MAX: f64 = 15.0;

/// Height of the horizontal bands within which `<f>` is taken, `d_g`.
pub const FORCE_BAND: f64 = 5.0;

/// The exponential tail of `f / <f>` is fitted above this (the literature's `f > <f>`).
pub const FORCE_TAIL_FROM: f64 = 1.0;

/// Side of the bins of the stress maps, `d_g`.
pub const STRESS_BIN: f64 = 2.0;

/// The stress maps reach this far beside the intruder's axis and above and below its tip,
/// `d_g`.
pub const STRESS_MAP_HALF_WIDTH: f64 = 30.0;

/// See [`STRESS_MAP_HALF_WIDTH`].
pub const STRESS_MAP_ABOVE: f64 = 40.0;

/// See [`STRESS_MAP_HALF_WIDTH`].
pub const STRESS_MAP_BELOW: f64 = 16.0;

/// Height of the horizontal slices of Janssen's profile, `d_g`.
pub const SLICE_HEIGHT: f64 = 2.0;

/// Lags of the cross-correlation of the load's drop with `N_A`, steps.
pub const LAGS: std::ops::RangeInclusive<i32> = -3..=3;

/// Balance residuals on logarithmic bins, for pooled quantiles over runs.
#[derive(Debug, Clone, PartialEq)]
pub struct LogHistogram {
    counts: Vec<u64>,
    below: u64,
    pub(crate) max: f64,
}

/// Bins a decade, and the decades of [`LogHistogram`] from `1e-7`.
const PER_DECADE: f64 = 20.0;

const DECADES: f64 = 10.0;

const LOG_FROM: f64 = -7.0;

impl LogHistogram {
    pub(crate) fn new() -> LogHistogram {
        LogHistogram {
            counts: vec![0; (PER_DECADE * DECADES) as usize],
            below: 0,
            max: 0.0,
        }
    }

    fn add(&mut self, v: f64) {
        if !v.is_finite() {
            return;
        }
        self.max = self.max.max(v);
        let k = ((v.log10() - LOG_FROM) * PER_DECADE).floor();
        if k < 0.0 || v <= 0.0 {
            self.below += 1;
        } else {
            let k = (k as usize).min(self.counts.len() - 1);
            self.counts[k] += 1;
        }
    }

    pub(crate) fn merge(&mut self, o: &LogHistogram) {
        for (a, b) in self.counts.iter_mut().zip(&o.counts) {
            *a += b;
        }
        self.below += o.below;
        self.max = self.max.max(o.max);
    }

    /// The `q`-quantile, to within a bin (a twentieth of a decade); NaN when empty.
    pub fn quantile(&self, q: f64) -> f64 {
        let n = self.below + self.counts.iter().sum::<u64>();
        if n == 0 {
            return f64::NAN;
        }
        let target = (q * n as f64).ceil().max(1.0) as u64;
        let mut seen = self.below;
        if seen >= target {
            return 10f64.powf(LOG_FROM);
        }
        for (k, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen >= target {
                // The bin's geometric centre.
                return 10f64
                    .powf(LOG_FROM + (k as f64 + 0.5) / PER_DECADE)
                    .min(self.max);
            }
        }
        self.max
    }
}

/// The forces of one run, reduced.
#[derive(Debug, Clone)]
pub struct RunForces {
    /// Downward force of the discs on the intruder at every rest state, `m_g g`.
    pub intruder_load: Vec<f64>,
    /// The part of it on the round tip.
    pub tip_load: Vec<f64>,
    /// Share of the contacts at the Coulomb limit, every rest state.
    pub at_coulomb_limit: Vec<f64>,
    /// Share of the weight of the discs and lids that the walls' friction carries, every
    /// rest state.
    pub wall_friction_share: Vec<f64>,
    /// Largest relative difference between the weight of discs and lids and what the floor,
    /// walls and intruder carry, over the rest states.
    pub supports_error: f64,
    /// States whose contact network was kept.
    pub network_states: usize,
    /// The discs' balance residuals over every kept state.
    pub residuals: LogHistogram,
    /// Counts of `f / <f>` of the disc–disc contacts on bins of [`FORCE_BIN`] from 0, each
    /// force over the mean of its state's band of depth ([`FORCE_BAND`]).
    pub force_counts: Vec<u64>,
    /// Contacts in the tail `f / <f> >= FORCE_TAIL_FROM`, and the sum of their excess over
    /// it: the exponential tail's sufficient statistics.
    pub tail: (u64, f64),
    /// The Love–Weber stress around the tip, in the tip's frame, over every kept state.
    pub stress: StressMaps,
    /// Janssen's profile of state 0: `(z, sigma_yy, sigma_xx, weight per area)` of the
    /// slices.
    pub slices: Vec<[f64; 4]>,
    /// The depth of the tip below the lids in state 0, `d_g`: Janssen's fit stays above it.
    pub tip_depth: f64,
    /// Janssen's fit to it.
    pub janssen: Option<JanssenFit>,
    /// `sigma_xx / sigma_yy` of state 0's bulk region, the direct measure of `K`.
    pub k_direct: f64,
    /// The same in the last state, after the withdrawal under the engine's own contacts.
    pub k_direct_last: f64,
}

/// Empty stress maps in the tip's frame, one column of bins centred on the axis.
pub fn empty_stress_maps() -> StressMaps {
    let nx = (2.0 * STRESS_MAP_HALF_WIDTH / STRESS_BIN) as usize + 1;
    let ny = ((STRESS_MAP_ABOVE + STRESS_MAP_BELOW) / STRESS_BIN) as usize;
    StressMaps::new(
        [-STRESS_MAP_HALF_WIDTH - 0.5 * STRESS_BIN, -STRESS_MAP_BELOW],
        STRESS_BIN,
        nx,
        ny,
    )
}

/// The forces of `run` reduced, `None` without force files.
pub fn run_forces(run: &RecordedRun) -> Option<RunForces> {
    let forces = run.forces.as_ref()?;
    let s = &run.info.scene;
    let d = s.discs.small_diameter;
    let weights: Vec<f64> = run.radii.iter().map(|&r| disc_weight(r, d)).collect();
    let disc_weight_total: f64 = weights.iter().sum();
    // The lids share `weight` times the discs' weight (sim::packing).
    let lid_weight = s.lids.weight * disc_weight_total;
    let pile = disc_weight_total + lid_weight;
    let mut out = RunForces {
        intruder_load: Vec::new(),
        tip_load: Vec::new(),
        at_coulomb_limit: Vec::new(),
        wall_friction_share: Vec::new(),
        supports_error: 0.0,
        network_states: 0,
        residuals: LogHistogram::new(),
        force_counts: vec![0; (FORCE_MAX / FORCE_BIN) as usize],
        tail: (0, 0.0),
        stress: empty_stress_maps(),
        slices: Vec::new(),
        tip_depth: f64::NAN,
        janssen: None,
        k_direct: f64::NAN,
        k_direct_last: f64::NAN,
    };
    let last = run.positions.len().saturating_sub(1);
    for l in &forces.loads {
        out.intruder_load.push(-l.intruder[1]);
        out.tip_load.push(-l.tip[1]);
        out.at_coulomb_limit.push(l.at_coulomb_limit);
        let walls = l.left_wall[1] + l.right_wall[1];
        out.wall_friction_share.push(walls / pile);
        let carried = l.floor[0] + walls - l.intruder[1];
        out.supports_error = out.supports_error.max((carried - pile).abs() / pile);
    }
    for (k, p) in run.positions.iter().enumerate() {
        let network = forces.networks.state(k);
        if network.is_empty() {
            continue;
        }
        out.network_states += 1;
        for r in balance_residuals(network, &run.radii, d) {
            out.residuals.add(r);
        }
        add_force_ratios(network, &mut out.force_counts, &mut out.tail);
        let moments = stress_moments(network, p);
        let tip = run.steps.get(k).map_or(0.0, |r| r.tip_y);
        let cell = cell_of(run, k);
        // A bin's mean counts the states in which it lies a bin clear of the floor and the
        // lids: the discs touching them are layered, and a bin reached only in the deepest
        // states would average a few.
        out.stress.add(
            p,
            &moments,
            [0.0, tip],
            (cell.floor_y + STRESS_BIN, cell.top_y - STRESS_BIN),
        );
        if k == 0 {
            let cell = cell_of(run, 0);
            out.slices = slice_profile(
                p,
                &moments,
                &weights,
                s.cell.width,
                cell.top_y,
                cell.floor_y,
                SLICE_HEIGHT,
            );
            out.tip_depth = cell.top_y - cell.tip_y;
            out.janssen = janssen_of(&out.slices, out.tip_depth, s.cell.width, wall_mu(run));
            out.k_direct = bulk_stress_ratio(BulkRegion::of(cell), p, &moments);
        }
        if k == last && k > 0 {
            out.k_direct_last = bulk_stress_ratio(BulkRegion::of(cell), p, &moments);
        }
    }
    Some(out)
}

/// `sigma_xx / sigma_yy` of the discs whose centre lies in `region`, from their stress
/// moments.
fn bulk_stress_ratio(region: BulkRegion, positions: &[[f32; 2]], moments: &[[f64; 4]]) -> f64 {
    let (mut sxx, mut syy) = (0.0, 0.0);
    for (q, m) in positions.iter().zip(moments) {
        if region.contains(q[0] as f64, q[1] as f64) {
            sxx += m[0];
            syy += m[3];
        }
    }
    sxx / syy
}

/// The friction coefficient between a disc and a wall: as rapier combines the two surfaces'
/// (their mean), or the DEM's own wall coefficient for a run of the DEM yardstick.
pub fn wall_mu(run: &RecordedRun) -> f64 {
    if let crate::output::run_record::Source::Dem { settings, .. } = &run.info.source {
        return settings.wall_friction;
    }
    let m = &run.info.scene.material;
    0.5 * (m.friction + m.wall_friction)
}

/// Janssen's fit to slices `(z, sigma_yy, sigma_xx, weight per area)`: the slices wholly in
/// the pile (but the top one, which the lids' contacts layer) and above the depth `above`
/// (the tip's: below it the intruder, not only the walls, holds up the weight), with the
/// mean weight per area of those slices.
pub fn janssen_of(slices: &[[f64; 4]], above: f64, width: f64, mu_w: f64) -> Option<JanssenFit> {
    let inner: Vec<[f64; 4]> = slices
        .iter()
        .skip(1)
        .take_while(|s| s[0] + 0.5 * SLICE_HEIGHT <= above)
        .copied()
        .collect();
    if inner.is_empty() {
        return None;
    }
    let rho_g = inner.iter().map(|s| s[3]).sum::<f64>() / inner.len() as f64;
    let pts: Vec<(f64, f64)> = inner.iter().map(|s| (s[0], s[1])).collect();
    fit_janssen(&pts, rho_g, width, mu_w)
}

/// Bins `f / <f>` of the disc–disc contacts of one state, `<f>` the mean normal force of
/// the disc–disc contacts of the same horizontal band of [`FORCE_BAND`] `d_g` (by contact
/// point): the pressure grows with depth, and one mean over the whole pile would mix the
/// scales of all depths into the distribution.
fn add_force_ratios(network: &[Contact], counts: &mut [u64], tail: &mut (u64, f64)) {
    let band = |c: &Contact| (c.point[1] as f64 / FORCE_BAND).floor() as i64;
    let between_discs = || {
        network
            .iter()
            .filter(|c| c.a >= 0 && c.b >= 0 && c.normal_force > 0.0)
    };
    let mut sums: std::collections::HashMap<i64, (usize, f64)> = Default::default();
    for c in between_discs() {
        let e = sums.entry(band(c)).or_default();
        e.0 += 1;
        e.1 += c.normal_force as f64;
    }
    for c in between_discs() {
        let (n, sum) = sums[&band(c)];
        let x = c.normal_force as f64 * n as f64 / sum;
        let k = (x / FORCE_BIN).floor() as usize;
        if let Some(slot) = counts.get_mut(k) {
            *slot += 1;
        }
        if x >= FORCE_TAIL_FROM {
            tail.0 += 1;
            tail.1 += x - FORCE_TAIL_FROM;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_exponential_tail_of_synthetic_forces_is_recovered() {
        // Forces of an exponential distribution of rate 1.7 (inverse-CDF samples on a fine
        // uniform grid): the tail above 1, rescaled by the mean, decays at 1.7 * mean.
        let beta = 1.7;
        let forces: Vec<f32> = (1..20000)
            .map(|i| (-(1.0 - i as f64 / 20000.0).ln() / beta) as f32)
            .collect();
        let mean = forces.iter().map(|&f| f as f64).sum::<f64>() / forces.len() as f64;
        let network: Vec<Contact> = forces
            .iter()
            .map(|&f| Contact {
                a: 0,
                b: 1,
                point: [0.0; 2],
                normal: [0.0, 1.0],
                normal_force: f,
                tangential_force: 0.0,
            })
            .collect();
        let mut counts = vec![0; (FORCE_MAX / FORCE_BIN) as usize];
        let mut tail = (0, 0.0);
        add_force_ratios(&network, &mut counts, &mut tail);
        let rate = tail.0 as f64 / tail.1;
        assert!(
            (rate - beta * mean).abs() < 0.02,
            "{rate} vs {}",
            beta * mean
        );
        assert_eq!(counts.iter().sum::<u64>(), forces.len() as u64);
    }

    #[test]
    fn log_histogram_quantiles_fall_within_a_bin() {
        let mut h = LogHistogram::new();
        for i in 1..=1000 {
            h.add(i as f64 * 1e-3);
        }
        let m = h.quantile(0.5);
        assert!((m / 0.5 - 1.0).abs() < 0.13, "{m}");
        assert_eq!(h.quantile(1.0), 1.0);
    }
}
