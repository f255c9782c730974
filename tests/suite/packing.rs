//! The protocols of preparation on the small scene: each ends at rest inside the cell, under
//! the full gravity, with the lids pushed by nothing but their weight and the material's
//! friction on every contact; each is the same from the same seed, bit for bit; and a frictionless deposit
//! makes the denser, better connected packing that the field makes it for.

use crate::common;

use common::small;
use intruder::analysis::forces::loads::{
    coulomb_ratio, disc_weight, friction_between, loads, AT_LIMIT,
};
use intruder::analysis::packing::state::Structure;
use intruder::input::scene::{Protocol, Scene};
use intruder::sim::packing::bulk_structure_of;
use intruder::sim::packing_cache::state0;
use intruder::sim::run_state::{Progress, RunOptions};
use intruder::sim::world::World;

/// Largest relative difference allowed between the pile's weight and what the supports
/// carry, and between a lid's weight and what holds it up: the bounds of `tests/suite/forces.rs`
/// (the inertia the rule of rest leaves). A lid still pushed, or a gravity left below `g`,
/// is off by its whole weight.
const SUPPORTS: f64 = 0.2;
/// See [`SUPPORTS`].
const LIDS: f64 = 0.3;

/// What state 0 of a protocol is: the world, the radii, the bulk's structure.
struct Made {
    world: World,
    radii: Vec<f32>,
    bulk: Structure,
    settled: bool,
}

fn scene_of(protocol: Protocol) -> Scene {
    let mut s = small();
    s.packing.protocol = protocol;
    s
}

fn make(scene: &Scene) -> Made {
    let options = RunOptions {
        packing_cache: None,
        progress: Progress::Quiet,
        ..RunOptions::new(std::env::temp_dir().join("unused"))
    };
    let (world, radii, record) = state0(scene, &options).unwrap();
    let bulk = bulk_structure_of(scene, &world, &radii);
    Made {
        world,
        radii,
        bulk,
        settled: record.settled,
    }
}

#[test]
fn every_protocol_ends_at_rest_under_gravity_with_the_materials_friction() {
    for protocol in [Protocol::Rain, Protocol::Deposit, Protocol::Tilt] {
        let scene = scene_of(protocol);
        let made = make(&scene);
        assert!(
            made.settled,
            "{protocol:?}: the packing did not come to rest"
        );
        let network = made.world.contacts(World::weight_unit(&scene));
        let m = &scene.material;
        let mu = |a, b| friction_between(a, b, m.friction, m.wall_friction);
        let lids = made.world.lid_boxes().len();
        let l = loads(0, &network, lids, -scene.intruder.width / 2.0, mu);
        let discs: f64 = made
            .radii
            .iter()
            .map(|&r| disc_weight(r, scene.discs.small_diameter))
            .sum();
        let lid_weight = scene.lids.weight * discs / lids as f64;
        let weight = discs + lid_weight * lids as f64;
        let carried = l.floor[0] + l.left_wall[1] + l.right_wall[1] - l.intruder[1];
        assert!(
            ((carried - weight) / weight).abs() < SUPPORTS,
            "{protocol:?}: the supports carry {carried} m_g g of a pile of {weight}"
        );
        for (k, &held) in l.lids.iter().enumerate() {
            assert!(
                ((held - lid_weight) / lid_weight).abs() < LIDS,
                "{protocol:?}: lid {k} is held up by {held} m_g g, it weighs {lid_weight}"
            );
        }
        inside_the_cell(&scene, &made, protocol);
        let worst = network
            .iter()
            .map(|c| coulomb_ratio(c, mu))
            .fold(0.0, f64::max);
        assert!(
            worst <= 1.0 + 1e-4,
            "{protocol:?}: a contact holds {worst} times the material's Coulomb bound"
        );
        if protocol == Protocol::Tilt {
            // The tilt loads the pile with the material's friction on: some contacts reach
            // its bound, which a friction left at 0 could never show.
            let at_limit = network
                .iter()
                .filter(|c| c.normal_force > 0.0 && coulomb_ratio(c, mu) > AT_LIMIT)
                .count();
            assert!(
                at_limit > 0,
                "Tilt: no contact at the material's Coulomb bound"
            );
        }
    }
}

/// Every disc of state 0 lies in the cell: between the side walls, on or above the floor,
/// under the lids and outside the intruder, within the contacts' overlap (0.05 `d_g`).
fn inside_the_cell(scene: &Scene, made: &Made, protocol: Protocol) {
    let bounds = made.world.boundaries(scene);
    let label = format!("{protocol:?}, state 0");
    common::assert_inside(
        &made.world.disc_positions(),
        &made.radii,
        &bounds,
        0.05,
        &label,
    );
}

