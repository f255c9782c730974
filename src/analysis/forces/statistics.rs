//! The forces of a run, reduced to what its ensemble needs, and the ensemble's force results
//! with their errors over runs: the load on the intruder against step and before the large
//! avalanches, the distribution of contact forces, the balance of every disc, the Coulomb
//! limit, the stress maps and Janssen's profile, and the structure of the first and last
//! state ([`crate::analysis::packing::state`]).
//!
//! The **load** on the intruder is the downward force the discs put on it, `-F_y` in `m_g g`;
//! the **tip load** is the part carried by the round tip (contacts above the cap's centre).

use crate::analysis::avalanches::sizes::LARGE_AVALANCHE;
use crate::analysis::forces::loads::{balance_residuals, disc_weight};
use crate::analysis::forces::stress::{
    fit_janssen, slice_profile, stress_moments, JanssenFit, StressMaps,
};
use crate::analysis::packing::state::{
    contacts_from_gaps, contacts_from_network, structure, BulkRegion, Cell, CoveredPoints,
    Structure, StructureMaps, CONTACT_GAP, SAMPLE_SPACING,
};
use crate::analysis::resample::{bootstrap_over_runs, standard_deviation};
use crate::output::contacts::Contact;
use crate::output::run_folder::RecordedRun;
use serde::{Deserialize, Serialize};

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
/// Side of the bins of the packing-fraction and coordination maps, `d_g`.
pub const STRUCTURE_BIN: f64 = 2.5;
/// Lags of the cross-correlation of the load's drop with `N_A`, steps.
pub const LAGS: std::ops::RangeInclusive<i32> = -3..=3;

/// Balance residuals on logarithmic bins, for pooled quantiles over runs.
#[derive(Debug, Clone, PartialEq)]
pub struct LogHistogram {
    counts: Vec<u64>,
    below: u64,
    max: f64,
}

/// Bins a decade, and the decades of [`LogHistogram`] from `1e-7`.
const PER_DECADE: f64 = 20.0;
const DECADES: f64 = 10.0;
const LOG_FROM: f64 = -7.0;

