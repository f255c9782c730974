//! The contact-dynamics yardstick on a small scene, end to end: a rapier run gives state 0,
//! `intruder contact-dynamics` withdraws the intruder from it in rigid contact dynamics into
//! a run folder, and `intruder figures` reads that folder unchanged. At every rest state the
//! pile is at rest, its supports carry its weight, the lids are held up by theirs, no disc
//! presses into another or a boundary beyond a bound, and a second run is the same bit for
//! bit.

use crate::common;

use common::intruder_said;
use intruder::analysis::forces::loads;
use intruder::contact_dynamics::checkpoint::CHECKPOINT;
use intruder::input::scene::Scene;
use intruder::output::contacts::body;
use intruder::output::run_folder::RecordedRun;
use intruder::output::run_record::Source;
use std::path::Path;

/// The small scene of D = 2.5 (arches form above its tip), with a few steps.
const SCENE: &str = r#"Scene(
    name: "small-cd",
    seed: 2,
    discs: (count: 500),
    cell: (width: 30.0, height: 30.0),
    intruder: (width: 2.5, tip_height: 8.0, steps: 4),
    lids: (count: 2),
    packing: (protocol: Rain),
)"#;

/// Largest overlap of two discs, or of a disc and a boundary, at rest, `d_g`: the gap
/// correction leaves at most its slop (0.005, rapier's), and a state at rest makes no new
/// overlap.
const OVERLAP_BOUND: f32 = 5e-3;

/// How closely the supports' loads balance the weight at rest: the rule of rest lets the
/// fastest point move at up to the sleep velocity, so the last time step's impulses hold
/// the weight up to the pile's small accelerations.
const BALANCE: f64 = 0.01;

/// The same for the lids' support against their weight: each lid is one heavy body, still
/// by the rule of rest while it moves at up to the sleep velocity, so its last time step's
/// impulse holds its weight less closely than the whole pile's.
const LIDS_BALANCE: f64 = 0.03;

fn run_cd(scene: &Path, state0: &Path, out: &Path) -> String {
    let (ok, stdout, stderr) = intruder_said(&cd_args(scene, state0, out, &["--quiet"]));
    assert!(ok, "{stdout}{stderr}");
    stdout
}

/// `intruder contact-dynamics SCENE --state0 STATE0 --out OUT` and `more`.
fn cd_args<'a>(scene: &'a Path, state0: &'a Path, out: &'a Path, more: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "contact-dynamics",
        scene.to_str().unwrap(),
        "--state0",
        state0.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(more);
    args
}

