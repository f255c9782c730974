//! Numerical stability on the hard cases of a granular simulation, on small scenes: heavy
//! lids, the narrowest intruder, a time step near the stability limit, a disc pinched as the
//! tip passes the floor, a long run, and determinism under load. Each test asserts the
//! invariant it names; none reads the clock.

use crate::common;

use common::{run_scene, small};
use intruder::analysis::arches::arch::{detect_arch, ArchParams};
use intruder::input::contact_load::{ContactLoad, SOFT_CONTACT_OVERLAP};
use intruder::input::scene::Scene;
use intruder::output::run_folder::files;
use intruder::sim::contacts::{overlaps, Boundaries};
use intruder::sim::packing;
use intruder::sim::world::{CellGeometry, World};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// A disc may press into a boundary by this much at rest, `d_g`, before it counts as pushed
/// through it: far above the overlaps of a sound contact (hundredths of a grain), far below
/// a disc that has crossed a wall (at least its radius, 0.5).
const THROUGH: f32 = 0.1;

/// What the world looked like at one rest state.
struct State {
    positions: Vec<[f32; 2]>,
    tip_y: f64,
    lid_bottoms: Vec<f32>,
    bounds: Boundaries,
    settled: bool,
    kinetic_energy: f64,
    max_speed: f64,
}

/// Builds the packing of `scene` and withdraws the intruder step by step, driving the world
/// directly so that every rest state can be inspected: state 0 and one per step.
fn withdraw(scene: &Scene) -> (Vec<f32>, Vec<State>) {
    let packing = packing::build(scene, |_, _| {});
    let mut world = packing.world;
    let state = |w: &World, settled: bool| {
        let bounds = w.boundaries(scene);
        State {
            positions: w.disc_positions(),
            tip_y: w.tip_y(),
            lid_bottoms: bounds.lids.iter().map(|b| b[2]).collect(),
            bounds,
            settled,
            kinetic_energy: w.kinetic_energy(),
            max_speed: w.max_speed(),
        }
    };
    let mut states = vec![state(&world, packing.settling.settled)];
    for step in 1..=scene.intruder.steps {
        world.move_tip_to(-(step as f64) * scene.intruder.step);
        let s = world.settle(scene.solver.max_substeps, |_, _| {});
        states.push(state(&world, s.settled));
    }
    (packing.radii, states)
}

/// Every disc of `s` inside the cell (`common::assert_inside`, to [`THROUGH`]).
fn assert_contained(radii: &[f32], s: &State, label: &str) {
    common::assert_inside(&s.positions, radii, &s.bounds, THROUGH, label);
}

/// Heavy lids (100 times the default weight, 25 times the weight of the pile): the pile
/// holds (every step rests, the lids stay up), overlaps stay bounded, and no disc is pushed
/// through a wall, the floor, the intruder or a lid. Such a load needs the settings that
/// `check` asks for: a `max_corrective_velocity` that lets the contacts hold the force chains
/// (validation refuses less), and stiffer contacts at a smaller time step so that the
/// overlaps stay hundredths of a grain (2000/4000 Hz at 0.5 ms; at the default 1000 Hz the
/// pile holds with overlaps up to 0.17 d_g).
#[test]
fn heavy_lids_the_pile_holds() {
    let mut scene = small();
    scene.lids.weight *= 100.0;
    scene.intruder.steps = 12;
    let refused = scene.validate().unwrap_err();
    assert_eq!(refused.field, "solver.max_corrective_velocity", "{refused}");
    scene.solver.dt = 0.0005;
    scene.solver.contact_frequency = 2000.0;
    scene.solver.static_contact_frequency = 4000.0;
    let load = ContactLoad::of(&scene);
    scene.solver.max_corrective_velocity = 2.0 * load.min_max_corrective_velocity;
    scene.validate().unwrap();
    assert!(
        ContactLoad::of(&scene).bottom_overlap < SOFT_CONTACT_OVERLAP,
        "{load:?}"
    );
    let (radii, states) = withdraw(&scene);
    let floor = -scene.intruder.tip_height as f32;
    let h0 = states[0]
        .lid_bottoms
        .iter()
        .copied()
        .fold(f32::MAX, f32::min)
        - floor;
    // The pile compacts under the load, but by a few per cent, not by crushing.
    let expected = scene.resolve().expected_pile_height as f32;
    assert!(
        h0 > 0.85 * expected,
        "the packing is {h0} d_g high under the lids (expected about {expected})"
    );
    for (k, s) in states.iter().enumerate() {
        let label = format!("heavy lids, state {k}");
        assert!(s.settled, "{label}: no rest");
        assert_contained(&radii, s, &label);
        let o = overlaps(&s.positions, &radii, &s.bounds);
        assert!(o.max < 0.08, "{label}: largest overlap {}", o.max);
        assert!(o.mean < 0.02, "{label}: mean overlap {}", o.mean);
        for &b in &s.lid_bottoms {
            assert!(
                b - floor > 0.95 * h0,
                "{label}: a lid sank to {} d_g above the floor (packing {h0})",
                b - floor
            );
        }
    }
}