impl LogHistogram {
    fn new() -> LogHistogram {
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

    fn merge(&mut self, o: &LogHistogram) {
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

/// The structure of the first and last rest state of one run.
#[derive(Debug, Clone)]
pub struct RunStructure {
    /// State 0 and the last state.
    pub states: [Structure; 2],
    /// Their maps.
    pub maps: [StructureMaps; 2],
    /// Whether contacts are those of the recorded network (else from gaps).
    pub from_forces: bool,
    /// The height of the tip in the two states, `d_g`.
    pub tips: [f64; 2],
}

/// The cell of rest state `k` of a run: walls, floor, the bottom of the lowest lid (or the
/// top of the highest disc without lids), the intruder.
pub fn cell_of(run: &RecordedRun, k: usize) -> Cell {
    let empty: &[[f32; 2]] = &[];
    state_cell(
        &run.info.scene,
        run.lids.get(k).map_or(&[][..], |l| &l[..]),
        run.positions.get(k).map_or(empty, |p| &p[..]),
        &run.radii,
        run.steps.get(k).map_or(0.0, |r| r.tip_y),
    )
}

/// The cell of a rest state of `scene` whose lids' bottoms are `lid_bottoms` (the pile's
/// top is the lowest, or the top of the highest disc without lids) and whose tip is at
/// `tip_y`.
pub fn state_cell(
    scene: &crate::input::scene::Scene,
    lid_bottoms: &[f32],
    positions: &[[f32; 2]],
    radii: &[f32],
    tip_y: f64,
) -> Cell {
    let s = scene;
    let top = lid_bottoms
        .iter()
        .copied()
        .map(f64::from)
        .reduce(f64::min)
        .or_else(|| {
            positions
                .iter()
                .zip(radii)
                .map(|(p, &r)| (p[1] + r) as f64)
                .filter(|v| v.is_finite())
                .reduce(f64::max)
        })
        .unwrap_or(s.cell.height - s.intruder.tip_height);
    Cell {
        half_width: 0.5 * s.cell.width,
        floor_y: -s.intruder.tip_height,
        top_y: top,
        intruder_width: s.intruder.width,
        tip_y,
    }
}

/// The structure of one rest state in its bulk region, with the coverage it was sampled on.
pub fn bulk_structure(
    cell: Cell,
    positions: &[[f32; 2]],
    radii: &[f32],
    normals: &[Vec<[f64; 2]>],
) -> (Structure, CoveredPoints) {
    let coverage = CoveredPoints::new(&cell, positions, radii, SAMPLE_SPACING);
    let s = structure(&BulkRegion::of(cell), positions, normals, &coverage);
    (s, coverage)
}

/// The structure of state 0 and of the last state of `run`, from its recorded networks
/// where kept, else from gaps ([`CONTACT_GAP`]). `None` when a state has a disc not seen
/// (an experiment's tracks) or the run has no states.
pub fn run_structure(run: &RecordedRun) -> Option<RunStructure> {
    let last = run.positions.len().checked_sub(1)?;
    let mut states = [Structure::default(); 2];
    let s = &run.info.scene;
    let y1 = s.cell.height - s.intruder.tip_height;
    let mut maps = [0, 1].map(|_| {
        StructureMaps::new(
            0.5 * s.cell.width,
            -s.intruder.tip_height,
            y1,
            STRUCTURE_BIN,
        )
    });
    let mut from_forces = true;
    for (slot, k) in [0, last].into_iter().enumerate() {
        let p = &run.positions[k];
        if p.iter().any(|q| !(q[0].is_finite() && q[1].is_finite())) {
            return None;
        }
        let cell = cell_of(run, k);
        let network = run
            .forces
            .as_ref()
            .map(|f| f.networks.state(k))
            .filter(|n| !n.is_empty());
        let contacts = match network {
            Some(n) => contacts_from_network(n, p.len()),
            None => {
                from_forces = false;
                contacts_from_gaps(p, &run.radii, CONTACT_GAP)
            }
        };
        let (st, coverage) = bulk_structure(cell, p, &run.radii, &contacts);
        states[slot] = st;
        maps[slot].add(&cell, &coverage, p, &contacts);
    }
    Some(RunStructure {
        states,
        maps,
        from_forces,
        tips: [0, last].map(|k| run.steps.get(k).map_or(0.0, |r| r.tip_y)),
    })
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
    if let crate::output::run_folder::Source::Dem { settings, .. } = &run.info.source {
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

/// A mean over runs with its error (the standard deviation of the mean over bootstrap
/// resamples of the runs; NaN with one run).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OverRuns {
    /// The value over every run.
    pub value: f64,
    /// Its error over runs.
    pub error: f64,
}

impl OverRuns {
    /// A quantity that was not measured.
    pub fn unmeasured() -> Self {
        OverRuns {
            value: f64::NAN,
            error: f64::NAN,
        }
    }

    fn of(n_runs: usize, bootstrap: usize, statistic: impl Fn(&[usize]) -> Option<f64>) -> Self {
        let all: Vec<usize> = (0..n_runs).collect();
        OverRuns {
            value: statistic(&all).unwrap_or(f64::NAN),
            error: bootstrap_over_runs(n_runs, bootstrap, statistic).unwrap_or(f64::NAN),
        }
    }
}

/// The balance of the discs at rest: quantiles of the residual `|sum of contact forces +
/// weight| / weight` over every disc of every kept state of every run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Balance {
    /// Median.
    pub median: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest.
    pub max: f64,
    /// Largest relative difference between the weight of discs and lids and what the
    /// supports carry, over every state of every run.
    pub supports_error: f64,
}

/// The structure of a state (state 0 or the last), means over runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StructureResults {
    /// Packing fraction of the bulk region.
    pub packing_fraction: OverRuns,
    /// Mean contacts per disc.
    pub coordination: OverRuns,
    /// Mean contacts per disc without the rattlers.
    pub coordination_without_rattlers: OverRuns,
    /// Share of rattlers (fewer than two contacts).
    pub rattlers: OverRuns,
    /// Anisotropy of the fabric of the contact normals.
    pub fabric_anisotropy: OverRuns,
}

/// Janssen's profile fitted to the ensemble's mean vertical stress of state 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JanssenResults {
    /// Ratio of horizontal to vertical stress at the walls, `W / (2 mu_w lambda)`: Janssen's
    /// `K` if the walls' friction is fully mobilised.
    #[serde(rename = "K")]
    pub k: OverRuns,
    /// Saturation length, `d_g`.
    pub saturation_length: OverRuns,
    /// The fitted load at the top, `m_g g / d_g`.
    pub top_load: OverRuns,
    /// The lids' weight per cell width, `m_g g / d_g`: what `top_load` should be.
    pub lid_load: f64,
    /// The disc–wall friction coefficient `mu_w` (the engine's mean of the two surfaces').
    pub wall_mu: f64,
    /// `sigma_xx / sigma_yy` in the bulk region of state 0: `K` measured directly.
    pub k_direct: OverRuns,
    /// The same in the last state (NaN in results written before it was measured).
    #[serde(default = "OverRuns::unmeasured")]
    pub k_direct_last: OverRuns,
    /// Share of the weight of discs and lids that the walls' friction carries, mean over
    /// states.
    pub wall_friction_share: OverRuns,
    /// The wall friction that the fitted saturation length implies with `K` measured
    /// directly, `W / (2 k_direct lambda)`: how much of `mu_w` the walls mobilise (Janssen
    /// assumes all of it).
    pub mobilised_wall_friction: OverRuns,
}

/// The forces of one intruder width.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ForceResults {
    /// Runs with force files.
    pub runs: usize,
    /// Mean downward load of the discs on the intruder, `m_g g`.
    pub intruder_load: OverRuns,
    /// Mean load on the round tip, `m_g g`.
    pub tip_load: OverRuns,
    /// The tip load's standard deviation over the states of a run, over its mean: its
    /// fluctuation.
    pub tip_load_fluctuation: OverRuns,
    /// Mean tip load in the state before an avalanche with `N_A > 100`.
    pub tip_load_before_large: OverRuns,
    /// Mean tip load in the state before every other step.
    pub tip_load_before_other: OverRuns,
    /// Avalanches with `N_A > 100` behind `tip_load_before_large`.
    pub large_avalanches: usize,
    /// Pearson correlation of the tip load's drop over step `k`, `L(k-1) - L(k)`, with
    /// `N_A(k + lag)`, for the lags of [`LAGS`]: `(lag, correlation, error over runs)`.
    pub drop_correlation: Vec<(i32, f64, f64)>,
    /// Decay rate `beta` of the exponential tail `P(f/<f>) ~ exp(-beta f/<f>)` above
    /// [`FORCE_TAIL_FROM`] (maximum likelihood), disc–disc contacts, `<f>` the mean of the
    /// state's band of depth ([`FORCE_BAND`]).
    pub force_decay: OverRuns,
    /// Share of the contacts at the Coulomb limit, mean over states.
    pub at_coulomb_limit: OverRuns,
    /// The discs' balance.
    pub balance: Balance,
    /// Janssen's profile.
    pub janssen: Option<JanssenResults>,
}

