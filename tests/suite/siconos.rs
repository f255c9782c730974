//! The contact-dynamics engine against Siconos (INRIA), its oracle on small piles: the same
//! pile of frictional discs in a box, the same state 0, time step and number of steps, the
//! same method (Moreau–Jean theta = 1/2, Signorini and Coulomb with restitution 0, NSGS),
//! stepped by the engine and by `nscd/siconos_pile.py`. Compared: the positions, the
//! boundaries' impulse against the pile's weight, the floor's share of it, and rest.
//!
//! Siconos is Debian's `python3-siconos`, importable by /usr/bin/python3 only. The test
//! installs it on first use with apt-get when it runs as root on a Debian machine (as CI
//! does) and fails if that install fails; it skips, saying why, only where no install is
//! possible (not root, or no apt-get). `$INTRUDER_SICONOS_PYTHON` names another python
//! that imports `siconos`, taken as it is.

use crate::common;

use common::ROOT;
use intruder::contact_dynamics::bodies::{Bodies, Shape};
use intruder::contact_dynamics::rest::{settle, RestRule};
use intruder::contact_dynamics::stepper::System;
use intruder::contact_dynamics::Settings;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;

const G: f64 = intruder::input::scene::GRAVITY;
const MU: f64 = 0.3;
const HALF_WIDTH: f64 = 4.0;
/// Discs of the pile at rest.
const DISCS: usize = 80;
/// Discs of the falling pile: Siconos's NSGS costs up to its sweep bound per time step
/// once the pile lands, so the fall is the smaller pile.
const FALL_DISCS: usize = 50;
/// Siconos's sweep bound in the fall (a time step that reaches it is counted).
const FALL_MAX_ITERATIONS: usize = 20_000;
/// NSGS's tolerance in both engines (each by its own measure of convergence), at rest.
const TOLERANCE: f64 = 1e-8;
/// The engine's tolerance in the fall.
const FALL_TOLERANCE: f64 = 1e-6;
/// Siconos's in the fall, by its own measure (the residual of the frictional problem): at
/// 1e-6 half its time steps reached 2000 sweeps and the landed pile crept at 4 `d_g`/s.
const SICONOS_FALL_TOLERANCE: f64 = 1e-4;

/// The python that imports `siconos`, installing Debian's package if need be; `None`
/// (with the reason printed) where no install is possible.
fn siconos_python() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("INTRUDER_SICONOS_PYTHON") {
        return Some(PathBuf::from(p));
    }
    let python = PathBuf::from("/usr/bin/python3");
    let imports = || {
        Command::new(&python)
            .args([
                "-c",
                "import siconos.kernel, siconos.mechanics.collision.bodies",
            ])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if imports() {
        return Some(python);
    }
    let root = Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| o.stdout.starts_with(b"0\n"));
    let apt = Path::new("/usr/bin/apt-get").is_file();
    if !(root && apt) {
        eprintln!(
            "SKIPPED: the Siconos comparison needs Debian's python3-siconos \
             (`apt-get install python3-siconos`), which cannot be installed here \
             (root: {root}, apt-get: {apt}); or set INTRUDER_SICONOS_PYTHON"
        );
        return None;
    }
    let lock_path = Path::new(env!("CARGO_TARGET_TMPDIR")).join("apt-siconos.lock");
    let lock = std::fs::File::create(&lock_path).unwrap();
    lock.lock().unwrap();
    if !imports() {
        eprintln!("installing python3-siconos with apt-get (once)");
        let install = || {
            Command::new("apt-get")
                .args(["install", "-y", "-q", "python3-siconos"])
                .env("DEBIAN_FRONTEND", "noninteractive")
                .output()
                .is_ok_and(|o| o.status.success())
        };
        if !install() {
            let updated = Command::new("apt-get")
                .args(["update", "-q"])
                .output()
                .is_ok_and(|o| o.status.success());
            assert!(
                updated && install(),
                "apt-get install python3-siconos failed"
            );
        }
        assert!(
            imports(),
            "python3-siconos installed, but /usr/bin/python3 cannot import it"
        );
    }
    drop(lock);
    Some(python)
}

/// A pseudo-random stream in [0, 1).
struct Stream(u64);