/// The limit that validation enforces is the real one: with heavy lids and a
/// `max_corrective_velocity` far below it (a third of the minimum), the contacts cannot hold
/// the load and the pile is crushed, discs passing into each other. This is what validation
/// protects a user from; the test drives the world directly, past validation.
#[test]
fn heavy_lids_below_the_hold_limit_crush_the_pile() {
    let mut scene = small();
    scene.lids.weight *= 100.0;
    scene.intruder.steps = 0;
    let load = ContactLoad::of(&scene);
    scene.solver.max_corrective_velocity = load.min_max_corrective_velocity / 3.0;
    assert!(scene.validate().is_err());
    let (radii, states) = withdraw(&scene);
    let o = overlaps(&states[0].positions, &radii, &states[0].bounds);
    assert!(
        o.max > 0.5,
        "below the hold limit the pile held: largest overlap {} ({load:?})",
        o.max
    );
}

/// The narrowest intruder (D = 2.5): arches form above the tip (and break again), and every
/// step still reaches rest within its bound.
#[test]
fn narrow_intruder_arches_form_and_every_step_rests() {
    let mut scene = small();
    scene.intruder.width = 2.5;
    scene.intruder.steps = 40;
    scene.validate().unwrap();
    let (radii, states) = withdraw(&scene);
    let params = ArchParams::default();
    let arches: Vec<bool> = states
        .iter()
        .map(|s| detect_arch(&s.positions, &radii, 2.5, s.tip_y, &params).is_some())
        .collect();
    for (k, s) in states.iter().enumerate() {
        assert!(s.settled, "D = 2.5, state {k}: no rest within the bound");
        assert_contained(&radii, s, &format!("D = 2.5, state {k}"));
    }
    let formed = arches.iter().filter(|&&a| a).count();
    assert!(formed > 0, "no arch in {} states", states.len());
    let collapsed = arches.windows(2).any(|w| w[0] && !w[1]);
    assert!(collapsed, "arches never broke: {arches:?}");
}

/// A time step at the stability limit (`Solver::max_dt`, the largest `check` accepts: 0.375
/// ms at the default 4000 / 8000 Hz; at 1.33 times it, as at 2 ms with 1000 / 2000 Hz, no step
/// of the small scene ever comes to rest): the run stays physical — every step rests,
/// positions stay finite and inside the cell, the energy stays bounded, overlaps small.
/// (Above the limit `check` refuses the time step: `tests/bad_scenes/dt_above_limit.ron`.)
#[test]
fn time_step_near_the_limit_stays_physical() {
    let mut scene = small();
    scene.solver.dt = scene.solver.max_dt();
    scene.intruder.steps = 12;
    scene.validate().unwrap();
    let (radii, states) = withdraw(&scene);
    let ke0 = states[0].kinetic_energy;
    for (k, s) in states.iter().enumerate() {
        let label = format!("dt at the stability limit, state {k}");
        assert!(s.settled, "{label}: no rest");
        assert_contained(&radii, s, &label);
        assert!(s.kinetic_energy.is_finite() && s.kinetic_energy <= ke0.max(1e-9));
        let o = overlaps(&s.positions, &radii, &s.bounds);
        assert!(o.max < 0.05, "{label}: largest overlap {}", o.max);
    }
}