/// The structure of the first and last states of one intruder width.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PackingResults {
    /// Runs measured.
    pub runs: usize,
    /// Whether every run's contacts came from its recorded forces (else from gaps of
    /// `CONTACT_GAP`).
    pub contacts_from_forces: bool,
    /// State 0.
    pub initial: StructureResults,
    /// The last state.
    pub last: StructureResults,
}

fn mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (n, s) = v
        .filter(|x| x.is_finite())
        .fold((0usize, 0.0), |(n, s), x| (n + 1, s + x));
    (n > 0).then(|| s / n as f64)
}

/// The packing results of the runs' structures.
pub fn packing_results(runs: &[&RunStructure], bootstrap: usize) -> Option<PackingResults> {
    if runs.is_empty() {
        return None;
    }
    let n = runs.len();
    let of = |slot: usize, f: fn(&Structure) -> f64| {
        OverRuns::of(n, bootstrap, |drawn| {
            mean(drawn.iter().map(|&i| f(&runs[i].states[slot])))
        })
    };
    let state = |slot| StructureResults {
        packing_fraction: of(slot, |s| s.packing_fraction),
        coordination: of(slot, |s| s.coordination),
        coordination_without_rattlers: of(slot, |s| s.coordination_without_rattlers),
        rattlers: of(slot, |s| s.rattlers),
        fabric_anisotropy: of(slot, |s| s.fabric_anisotropy),
    };
    Some(PackingResults {
        runs: n,
        contacts_from_forces: runs.iter().all(|r| r.from_forces),
        initial: state(0),
        last: state(1),
    })
}

/// The tip load's drops `L(k-1) - L(k)` paired with `N_A(k + lag)`, `k` over the steps.
fn drop_pairs(f: &RunForces, sizes: &[u32], lag: i32) -> Vec<(f64, f64)> {
    let l = &f.tip_load;
    (1..l.len())
        .filter_map(|k| {
            let j = k as i64 + lag as i64;
            // N_A(j) is sizes[j - 1], for steps j = 1..=steps.
            let n = usize::try_from(j - 1).ok().and_then(|j| sizes.get(j))?;
            Some((l[k - 1] - l[k], *n as f64))
        })
        .collect()
}

