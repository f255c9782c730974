//! How hard a scene loads its grain contacts, against what the engine's soft contacts can
//! hold at the scene's solver settings (docs/decisions.md: heavy confining weights).

use super::scene::{Scene, GRAVITY};

/// The largest contact forces at rest exceed the mean force by this factor: in 2D
/// frictional packings the distribution of contact forces falls off exponentially above its
/// mean, and the strongest force chains at the floor carry 4 to 6 times the mean load.
pub const STRONG_CHAIN_FACTOR: f64 = 4.0;

/// Bottom overlap above which `check` warns that the contacts are too soft for the load, `d_g`.
pub const SOFT_CONTACT_OVERLAP: f64 = 0.02;

/// How hard the scene loads its grain contacts, against what the engine's soft contacts can
/// hold. Forces are in weights of one small disc.
///
/// The engine's contacts are damped springs (natural frequency `f`, damping ratio `z`,
/// solved on `iterations` sub-substeps of `h = dt / iterations`). At rest a contact of
/// projected mass `m` holds the force `F = m * b / (c * h)`, where `b` is the velocity at
/// which the overlap is pushed out, `erp / h` times the overlap, and `c` the contact's
/// compliance coefficient (rapier's `cfm_coeff`). That bias `b` is capped by
/// `solver.max_corrective_velocity`, so no contact can hold more than
/// `m * max_corrective_velocity / (c * h)`: a contact loaded beyond it yields, its discs
/// creep into each other step after step, and a heavily loaded pile is crushed (seen with
/// 100 times the default lid weight: discs passed through each other).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLoad {
    /// Mean normal force on a grain contact at the floor: the weight of the discs and lids
    /// above one grain's share of the floor, carried by two contacts at 30 degrees.
    pub bottom_contact_load: f64,
    /// Largest force a contact between two small discs can hold at rest.
    pub contact_hold_limit: f64,
    /// Overlap of a mean contact at the floor at rest, `d_g` (the springs' compliance).
    pub bottom_overlap: f64,
    /// The smallest `solver.max_corrective_velocity` whose hold limit covers the strongest
    /// force chains, [`STRONG_CHAIN_FACTOR`] times the mean bottom load, `d_g`/s.
    pub min_max_corrective_velocity: f64,
}

/// The error-reduction parameter and the compliance coefficient of a contact spring of
/// natural frequency `frequency` (Hz) and damping ratio `damping`, solved on sub-substeps of
/// `h` seconds: rapier's `SpringCoefficients::erp` and `cfm_coeff`, written out so that
/// validating a scene needs no engine (`sim::world`'s tests check them against rapier's).
pub fn spring_coefficients(h: f64, frequency: f64, damping: f64) -> (f64, f64) {
    let omega = 2.0 * std::f64::consts::PI * frequency;
    let erp = h * omega / (h * omega + 2.0 * damping);
    let inv_erp_minus_one = 1.0 / erp - 1.0;
    let cfm_coeff = inv_erp_minus_one * inv_erp_minus_one
        / ((1.0 + inv_erp_minus_one) * 4.0 * damping * damping);
    (erp, cfm_coeff)
}

impl ContactLoad {
    /// The contact load of a scene, from its discs, lids and solver settings.
    pub fn of(scene: &Scene) -> ContactLoad {
        let s = &scene.solver;
        let d = &scene.discs;
        let h = s.dt / s.iterations as f64;
        let (erp, cfm_coeff) = spring_coefficients(h, s.contact_frequency, s.contact_damping);
        let g = GRAVITY;
        // Projected mass of a contact between two equal discs: half a disc's mass.
        let hold_per_bias = 0.5 / (cfm_coeff * h * g);
        let contact_hold_limit = hold_per_bias * s.max_corrective_velocity;
        let overlap_per_load = 1.0 / (hold_per_bias * erp / h);
        let r = scene.resolve();
        let small_area = std::f64::consts::FRAC_PI_4 * d.small_diameter * d.small_diameter;
        let lid_weight = if scene.lids.count > 0 {
            scene.lids.weight
        } else {
            0.0
        };
        let weight_per_width = r.disc_area / small_area * (1.0 + lid_weight) / scene.cell.width;
        let n = (r.small_discs + r.large_discs).max(1) as f64;
        let mean_diameter =
            (r.small_discs as f64 * d.small_diameter + r.large_discs as f64 * d.large_diameter) / n;
        let bottom_contact_load =
            weight_per_width * mean_diameter / (2.0 * (std::f64::consts::PI / 6.0).cos());
        ContactLoad {
            bottom_contact_load,
            contact_hold_limit,
            bottom_overlap: bottom_contact_load * overlap_per_load,
            min_max_corrective_velocity: STRONG_CHAIN_FACTOR * bottom_contact_load / hold_per_bias,
        }
    }
}