/// A disc pinched between the intruder and the slot's edge as the tip passes the floor: the
/// tip starts 2 d_g above the floor and goes 1 d_g below it. No disc tunnels into the
/// floor or the intruder, nothing explodes (every step rests, positions stay finite).
#[test]
fn pinched_at_the_slot_no_tunnelling() {
    let mut scene = small();
    scene.intruder.tip_height = 2.0;
    scene.intruder.steps = 48;
    scene.discs.count = 420;
    // steps * step passes the floor: `validate` refuses this on purpose, so it is not called.
    let (radii, states) = withdraw(&scene);
    assert!(states.last().unwrap().tip_y < -scene.intruder.tip_height);
    for (k, s) in states.iter().enumerate() {
        let label = format!("pinch, state {k} (tip at {})", s.tip_y);
        assert!(s.settled, "{label}: no rest");
        assert_contained(&radii, s, &label);
        assert!(s.max_speed < 1.0, "{label}: speed {}", s.max_speed);
    }
    // Discs did follow the tip into the slot: the test exercised the pinch.
    let floor = -scene.intruder.tip_height as f32;
    let last = states.last().unwrap();
    assert!(
        last.positions
            .iter()
            .zip(&radii)
            .any(|(p, &r)| p[1] - r < floor),
        "no disc entered the slot"
    );
}

/// A long run: the kinetic energy returns to rest after every step, the disc area inside
/// the cell does not drift, and no recorded state holds a NaN.
#[test]
fn long_run_returns_to_rest_without_drift() {
    let mut scene = small();
    scene.intruder.steps = 96;
    scene.intruder.step = 1.0 / 16.0;
    scene.validate().unwrap();
    let (radii, states) = withdraw(&scene);
    let cell = CellGeometry::of(&scene);
    let area_inside = |s: &State| -> f64 {
        s.positions
            .iter()
            .zip(&radii)
            .filter(|(p, _)| {
                let (x, y) = (p[0] as f64, p[1] as f64);
                x.abs() < cell.half_width && y > cell.floor_y && y < cell.top_y
            })
            .map(|(_, &r)| std::f64::consts::PI * (r as f64).powi(2))
            .sum()
    };
    let a0 = area_inside(&states[0]);
    let total: f64 = radii
        .iter()
        .map(|&r| std::f64::consts::PI * (r as f64).powi(2))
        .sum();
    assert!((a0 - total).abs() < 1e-9, "state 0: {a0} of {total} inside");
    for (k, s) in states.iter().enumerate() {
        let label = format!("long run, state {k}");
        assert!(s.settled, "{label}: no rest");
        assert_eq!(s.kinetic_energy, 0.0, "{label}: not at rest");
        assert!(
            s.positions.iter().flatten().all(|v| v.is_finite()),
            "{label}: NaN"
        );
        assert!(
            s.lid_bottoms.iter().all(|v| v.is_finite()),
            "{label}: NaN lid"
        );
        assert!(
            (area_inside(s) - a0).abs() < 1e-9,
            "{label}: disc area inside the cell drifted from {a0} to {}",
            area_inside(s)
        );
        assert_contained(&radii, s, &label);
    }
}

/// An accepted rest is as still as the scene asks: on the last substep before the sleep
/// rule stopped the pile no disc or lid was faster than `solver.sleep_velocity` (the
/// engine's own threshold is half the speed it lets through, which the world corrects).
#[test]
fn accepted_rest_is_slower_than_the_sleep_velocity() {
    let mut scene = small();
    scene.intruder.steps = 12;
    // At 1 d_g/s the engine's own reading of the threshold (up to twice it) lets this pile
    // through at 1.16 d_g/s; the corrected one stops it below 0.7.
    scene.solver.sleep_velocity = 1.0;
    let packing = packing::build(&scene, |_, _| {});
    let v = scene.solver.sleep_velocity;
    assert!(packing.settling.settled);
    assert!(
        packing.settling.rest_speed < v,
        "packing accepted at {} d_g/s, sleep velocity {v}",
        packing.settling.rest_speed
    );
    let mut world = packing.world;
    let mut fastest: f64 = 0.0;
    for step in 1..=scene.intruder.steps {
        world.move_tip_to(-(step as f64) * scene.intruder.step);
        let s = world.settle(scene.solver.max_substeps, |_, _| {});
        assert!(s.settled, "step {step}: no rest");
        assert!(
            s.rest_speed < v,
            "step {step}: accepted at {} d_g/s, sleep velocity {v}",
            s.rest_speed
        );
        fastest = fastest.max(s.rest_speed);
    }
    // The rule is not vacuous: the pile is still moving when it is stopped.
    assert!(fastest > 0.1 * v, "fastest accepted speed {fastest}");
}