impl Stream {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Discs of diameter 1 and 1.25 at random in loose rows above the floor of a box.
fn loose_pile(count: usize) -> (Vec<[f64; 2]>, Vec<f64>) {
    let mut s = Stream(17);
    let (mut pos, mut radii) = (Vec::new(), Vec::new());
    let (mut x, mut y) = (-HALF_WIDTH, 0.7);
    for _ in 0..count {
        let r = if s.next() < 10.0 / 17.0 { 0.5 } else { 0.625 };
        if x + 2.0 * r + 0.05 > HALF_WIDTH {
            x = -HALF_WIDTH;
            y += 1.4;
        }
        let cx = x + r + 0.01 + 0.04 * s.next();
        pos.push([cx, y + 0.05 * s.next()]);
        radii.push(r);
        x = cx + r;
    }
    (pos, radii)
}

/// The engine's system of the pile: unit areal density, the floor at `y = 0`, the walls at
/// `x = +-HALF_WIDTH`, friction `MU` everywhere.
fn system(pos: &[[f64; 2]], radii: &[f64], tolerance: f64) -> System {
    let mut b = Bodies::new();
    for (k, (p, &r)) in pos.iter().zip(radii).enumerate() {
        b.add_disc(*p, r, std::f64::consts::PI * r * r, true, MU, k as i32);
    }
    let w = HALF_WIDTH;
    b.add_imposed(
        [0.0, -1.0],
        Shape::Box {
            half: [w + 2.0, 1.0],
        },
        MU,
        -1,
    );
    let wall = Shape::Box { half: [1.0, 50.0] };
    b.add_imposed([-w - 1.0, 49.0], wall, MU, -2);
    b.add_imposed([w + 1.0, 49.0], wall, MU, -3);
    let settings = Settings {
        tolerance,
        max_iterations: 100_000,
        ..Settings::default()
    };
    System::new(b, [0.0, -G], &settings)
}

/// What one engine did over the steps: the final positions, the boundaries' impulse on the
/// discs and the floor's normal impulse of the last time step, the largest speed of a
/// disc's point at the end.
#[derive(Debug)]
struct Outcome {
    positions: Vec<[f64; 2]>,
    boundary_impulse: [f64; 2],
    floor_impulse: f64,
    max_point_speed: f64,
}

fn rust_steps(pos: &[[f64; 2]], radii: &[f64], steps: usize, tolerance: f64) -> Outcome {
    let mut sys = system(pos, radii, tolerance);
    let n = radii.len();
    let mut impulse = [0.0; 2];
    for _ in 0..steps {
        let before: Vec<[f64; 3]> = sys.bodies.vel[..n].to_vec();
        sys.step();
        impulse = [0.0; 2];
        for (s, v0) in before.iter().enumerate() {
            let m = sys.bodies.mass_y(s);
            impulse[0] += m * (sys.bodies.vel[s][0] - v0[0]);
            impulse[1] += m * (sys.bodies.vel[s][1] - v0[1] + G * sys.dt());
        }
    }
    let floor = n;
    let floor_impulse = sys
        .contact_impulses()
        .filter(|c| c.b == floor)
        .map(|c| c.impulse[0])
        .sum();
    Outcome {
        positions: sys.bodies.pos[..n].to_vec(),
        boundary_impulse: impulse,
        floor_impulse,
        max_point_speed: (0..n)
            .map(|s| sys.bodies.fastest_point_speed(s))
            .fold(0.0, f64::max),
    }
}

fn siconos_steps(
    python: &Path,
    dir: &Path,
    pos: &[[f64; 2]],
    radii: &[f64],
    steps: usize,
    tolerance: f64,
    max_iterations: usize,
) -> Outcome {
    let input = dir.join("in.json");
    let output = dir.join("out.json");
    let spec = json!({
        "radii": radii,
        "positions": pos,
        "half_width": HALF_WIDTH,
        "mu": MU,
        "gravity": G,
        "dt": Settings::default().dt,
        "theta": 0.5,
        "steps": steps,
        "tolerance": tolerance,
        "max_iterations": max_iterations,
    });
    std::fs::write(&input, spec.to_string()).unwrap();
    let out = Command::new(python)
        .current_dir(ROOT)
        .arg("nscd/siconos_pile.py")
        .arg(&input)
        .arg(&output)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "siconos_pile.py: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&output).unwrap()).unwrap();
    let rows = v["steps"].as_array().unwrap();
    let capped = rows
        .iter()
        .filter(|r| r["iterations"].as_u64() >= Some(max_iterations as u64))
        .count();
    eprintln!(
        "siconos: {} time steps, {capped} of them at the sweep bound {max_iterations}",
        rows.len()
    );
    let last = rows.last().unwrap().clone();
    let pair = |x: &Value| [x[0].as_f64().unwrap(), x[1].as_f64().unwrap()];
    Outcome {
        positions: v["positions"]
            .as_array()
            .unwrap()
            .iter()
            .map(pair)
            .collect(),
        boundary_impulse: pair(&last["boundary_impulse"]),
        floor_impulse: last["floor_normal_impulse"].as_f64().unwrap(),
        max_point_speed: last["max_point_speed"].as_f64().unwrap(),
    }
}

fn weight_impulse(radii: &[f64]) -> f64 {
    radii
        .iter()
        .map(|r| std::f64::consts::PI * r * r * G)
        .sum::<f64>()
        * Settings::default().dt
}

/// Mean and largest distance between the two engines' discs, `d_g`.
fn apart(a: &Outcome, b: &Outcome) -> (f64, f64) {
    let d: Vec<f64> = a
        .positions
        .iter()
        .zip(&b.positions)
        .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
        .collect();
    (
        d.iter().sum::<f64>() / d.len() as f64,
        d.iter().copied().fold(0.0, f64::max),
    )
}

/// From a state 0 at rest (the engine's own settling of the loose pile), both engines keep
/// the pile where it is and hold its weight: the discs move by less than 1e-4 `d_g` in
/// either, the boundaries' impulse is the weight's to 1e-6, and the floor's share of it
/// (the rest going to the walls by friction) agrees between the engines.
#[test]
fn a_pile_at_rest_stays_at_rest_under_both_engines() {
    let Some(python) = siconos_python() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (loose, radii) = loose_pile(DISCS);
    let mut sys = system(&loose, &radii, TOLERANCE);
    let rule = RestRule {
        sleep_velocity: 0.01,
        sleep_time: 0.01,
    };
    assert!(settle(&mut sys, rule, 5.0, |_| {}).settled);
    let state0: Vec<[f64; 2]> = sys.bodies.pos[..radii.len()].to_vec();
    let steps = 300;
    let ours = rust_steps(&state0, &radii, steps, TOLERANCE);
    let theirs = siconos_steps(
        &python,
        dir.path(),
        &state0,
        &radii,
        steps,
        TOLERANCE,
        100_000,
    );
    let w = weight_impulse(&radii);
    let s0 = Outcome {
        positions: state0,
        boundary_impulse: [0.0; 2],
        floor_impulse: 0.0,
        max_point_speed: 0.0,
    };
    let (mean_o, max_o) = apart(&ours, &s0);
    let (mean_t, max_t) = apart(&theirs, &s0);
    let (mean_ot, max_ot) = apart(&ours, &theirs);
    let report = format!(
        "moved from state 0: ours mean {mean_o:.2e} max {max_o:.2e}, siconos mean {mean_t:.2e} \
         max {max_t:.2e}; between them mean {mean_ot:.2e} max {max_ot:.2e}; boundaries/weight \
         ours {:.8} siconos {:.8}; floor/weight ours {:.4} siconos {:.4}; fastest point ours \
         {:.2e} siconos {:.2e} d_g/s",
        ours.boundary_impulse[1] / w,
        theirs.boundary_impulse[1] / w,
        ours.floor_impulse / w,
        theirs.floor_impulse / w,
        ours.max_point_speed,
        theirs.max_point_speed
    );
    eprintln!("at rest: {report}");
    assert!(max_o < 1e-4 && max_t < 1e-4 && max_ot < 1e-4, "{report}");
    for o in [&ours, &theirs] {
        assert!((o.boundary_impulse[1] / w - 1.0).abs() < 1e-6, "{report}");
        assert!(o.boundary_impulse[0].abs() < 1e-6 * w, "{report}");
        assert!(o.max_point_speed < 0.05, "{report}");
    }
    assert!(
        (ours.floor_impulse - theirs.floor_impulse).abs() < 0.05 * w,
        "{report}"
    );
}

/// From the loose rows, both engines let the pile fall and come to rest: at the end both
/// are still, both hold the weight, the floor's shares agree, and the discs end close to
/// where the other engine puts them (the fall is a sequence of impacts, so positions part
/// by rounding once contacts multiply; the bound says how far).
#[test]
fn a_falling_pile_comes_to_rest_alike_under_both_engines() {
    let Some(python) = siconos_python() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (loose, radii) = loose_pile(FALL_DISCS);
    let steps = 2000;
    let ours = rust_steps(&loose, &radii, steps, FALL_TOLERANCE);
    let theirs = siconos_steps(
        &python,
        dir.path(),
        &loose,
        &radii,
        steps,
        SICONOS_FALL_TOLERANCE,
        FALL_MAX_ITERATIONS,
    );
    let w = weight_impulse(&radii);
    let (mean, max) = apart(&ours, &theirs);
    let height =
        |o: &Outcome| o.positions.iter().map(|p| p[1]).sum::<f64>() / o.positions.len() as f64;
    let report = format!(
        "between them mean {mean:.2e} max {max:.2e} d_g, mean heights {:.4} and {:.4} d_g; \
         boundaries/weight ours {:.6} siconos {:.6}; floor/weight ours {:.4} siconos {:.4}; \
         fastest point ours {:.2e} siconos {:.2e} d_g/s",
        height(&ours),
        height(&theirs),
        ours.boundary_impulse[1] / w,
        theirs.boundary_impulse[1] / w,
        ours.floor_impulse / w,
        theirs.floor_impulse / w,
        ours.max_point_speed,
        theirs.max_point_speed
    );
    eprintln!("after the fall: {report}");
    for o in [&ours, &theirs] {
        assert!(o.max_point_speed < 2.0, "{report}");
        assert!((o.boundary_impulse[1] / w - 1.0).abs() < 1e-3, "{report}");
    }
    // The fall is a sequence of impacts: positions part by rounding once contacts
    // multiply, while the packing's height is a property of the pile.
    assert!((height(&ours) - height(&theirs)).abs() < 0.05, "{report}");
    assert!(mean < 0.2 && max < 1.5, "{report}");
    // The walls' share of the weight is statically indeterminate: each solver picks its
    // equilibrium.
    assert!(
        (ours.floor_impulse - theirs.floor_impulse).abs() < 0.1 * w,
        "{report}"
    );
}