#[test]
fn a_contact_dynamics_run_rests_balances_its_weight_and_is_read_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let scene_path = dir.path().join("small-cd.ron");
    std::fs::write(&scene_path, SCENE).unwrap();
    let scene = Scene::load(&scene_path).unwrap();
    let rapier = dir.path().join("rapier");
    common::run_scene(&scene, &rapier);
    let cd = dir.path().join("cd");
    let said = run_cd(&scene_path, &rapier, &cd);
    assert!(said.contains("sweeps per time step"), "{said}");
    assert!(!cd.join(".lock").exists(), "a finished run leaves no lock");

    let run = RecordedRun::load(&cd).unwrap();
    let Source::ContactDynamics { settings } = &run.info.source else {
        panic!("source {:?}", run.info.source)
    };
    assert_eq!((settings.dt, settings.theta), (1e-4, 0.5));
    assert_eq!(run.positions.len(), scene.intruder.steps + 1);
    assert_eq!(run.info.discs, scene.discs.count);
    // State 0 is rapier's relaxed under rigid contacts: it moves by a fraction of a grain.
    let state0 = RecordedRun::load(&rapier).unwrap();
    let mut moved: Vec<f64> = run.positions[0]
        .iter()
        .zip(&state0.positions[0])
        .map(|(p, q)| ((p[0] - q[0]) as f64).hypot((p[1] - q[1]) as f64))
        .collect();
    moved.sort_by(f64::total_cmp);
    assert!(
        moved[moved.len() / 2] < 0.05,
        "median move {}",
        moved[moved.len() / 2]
    );

    for (k, row) in run.steps.iter().enumerate() {
        assert_eq!(row.step, k);
        assert!(row.settled, "state {k} at rest: {row:?}");
        assert!(
            row.rest_speed < scene.solver.sleep_velocity,
            "state {k}: {row:?}"
        );
        assert!(
            row.max_overlap < OVERLAP_BOUND,
            "state {k}: overlap {} d_g",
            row.max_overlap
        );
        assert_eq!(row.tip_y, -(k as f64) * scene.intruder.step);
    }

    // The forces of every rest state balance the weight.
    let recorded = run.forces.as_ref().expect("forces recorded");
    let d = scene.discs.small_diameter;
    let discs_weight: f64 = run.radii.iter().map(|&r| loads::disc_weight(r, d)).sum();
    let lids_weight = scene.lids.weight * discs_weight;
    let m = &scene.material;
    let mu_of = |a: i32, b: i32| loads::friction_between(a, b, m.friction, m.wall_friction);
    let mut residuals = Vec::new();
    for (k, loads) in recorded.loads.iter().enumerate() {
        let net = recorded.networks.state(k);
        assert!(
            net.len() > run.info.discs,
            "state {k}: {} contacts",
            net.len()
        );
        let held = loads.floor[0] + loads.left_wall[1] + loads.right_wall[1] - loads.intruder[1];
        let pile = discs_weight + lids_weight;
        let on_lids: f64 = loads.lids.iter().sum();
        eprintln!(
            "state {k}: supports / weight {:.5}, lids' support / their weight {:.5}, \
             {} contacts, largest overlap {:.2e} d_g",
            held / pile,
            on_lids / lids_weight,
            net.len(),
            run.steps[k].max_overlap
        );
        assert!(
            (held / pile - 1.0).abs() < BALANCE,
            "state {k}: the supports carry {held} of {pile}"
        );
        assert!(
            (on_lids / lids_weight - 1.0).abs() < LIDS_BALANCE,
            "state {k}: the lids are held up by {on_lids} of {lids_weight}"
        );
        for c in net {
            assert!(c.normal_force >= 0.0, "state {k}: {c:?} pulls");
            let r = loads::coulomb_ratio(c, mu_of);
            assert!(r <= 1.0 + 1e-6, "state {k}: {c:?} beyond Coulomb ({r})");
            if c.a < 0 && body::lid_index(c.a).is_none() {
                assert!(c.b >= 0, "a boundary touches a disc: {c:?}");
            }
        }
        residuals.extend(loads::balance_residuals(net, &run.radii, d));
    }
    residuals.sort_by(f64::total_cmp);
    let median = loads::quantile(&residuals, 0.5).unwrap();
    let p99 = loads::quantile(&residuals, 0.99).unwrap();
    eprintln!("each disc's balance (net force over its weight): median {median:.4}, p99 {p99:.4}");
    // A disc is still below the sleep velocity, 8 times what gravity adds in a time step, so
    // its last time step's impulses hold its weight only up to its residual deceleration.
    assert!(
        median < 0.02 && p99 < 0.3,
        "each disc's balance: median {median}, p99 {p99}"
    );

    // `figures` takes the folder unchanged.
    let figs = dir.path().join("figures");
    let (ok, out, err) = intruder_said(&[
        "figures",
        cd.to_str().unwrap(),
        "--out",
        figs.to_str().unwrap(),
        "--bootstrap",
        "20",
    ]);
    assert!(ok, "{out}{err}");
    for drawn in ["displacement_map_D2.5.png", "results.ron", "force_pdf.png"] {
        assert!(figs.join(drawn).is_file(), "{drawn}: {out}{err}");
    }

    // Determinism and resumption at once: the same command again, killed as step 2 ends
    // (a checkpoint after every time step, so it dies inside the settling of step 3 or
    // just after a rest state), refuses to throw its progress away unasked, then resumes
    // to the same states, bit for bit, as the uninterrupted run.
    let again = dir.path().join("cd-again");
    kill_cd_at(&scene_path, &rapier, &again, "step 2/");
    assert!(
        !again.join("run.ron").exists(),
        "the run finished before it was killed"
    );
    assert!(
        again.join(CHECKPOINT).is_file(),
        "the killed run left no checkpoint"
    );
    let (ok, out, err) = intruder_said(&cd_args(&scene_path, &rapier, &again, &["--quiet"]));
    assert!(!ok, "{out}");
    assert!(
        err.contains("interrupted run") && err.contains("--resume") && err.contains("--force"),
        "{err}"
    );
    // Resumed with other engine settings, it would end as neither run: refused.
    let other = ["--resume", "--quiet", "--tolerance", "1e-3"];
    let (ok, out, err) = intruder_said(&cd_args(&scene_path, &rapier, &again, &other));
    assert!(!ok, "{out}");
    assert!(
        err.contains("other engine settings") && err.contains("`tolerance` 0.0001 against 0.001"),
        "{err}"
    );
    let (ok, out, err) = intruder_said(&cd_args(
        &scene_path,
        &rapier,
        &again,
        &["--resume", "--quiet"],
    ));
    assert!(ok, "{out}{err}");
    assert!(
        !again.join(CHECKPOINT).exists(),
        "a finished run keeps no checkpoint"
    );
    for f in [
        "positions.npy",
        "lids.npy",
        "contact_forces.npy",
        "contact_offsets.npy",
        "forces.csv",
    ] {
        assert!(
            std::fs::read(cd.join(f)).unwrap() == std::fs::read(again.join(f)).unwrap(),
            "{f} differs between the run and the interrupted, resumed one"
        );
    }
    // --resume over the finished run skips it, unless it is a run of other settings.
    let (ok, out, err) = intruder_said(&cd_args(
        &scene_path,
        &rapier,
        &again,
        &["--resume", "--quiet"],
    ));
    assert!(ok && out.contains("sweeps per time step"), "{out}{err}");
    let (ok, out, err) = intruder_said(&cd_args(&scene_path, &rapier, &again, &other));
    assert!(!ok, "{out}");
    assert!(
        err.contains("run.ron") && err.contains("another scene, state 0 or engine settings"),
        "{err}"
    );
}