/// The rest speed that `settle` reports, which it scans only on the substeps after which the
/// pile could fall asleep, is the largest speed of the last substep before rest, exactly as a
/// scan of every substep finds it; also for the packing's lids and on a narrow intruder,
/// where parts of the pile fall asleep on their own.
#[test]
fn rest_speed_is_that_of_the_last_substep_before_rest() {
    for width in [4.0, 2.5] {
        let mut scene = small();
        scene.intruder.width = width;
        scene.intruder.steps = 10;
        let mut world = packing::build(&scene, |_, _| {}).world;
        let mut watched = World::restore(&world.save()).unwrap();
        for step in 1..=scene.intruder.steps {
            let tip_y = -(step as f64) * scene.intruder.step;
            world.move_tip_to(tip_y);
            let s = world.settle(scene.solver.max_substeps, |_, _| {});
            assert!(s.settled, "D = {width}, step {step}: no rest");
            watched.move_tip_to(tip_y);
            let mut substeps = 0;
            let mut before_rest = 0.0;
            loop {
                watched.substep();
                substeps += 1;
                if !watched.any_awake() {
                    break;
                }
                before_rest = watched.max_speed();
            }
            assert_eq!(substeps, s.substeps, "D = {width}, step {step}");
            assert!(before_rest > 0.0, "D = {width}, step {step}: nothing moved");
            assert_eq!(s.rest_speed, before_rest, "D = {width}, step {step}");
        }
    }
}

/// Two runs of one scene and seed give identical bytes, also when another thread loads the
/// CPU during the second run (the wall times of steps.csv excepted, which are measurements).
#[test]
fn determinism_under_load() {
    let mut scene = small();
    scene.intruder.steps = 8;
    let dir = tempfile::tempdir().unwrap();
    let go = |name: &str| {
        let d = dir.path().join(name);
        run_scene(&scene, &d);
        d
    };
    let a = go("a");
    let stop = Arc::new(AtomicBool::new(false));
    let busy = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let mut x = 1u64;
            let mut v = vec![0u64; 1 << 16];
            while !stop.load(Ordering::Relaxed) {
                for (i, e) in v.iter_mut().enumerate() {
                    x = x.wrapping_mul(6364136223846793005).wrapping_add(i as u64);
                    *e ^= x;
                }
            }
            v[0]
        })
    };
    let b = go("b");
    stop.store(true, Ordering::Relaxed);
    busy.join().unwrap();
    for f in [files::POSITIONS, files::RADII, files::LIDS] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f} differs"
        );
    }
    let without_wall_time = |d: &Path| -> Vec<String> {
        let text = std::fs::read_to_string(d.join(files::STEPS)).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = header.iter().position(|h| *h == "wall_time").unwrap();
        std::iter::once(header.join(","))
            .chain(lines.map(|l| {
                l.split(',')
                    .enumerate()
                    .filter(|(i, _)| *i != col)
                    .map(|(_, v)| v)
                    .collect::<Vec<_>>()
                    .join(",")
            }))
            .collect()
    };
    assert_eq!(without_wall_time(&a), without_wall_time(&b));
}

