//! The recorded forces against the physics, on the small scene: at rest every disc's
//! contacts balance its weight, the supports carry the weight of the discs and lids, the
//! lids are held up by their own weight's worth, and no contact breaks Coulomb's law. And
//! the force files as a user meets them: `--contacts ends|none`, recording that leaves the
//! run unchanged, folders without force files, damaged force files.

mod common;

use common::{small, small_run};
use intruder::analysis::forces::{
    balance_residuals, coulomb_ratio, disc_weight, friction_between, loads, net_forces, quantile,
    AT_LIMIT,
};
use intruder::output::contacts::{files as force_files, ContactsKept};
use intruder::output::run_folder::{files, RecordedRun};
use intruder::sim::withdrawal::{run, RunOptions};
use std::path::Path;

/// Bounds on a disc's balance residual `|sum of contact forces + weight|`, as a share of its
/// weight, over every disc of every rest state. The rule of rest is a rule on speeds: a body
/// rests once every point of it has stayed slower than `solver.sleep_velocity` (2 `d_g`/s)
/// for `solver.sleep_time`, so in the last step its speed may still change by up to twice
/// that, which takes a force of up to `2 v_sleep / (g dt)` = 6.5 weights at the defaults:
/// the residual is that inertia, and its rigorous bound is this. The small run measures a
/// median of 6e-3, a 99th percentile of 0.10 and a maximum of 0.63 (docs/decisions.md); the
/// bounds below leave a factor of about 3 to those. A force off by the solver's substep
/// count (4), a sign or a dropped contact shows as residuals of order 1 at the median.
const BALANCE_MEDIAN: f64 = 0.02;
/// See [`BALANCE_MEDIAN`].
const BALANCE_P99: f64 = 0.3;

/// Largest relative difference allowed between the weight of the pile and what the supports
/// carry: measured at most 0.089 over the 49 states of the small run (docs/decisions.md),
/// the pile's change of momentum over the last step that the rule of rest leaves (see
/// [`BALANCE_MEDIAN`] and `a_stricter_rest_balances_better`).
const SUPPORTS: f64 = 0.2;
/// Largest relative difference allowed between a lid's weight and what holds it up:
/// measured at most 0.14, the same inertia of a lid still slower than the rest speed.
const LIDS: f64 = 0.3;

/// Largest `|f_t| / (mu f_n)` allowed: Coulomb's bound, to within the rounding of the
/// engine's f32 sums of substep impulses.
const COULOMB: f64 = 1.0 + 1e-4;

fn total_weight(run: &RecordedRun) -> (f64, Vec<f64>) {
    let d = run.info.scene.discs.small_diameter;
    let discs: f64 = run.radii.iter().map(|&r| disc_weight(r, d)).sum();
    let l = &run.info.scene.lids;
    let lids = run.lids[0].len();
    // packing::lids: the blocks share `weight` times the discs' weight equally.
    (discs, vec![l.weight * discs / lids as f64; lids])
}

#[test]
fn every_disc_balances_its_weight_at_rest() {
    let run = &small_run().run;
    let forces = run.forces.as_ref().expect("the default run records forces");
    let mut all = Vec::new();
    for k in 0..run.info.states {
        let network = forces.networks.state(k);
        assert!(!network.is_empty(), "state {k} has no network");
        let r = balance_residuals(network, &run.radii, run.info.scene.discs.small_diameter);
        all.extend(r);
    }
    let (median, p99, max) = (
        quantile(&all, 0.5).unwrap(),
        quantile(&all, 0.99).unwrap(),
        quantile(&all, 1.0).unwrap(),
    );
    eprintln!(
        "balance residual / disc weight over {} discs x states: median {median:.2e}, 99th percentile {p99:.2e}, max {max:.2e}",
        all.len()
    );
    let s = &run.info.scene.solver;
    let rest_rule = 2.0 * s.sleep_velocity / (intruder::input::scene::GRAVITY * s.dt);
    assert!(
        median < BALANCE_MEDIAN && p99 < BALANCE_P99 && max < rest_rule,
        "median {median}, 99th percentile {p99}, max {max} (the rest rule allows {rest_rule})"
    );
}