/// Starts a contact-dynamics run logging one line per rest state, with a checkpoint after
/// every time step, and kills it with SIGKILL once it prints a line starting with `line`.
fn kill_cd_at(scene: &Path, state0: &Path, out: &Path, line: &str) {
    use std::io::BufRead;
    let mut child = common::intruder()
        .args(cd_args(
            scene,
            state0,
            out,
            &["--log", "--checkpoint-interval", "0"],
        ))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = std::io::BufReader::new(child.stderr.take().unwrap());
    for l in stderr.lines() {
        if l.unwrap().starts_with(line) {
            break;
        }
    }
    child.kill().unwrap();
    child.wait().unwrap();
}

/// A state 0 that does not fit the scene is refused, naming what does not fit.
#[test]
fn a_state_0_of_another_scene_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene_path = dir.path().join("small-cd.ron");
    std::fs::write(&scene_path, SCENE).unwrap();
    let other = dir.path().join("other.ron");
    let wider = SCENE
        .replace("width: 2.5", "width: 5.0")
        .replace("steps: 4", "steps: 0");
    std::fs::write(&other, wider).unwrap();
    let rapier = dir.path().join("rapier");
    common::run_scene(&Scene::load(&other).unwrap(), &rapier);
    let cd = dir.path().join("cd");
    let (ok, out, err) = intruder_said(&cd_args(&scene_path, &rapier, &cd, &["--quiet"]));
    assert!(!ok, "{out}");
    assert!(err.contains("intruder.width"), "{err}");
}