/// Every rung of the stiffness axis comes to rest on the small scene: at fixed frequency ×
/// time step every rung integrates its contacts as stably as the scene's, every step rests
/// within its (scaled) bound, and nothing is pushed through a boundary. The mean overlap
/// shrinks with every doubling (a spring's overlap under a load goes as 1 / frequency²)
/// until the engine's floor of about 1e-4 `d_g`, which it does not go below: measured
/// 1.7e-3, 4.8e-4, 1.7e-4, 1.0e-4 `d_g` at 1000, 2000, 4000 (the default) and 8000 Hz, and
/// 0.9e-4 and 1.0e-4 at 16000 and 32000 Hz. The largest overlap, set by a few contacts,
/// stays below a hundredth of a grain.
#[test]
fn every_rung_of_the_stiffness_axis_comes_to_rest() {
    use intruder::studies::accuracy::{stiffer, STIFFNESS_FACTORS};
    let mut base = small();
    base.intruder.steps = 8;
    let mut largest = Vec::new();
    let mut factors: Vec<f64> = std::iter::once(1.0).chain(STIFFNESS_FACTORS).collect();
    factors.sort_by(f64::total_cmp);
    for factor in factors {
        let mut scene = base.clone();
        scene.solver = stiffer(&base.solver, factor);
        scene.validate().unwrap();
        let (radii, states) = withdraw(&scene);
        let (mut max, mut mean) = (0.0f32, 0.0f32);
        for (k, s) in states.iter().enumerate() {
            let label = format!("contacts {factor} x stiffer, state {k}");
            assert!(s.settled, "{label}: no rest");
            assert_contained(&radii, s, &label);
            let o = overlaps(&s.positions, &radii, &s.bounds);
            max = max.max(o.max);
            mean += o.mean / states.len() as f32;
        }
        largest.push((factor, max, mean));
    }
    const ENGINE_FLOOR: f32 = 2e-4;
    for pair in largest.windows(2) {
        let ((f0, _, m0), (f1, _, m1)) = (pair[0], pair[1]);
        assert!(
            m1 < m0 / 1.3 || m1.max(m0) < ENGINE_FLOOR,
            "mean overlap {m1} d_g at {f1} x against {m0} d_g at {f0} x: {largest:?}"
        );
    }
    assert!(
        largest.iter().all(|&(_, max, _)| max < 0.01),
        "largest overlaps {largest:?}"
    );
}

/// Mean overlap of the small scene's packing with the floor and with the intruder, `d_g`,
/// under a given static contact frequency: (floor, intruder).
fn boundary_overlaps(static_contact_frequency: f64) -> (f32, f32) {
    let mut scene = small();
    scene.solver.static_contact_frequency = static_contact_frequency;
    let packing = packing::build(&scene, |_, _| {});
    assert!(
        packing.settling.settled,
        "{static_contact_frequency} Hz: no rest"
    );
    let bounds = packing.world.boundaries(&scene);
    let mean = |o: Vec<f32>| {
        assert!(
            o.len() >= 5,
            "{static_contact_frequency} Hz: {} contacts",
            o.len()
        );
        o.iter().sum::<f32>() / o.len() as f32
    };
    let discs: Vec<([f32; 2], f32)> = packing
        .world
        .disc_positions()
        .into_iter()
        .zip(packing.radii.iter().copied())
        .collect();
    let floor = discs
        .iter()
        .filter(|(p, _)| p[0].abs() > bounds.intruder_width / 2.0)
        .map(|(p, r)| r - (p[1] - bounds.floor_y))
        .filter(|&o| o > 0.0)
        .collect();
    let intruder = discs
        .iter()
        .map(|(p, r)| r - bounds.intruder_distance(*p))
        .filter(|&o| o > 0.0)
        .collect();
    (mean(floor), mean(intruder))
}

/// Which contacts `solver.static_contact_frequency` sets: those with the walls and the floor,
/// the fixed bodies. The engine solves the kinematic intruder as a body of its own, so its
/// contacts take `solver.contact_frequency`, like those between discs. A static frequency
/// four times lower deepens the floor's overlaps some sixteen times (the stiffness goes as
/// the frequency squared) and leaves the intruder's where they were.
#[test]
fn the_static_frequency_sets_the_floor_and_not_the_intruder() {
    let (floor_stiff, intruder_stiff) = boundary_overlaps(8000.0);
    let (floor_soft, intruder_soft) = boundary_overlaps(2000.0);
    let floor_ratio = floor_soft / floor_stiff;
    let intruder_ratio = intruder_soft / intruder_stiff;
    assert!(
        floor_ratio > 6.0,
        "floor overlaps {floor_stiff} at 8000 Hz, {floor_soft} at 2000 Hz"
    );
    assert!(
        (0.67..1.5).contains(&intruder_ratio),
        "intruder overlaps {intruder_stiff} at 8000 Hz, {intruder_soft} at 2000 Hz"
    );
}