fn pearson(pairs: &[(f64, f64)]) -> Option<f64> {
    let pairs: Vec<&(f64, f64)> = pairs
        .iter()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    if pairs.len() < 3 {
        return None;
    }
    let n = pairs.len() as f64;
    let (mx, my) = (
        pairs.iter().map(|p| p.0).sum::<f64>() / n,
        pairs.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for p in pairs {
        sxy += (p.0 - mx) * (p.1 - my);
        sxx += (p.0 - mx).powi(2);
        syy += (p.1 - my).powi(2);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// The force results of runs `runs`, each with its avalanche sizes `N_A(1..=steps)`, and the
/// lids' weight per cell width `lid_load`.
pub fn force_results(
    runs: &[(&RunForces, &[u32])],
    lid_load: f64,
    width: f64,
    mu_w: f64,
    bootstrap: usize,
) -> Option<ForceResults> {
    if runs.is_empty() {
        return None;
    }
    let n = runs.len();
    let pooled_mean = |drawn: &[usize], f: &dyn Fn(&RunForces) -> &[f64]| {
        mean(drawn.iter().flat_map(|&i| f(runs[i].0).iter().copied()))
    };
    let intruder_load = OverRuns::of(n, bootstrap, |d| pooled_mean(d, &|f| &f.intruder_load));
    let tip_load = OverRuns::of(n, bootstrap, |d| pooled_mean(d, &|f| &f.tip_load));
    let fluctuation = |r: &RunForces| {
        let m = mean(r.tip_load.iter().copied())?;
        Some(standard_deviation(&r.tip_load)? / m)
    };
    let tip_load_fluctuation = OverRuns::of(n, bootstrap, |d| {
        mean(d.iter().filter_map(|&i| fluctuation(runs[i].0)))
    });
    let before = |large: bool| {
        move |d: &[usize]| {
            mean(d.iter().flat_map(|&i| {
                let (f, sizes) = runs[i];
                sizes
                    .iter()
                    .enumerate()
                    .filter(move |(_, &s)| (s > LARGE_AVALANCHE) == large)
                    .filter_map(move |(k, _)| f.tip_load.get(k).copied())
            }))
        }
    };
    let large_avalanches = runs
        .iter()
        .map(|(_, s)| s.iter().filter(|&&s| s > LARGE_AVALANCHE).count())
        .sum();
    let drop_correlation = LAGS
        .map(|lag| {
            let c = |d: &[usize]| {
                let pairs: Vec<(f64, f64)> = d
                    .iter()
                    .flat_map(|&i| drop_pairs(runs[i].0, runs[i].1, lag))
                    .collect();
                pearson(&pairs)
            };
            let v = OverRuns::of(n, bootstrap, c);
            (lag, v.value, v.error)
        })
        .collect();
    let force_decay = OverRuns::of(n, bootstrap, |d| {
        let (k, s) = d.iter().fold((0u64, 0.0), |(k, s), &i| {
            (k + runs[i].0.tail.0, s + runs[i].0.tail.1)
        });
        (s > 0.0).then(|| k as f64 / s)
    });
    let at_coulomb_limit = OverRuns::of(n, bootstrap, |d| pooled_mean(d, &|f| &f.at_coulomb_limit));
    let mut residuals = LogHistogram::new();
    for (f, _) in runs {
        residuals.merge(&f.residuals);
    }
    let balance = Balance {
        median: residuals.quantile(0.5),
        p99: residuals.quantile(0.99),
        max: residuals.max,
        supports_error: runs
            .iter()
            .map(|(f, _)| f.supports_error)
            .fold(0.0, f64::max),
    };
    let janssen = runs.iter().any(|(f, _)| f.janssen.is_some()).then(|| {
        let fit = |d: &[usize]| {
            let above = mean(d.iter().map(|&i| runs[i].0.tip_depth))?;
            janssen_of(&mean_slices(runs, d), above, width, mu_w)
        };
        let field =
            |g: fn(&JanssenFit) -> f64| OverRuns::of(n, bootstrap, |d| fit(d).map(|f| g(&f)));
        JanssenResults {
            k: field(|f| f.k),
            saturation_length: field(|f| f.saturation_length),
            top_load: field(|f| f.top_load),
            lid_load,
            wall_mu: mu_w,
            k_direct: OverRuns::of(n, bootstrap, |d| {
                mean(d.iter().map(|&i| runs[i].0.k_direct))
            }),
            k_direct_last: OverRuns::of(n, bootstrap, |d| {
                mean(d.iter().map(|&i| runs[i].0.k_direct_last))
            }),
            wall_friction_share: OverRuns::of(n, bootstrap, |d| {
                pooled_mean(d, &|f| &f.wall_friction_share)
            }),
            mobilised_wall_friction: OverRuns::of(n, bootstrap, |d| {
                let lambda = fit(d)?.saturation_length;
                let k = mean(d.iter().map(|&i| runs[i].0.k_direct))?;
                Some(width / (2.0 * k * lambda))
            }),
        }
    });
    Some(ForceResults {
        runs: n,
        intruder_load,
        tip_load,
        tip_load_fluctuation,
        tip_load_before_large: OverRuns::of(n, bootstrap, before(true)),
        tip_load_before_other: OverRuns::of(n, bootstrap, before(false)),
        large_avalanches,
        drop_correlation,
        force_decay,
        at_coulomb_limit,
        balance,
        janssen,
    })
}

/// The slices of state 0 averaged over the runs `drawn` (slice by slice, as deep as the
/// shallowest run's pile).
pub fn mean_slices(runs: &[(&RunForces, &[u32])], drawn: &[usize]) -> Vec<[f64; 4]> {
    let depth = drawn
        .iter()
        .map(|&i| runs[i].0.slices.len())
        .min()
        .unwrap_or(0);
    (0..depth)
        .map(|k| {
            let mut s = [0.0; 4];
            for &i in drawn {
                for (a, b) in s.iter_mut().zip(runs[i].0.slices[k]) {
                    *a += b;
                }
            }
            s.map(|v| v / drawn.len() as f64)
        })
        .collect()
}

/// The pooled density of `f / <f>` over `runs`: `(bin centre, density)` of the bins with
/// contacts.
pub fn force_pdf(runs: &[&RunForces]) -> Vec<(f64, f64)> {
    let bins = (FORCE_MAX / FORCE_BIN) as usize;
    let mut counts = vec![0u64; bins];
    for r in runs {
        for (a, b) in counts.iter_mut().zip(&r.force_counts) {
            *a += b;
        }
    }
    let total: u64 = counts.iter().sum();
    counts
        .iter()
        .enumerate()
        .filter(|(_, &c)| c > 0)
        .map(|(k, &c)| {
            (
                (k as f64 + 0.5) * FORCE_BIN,
                c as f64 / (total as f64 * FORCE_BIN),
            )
        })
        .collect()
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

    #[test]
    fn a_load_that_drops_at_each_avalanche_correlates_with_it() {
        let sizes: Vec<u32> = (1..=40).map(|k| if k % 5 == 0 { 500 } else { 3 }).collect();
        // The load builds by 1 a step and falls to 0 at every large avalanche.
        let mut load = vec![0.0];
        for &s in &sizes {
            let last = *load.last().unwrap();
            load.push(if s > 100 { 0.0 } else { last + 1.0 });
        }
        let f = RunForces {
            intruder_load: load.clone(),
            tip_load: load,
            at_coulomb_limit: vec![0.0; 41],
            wall_friction_share: vec![0.0; 41],
            supports_error: 0.0,
            network_states: 0,
            residuals: LogHistogram::new(),
            force_counts: vec![],
            tail: (0, 0.0),
            stress: empty_stress_maps(),
            slices: vec![],
            tip_depth: f64::NAN,
            janssen: None,
            k_direct: f64::NAN,
            k_direct_last: f64::NAN,
        };
        let r = force_results(&[(&f, &sizes[..]), (&f, &sizes[..])], 0.0, 1.0, 0.1, 20).unwrap();
        let at = |lag: i32| r.drop_correlation.iter().find(|c| c.0 == lag).unwrap().1;
        assert!(at(0) > 0.99, "{:?}", r.drop_correlation);
        assert!(at(1).abs() < 0.5, "{:?}", r.drop_correlation);
        assert_eq!(r.large_avalanches, 16);
        // Before a large avalanche the load has built for four steps.
        assert_eq!(r.tip_load_before_large.value, 4.0);
    }
}