#[test]
fn the_supports_carry_the_weight_of_the_discs_and_the_lids() {
    let run = &small_run().run;
    let forces = run.forces.as_ref().unwrap();
    let (discs, lids) = total_weight(run);
    let weight = discs + lids.iter().sum::<f64>();
    let scene = &run.info.scene;
    let m = &scene.material;
    // The largest relative errors of the supports and of a lid, and where.
    let mut worst = (0.0f64, 0.0f64, 0usize);
    for (k, l) in forces.loads.iter().enumerate() {
        // The floor, the walls' friction and the intruder hold up the whole pile, but for
        // the pile's change of momentum over the last step: the sum of the discs' and lids'
        // balance residuals (internal contacts cancel in it, by Newton's third law).
        let carried = l.floor[0] + l.left_wall[1] + l.right_wall[1] - l.intruder[1];
        let (on_discs, on_lids) = net_forces(forces.networks.state(k), run.radii.len(), lids.len());
        let inertia: f64 =
            on_discs.iter().map(|f| f[1]).sum::<f64>() + on_lids.iter().sum::<f64>() - weight;
        assert!(
            (carried - weight - inertia).abs() < 1e-6 * weight,
            "state {k}: the supports carry {carried}, the pile weighs {weight}, its residual is {inertia}"
        );
        let error = (carried - weight).abs() / weight;
        if error > worst.0 {
            worst = (error, worst.1, k);
        }
        // Each lid is held up by its own weight.
        for (j, (&held, &w)) in l.lids.iter().zip(&lids).enumerate() {
            let e = (held - w).abs() / w;
            if e > worst.1 {
                worst = (worst.0, e, j);
            }
        }
        // The walls only push outwards; the table agrees with its own network.
        assert!(l.left_wall[0] >= 0.0 && l.right_wall[0] >= 0.0, "state {k}");
        let again = loads(
            k,
            forces.networks.state(k),
            lids.len(),
            run.steps[k].tip_y - scene.intruder.width / 2.0,
            |a, b| friction_between(a, b, m.friction, m.wall_friction),
        );
        assert_eq!(&again, l, "state {k}: forces.csv against its network");
    }
    eprintln!(
        "supports against the weight of the pile: worst relative error {:.1e}; lids against their weight: {:.1e}",
        worst.0, worst.1
    );
    assert!(worst.0 < SUPPORTS && worst.1 < LIDS, "{worst:?}");
}

#[test]
fn no_contact_breaks_coulombs_law() {
    let run = &small_run().run;
    let forces = run.forces.as_ref().unwrap();
    let m = &run.info.scene.material;
    let mu = |a, b| friction_between(a, b, m.friction, m.wall_friction);
    let (mut n, mut at, mut worst) = (0usize, 0usize, 0.0f64);
    for c in &forces.networks.contacts {
        assert!(c.normal_force >= 0.0, "{c:?} pulls");
        let ratio = coulomb_ratio(c, mu);
        worst = worst.max(ratio);
        assert!(ratio <= COULOMB, "{c:?}: |f_t| = {ratio} mu f_n");
        n += 1;
        at += (ratio >= AT_LIMIT) as usize;
    }
    let share = at as f64 / n as f64;
    eprintln!(
        "{n} contacts, largest |f_t|/(mu f_n) {worst:.6}, share at the Coulomb limit {share:.4}"
    );
    // The table's share is the same count, state by state.
    let from_table: f64 = forces
        .loads
        .iter()
        .map(|l| l.at_coulomb_limit * l.contacts as f64)
        .sum();
    assert_eq!(from_table.round() as usize, at);
}

/// The small scene withdrawn by 3 steps, with the given contact networks kept.
fn short_run(dir: &Path, contacts: ContactsKept) -> RecordedRun {
    let mut scene = small();
    scene.intruder.steps = 3;
    run(
        &scene,
        &RunOptions {
            contacts,
            ..RunOptions::new(dir)
        },
    )
    .unwrap();
    RecordedRun::load(dir).unwrap()
}