#[test]
fn every_protocol_is_the_same_from_the_same_seed() {
    for protocol in [Protocol::Deposit, Protocol::Tilt] {
        let scene = scene_of(protocol);
        let a = make(&scene).world.save();
        let b = make(&scene).world.save();
        assert!(a == b, "{protocol:?}: two packings of one seed differ");
    }
}

/// A frictionless deposit reaches the isostatic coordination of frictionless discs, `Z = 4`
/// without rattlers (contacts found a little below it), and packs denser than a rain with
/// friction, whose `Z` lies between the frictional isostatic 3 and 4.
#[test]
fn a_frictionless_deposit_packs_denser_and_better_connected_than_rain() {
    let rain = make(&scene_of(Protocol::Rain)).bulk;
    let deposit = make(&scene_of(Protocol::Deposit)).bulk;
    eprintln!(
        "bulk of state 0: Rain phi {:.4} Z {:.3}; Deposit phi {:.4} Z {:.3}",
        rain.packing_fraction,
        rain.coordination_without_rattlers,
        deposit.packing_fraction,
        deposit.coordination_without_rattlers
    );
    assert!(
        (3.85..=4.05).contains(&deposit.coordination_without_rattlers),
        "Deposit: Z without rattlers {}",
        deposit.coordination_without_rattlers
    );
    assert!(
        deposit.coordination_without_rattlers > rain.coordination_without_rattlers + 0.15,
        "Z: Deposit {} against Rain {}",
        deposit.coordination_without_rattlers,
        rain.coordination_without_rattlers
    );
    assert!(
        deposit.packing_fraction > rain.packing_fraction,
        "phi: Deposit {} against Rain {}",
        deposit.packing_fraction,
        rain.packing_fraction
    );
}

/// Heavy lids (100 times the default weight, with the settings `heavy_lids_the_pile_holds`
/// of `tests/suite/stability.rs` gives them) come down on the loose deposit of the flat cell at the
/// press speed and keep every disc in it; falling freely (`press_speed: inf`) they shoot
/// discs past a lid's edge and out over the walls, where no gravity brings them back.
#[test]
fn heavy_lids_press_the_flat_cell_without_losing_a_disc() {
    use intruder::sim::packing::discs_outside_the_cell;
    let mut scene = scene_of(Protocol::Tilt);
    scene.lids.weight *= 100.0;
    scene.solver.dt = 0.0005;
    scene.solver.contact_frequency = 2000.0;
    scene.solver.static_contact_frequency = 4000.0;
    let load = intruder::input::contact_load::ContactLoad::of(&scene);
    scene.solver.max_corrective_velocity = 2.0 * load.min_max_corrective_velocity;
    scene.validate().unwrap();
    let made = make(&scene);
    assert!(made.settled, "heavy lids: the packing did not come to rest");
    inside_the_cell(&scene, &made, Protocol::Tilt);

    scene.packing.press_speed = f64::INFINITY;
    // Enough for the escape, which comes within 2000 substeps; such a packing never rests.
    scene.solver.packing_max_substeps = 4000;
    scene.validate().unwrap();
    let made = make(&scene);
    let lost = discs_outside_the_cell(&scene, &made.world.disc_positions());
    assert!(
        !made.settled && !lost.is_empty(),
        "free-falling heavy lids: settled {}, {} discs outside the cell",
        made.settled,
        lost.len()
    );
}

/// A run whose packing lost discs says so, naming the first: the heavy lids falling freely
/// (as above), with one step.
#[test]
fn a_run_whose_packing_lost_discs_names_them() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("heavy-free-fall.ron");
    std::fs::write(
        &scene,
        r#"Scene(
    name: "heavy-free-fall",
    discs: (count: 500),
    cell: (width: 30.0, height: 30.0),
    intruder: (width: 5.0, tip_height: 8.0, steps: 1),
    lids: (count: 2, weight: 25.0),
    packing: (protocol: Tilt, press_speed: inf),
    solver: (dt: 0.0005, contact_frequency: 2000.0, static_contact_frequency: 4000.0,
             max_corrective_velocity: 297.24435042319044, max_substeps: 2000,
             packing_max_substeps: 4000),
)"#,
    )
    .unwrap();
    let out = dir.path().join("runs");
    let (ok, _, stderr) = common::intruder_said(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--no-figures",
        "--no-packing-cache",
    ]);
    assert!(!ok, "{stderr}");
    assert!(
        stderr.contains("(and the packing) did not reach rest")
            && stderr.contains("discs of state 0 have left the cell, the first of them disc"),
        "{stderr}"
    );
}