#[test]
fn contacts_ends_and_none_keep_less_and_change_nothing_else() {
    let tmp = tempfile::tempdir().unwrap();
    let all = short_run(&tmp.path().join("all"), ContactsKept::All);
    let ends = short_run(&tmp.path().join("ends"), ContactsKept::Ends);
    let none = short_run(&tmp.path().join("none"), ContactsKept::None);
    // Recording forces does not touch the physics: the same states, bit for bit.
    let bytes = |r: &RecordedRun| std::fs::read(r.folder.file(files::POSITIONS)).unwrap();
    assert_eq!(bytes(&all), bytes(&ends));
    assert_eq!(bytes(&all), bytes(&none));
    let (fa, fe) = (all.forces.unwrap(), ends.forces.unwrap());
    assert_eq!(fa.loads, fe.loads, "ends keeps the loads of every state");
    for k in 0..4 {
        let kept = fe.networks.state(k);
        if k == 0 || k == 3 {
            assert_eq!(kept, fa.networks.state(k), "state {k}");
        } else {
            assert!(kept.is_empty(), "state {k} kept with --contacts ends");
        }
    }
    assert_eq!(fe.kept, Some(ContactsKept::Ends));
    assert!(none.forces.is_none());
    for f in force_files::ALL {
        assert!(!none.folder.file(f).exists(), "{f} written with none");
    }
}

#[test]
fn folders_without_force_files_load_and_damaged_ones_are_refused_by_file_and_state() {
    let from = &small_run().run_dir;
    let tmp = tempfile::tempdir().unwrap();
    // A run folder as written before forces were recorded: no force files, and no
    // `contacts` in its run.ron.
    let old = tmp.path().join("old");
    std::fs::create_dir_all(&old).unwrap();
    for f in files::ALL {
        std::fs::copy(from.join(f), old.join(f)).unwrap();
    }
    let ron = std::fs::read_to_string(old.join(files::RUN)).unwrap();
    let ron: String = ron
        .lines()
        .filter(|l| !l.trim_start().starts_with("contacts:"))
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(old.join(files::RUN), ron).unwrap();
    let loaded = RecordedRun::load(&old).unwrap();
    assert!(loaded.forces.is_none());
    assert_eq!(loaded.info.contacts, None);
    // The same with the force files, one of them cut short in its last state.
    let cut = tmp.path().join("cut");
    std::fs::create_dir_all(&cut).unwrap();
    for f in files::ALL.iter().chain(force_files::ALL.iter()) {
        std::fs::copy(from.join(f), cut.join(f)).unwrap();
    }
    let path = cut.join(force_files::NORMALS);
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 40]).unwrap();
    let err = RecordedRun::load(&cut).unwrap_err().to_string();
    let last = small_run().run.info.states - 1;
    assert!(
        err.contains(force_files::NORMALS)
            && err.contains("truncated")
            && err.contains(&format!("state {last}")),
        "{err}"
    );
}

/// The residuals are the inertia the rule of rest leaves, not an error of the recorded
/// forces: with a rest speed ten times lower, the pile's supports carry its weight more
/// closely, and the discs balance better.
#[test]
fn a_stricter_rest_balances_better() {
    let tmp = tempfile::tempdir().unwrap();
    let measure = |sleep_velocity: f64, name: &str| {
        let mut scene = small();
        scene.intruder.steps = 2;
        scene.solver.sleep_velocity = sleep_velocity;
        let dir = tmp.path().join(name);
        run(&scene, &RunOptions::new(&dir)).unwrap();
        let r = RecordedRun::load(&dir).unwrap();
        let f = r.forces.as_ref().unwrap();
        let (discs, lids) = total_weight(&r);
        let weight = discs + lids.iter().sum::<f64>();
        let mut supports = 0.0f64;
        let mut residuals = Vec::new();
        for (k, l) in f.loads.iter().enumerate() {
            let carried = l.floor[0] + l.left_wall[1] + l.right_wall[1] - l.intruder[1];
            supports = supports.max((carried - weight).abs() / weight);
            residuals.extend(balance_residuals(
                f.networks.state(k),
                &r.radii,
                scene.discs.small_diameter,
            ));
        }
        let p99 = quantile(&residuals, 0.99).unwrap();
        eprintln!("rest speed {sleep_velocity} d_g/s: supports off by {supports:.2e}, disc residual 99th percentile {p99:.2e}");
        (supports, p99)
    };
    let (loose, strict) = (measure(2.0, "loose"), measure(0.2, "strict"));
    assert!(
        strict.0 < loose.0 && strict.1 < loose.1,
        "at 0.2 d_g/s: {strict:?}; at 2 d_g/s: {loose:?}"
    );
}
