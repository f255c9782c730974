//! The DEM yardstick on the small scene: the exported deck says the scene's geometry and
//! state 0 (read back from the data file and the model), LAMMPS runs a few steps of it
//! through `dem/driver.py` into a run folder that the project reads unchanged, and a killed
//! run resumes.
//!
//! These tests need the pinned Python environment of `dem/requirements.txt`, which they
//! make in `<repo>/.venv-dem` on first use (`tests/suite/common/python.rs`), or the one that
//! `$INTRUDER_DEM_PYTHON` names. Without python3 they fail, saying what to install; they
//! never skip.

use crate::common;

use common::{intruder_said, ROOT};
use intruder::input::scene::{Scene, GRAVITY};
use intruder::output::run_folder::RecordedRun;
use intruder::output::run_record::Source;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The Python of the pinned environment, made on first use.
fn dem_python() -> PathBuf {
    common::python::pinned_python()
}

/// The small scene, prepared by the default protocol, with distinct friction against discs
/// and against walls, so the deck's two coefficients can be told apart.
const SCENE: &str = r#"Scene(
    name: "small-dem",
    seed: 3,
    discs: (count: 500),
    cell: (width: 30.0, height: 30.0),
    intruder: (width: 5.0, tip_height: 8.0, steps: 48),
    lids: (count: 2),
    material: (friction: 0.13, wall_friction: 0.11),
)"#;

/// The scene, written into `dir`, and its path.
fn scene_in(dir: &Path) -> (Scene, PathBuf) {
    let path = dir.join("small-dem.ron");
    std::fs::write(&path, SCENE).unwrap();
    (Scene::load(&path).unwrap(), path)
}

/// `intruder export SCENE --lammps --out DIR ARGS...`, which must succeed.
fn export(scene: &Path, out: &Path, args: &[&str]) {
    let (scene, out) = (scene.to_str().unwrap(), out.to_str().unwrap());
    let mut all = vec!["export", scene, "--lammps", "--out", out, "--quiet"];
    all.extend_from_slice(args);
    let (ok, stdout, stderr) = intruder_said(&all);
    assert!(ok, "{stdout}{stderr}");
}

/// `python dem/driver.py EXPORT --out RUN ARGS...`: its exit status and what it said.
fn driver(export: &Path, run: &Path, args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(dem_python())
        .current_dir(ROOT)
        .arg("dem/driver.py")
        .arg(export)
        .arg("--out")
        .arg(run)
        .args(args)
        .output()
        .expect("the driver starts");
    (
        out.status.code(),
        format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        ),
    )
}

/// Copies the files of run folder `from` (one level deep, as a run folder holds them) to `to`.
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let path = entry.unwrap().path();
        if path.is_file() {
            std::fs::copy(&path, to.join(path.file_name().unwrap())).unwrap();
        }
    }
}

/// The atoms of a LAMMPS data file of `atom_style sphere`: (id, type, diameter, x, y).
fn atoms(data: &Path) -> Vec<(usize, usize, f64, f64, f64)> {
    let text = std::fs::read_to_string(data).unwrap();
    let declared: usize = text
        .lines()
        .find_map(|l| l.strip_suffix(" atoms"))
        .expect("an atom count")
        .trim()
        .parse()
        .unwrap();
    let body = text
        .split("Atoms # sphere")
        .nth(1)
        .expect("an Atoms section");
    let atoms: Vec<_> = body
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            let n = |i: usize| f[i].parse::<f64>().unwrap();
            (
                f[0].parse().unwrap(),
                f[1].parse().unwrap(),
                n(2),
                n(4),
                n(5),
            )
        })
        .collect();
    assert_eq!(atoms.len(), declared, "{}", data.display());
    atoms
}

/// The numbers after `prefix` on the one line of `text` that starts with it.
fn numbers_after(text: &str, prefix: &str) -> Vec<f64> {
    let line = text
        .lines()
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no line `{prefix}` in the model"));
    line[prefix.len()..]
        .split_whitespace()
        .map_while(|w| w.parse::<f64>().ok())
        .collect()
}

/// The deck holds state 0 exactly and the scene's cell, floor with its slot, intruder,
/// lids, masses, friction and contact law, as read back from its files.
#[test]
fn the_deck_is_the_scene_and_its_state_0() {
    let dir = tempfile::tempdir().unwrap();
    let (scene, scene_path) = scene_in(dir.path());
    // State 0 of the rapier run of the scene (one step, no cache): the deck's default
    // state 0 is the same packing, and --state0 takes it from the run.
    let mut one_step = scene.clone();
    one_step.intruder.steps = 1;
    let run_dir = dir.path().join("rapier");
    common::run_scene(&one_step, &run_dir);
    let rapier = RecordedRun::load(&run_dir).unwrap();
    let out = dir.path().join("deck");
    export(&scene_path, &out, &["--no-packing-cache"]);
    let from_run = dir.path().join("deck-from-run");
    export(
        &scene_path,
        &from_run,
        &["--state0", run_dir.to_str().unwrap()],
    );
    for deck in [&out, &from_run] {
        let atoms = atoms(&deck.join("data.lammps"));
        let discs: Vec<_> = atoms.iter().filter(|a| a.1 == 1).collect();
        assert_eq!(discs.len(), scene.discs.count);
        for (k, d) in discs.iter().enumerate() {
            assert_eq!(d.0, k + 1, "discs first, in the population's order");
            assert_eq!((d.2 / 2.0) as f32, rapier.radii[k], "radius of disc {k}");
            assert_eq!(
                [d.3 as f32, d.4 as f32],
                rapier.positions[0][k],
                "position of disc {k}"
            );
        }
        assert_lids(&scene, &rapier, &atoms, deck);
    }
    assert_geometry(
        &scene,
        &std::fs::read_to_string(out.join("model.lammps")).unwrap(),
    );
    // The scene of run.ron-to-be is the scene, with state 0's seed.
    let recorded = std::fs::read_to_string(out.join("scene.ron")).unwrap();
    assert_eq!(
        Scene::parse(&recorded, Path::new("scene.ron")).unwrap(),
        scene
    );
}

/// The lids: one rigid body of particles per lid, whose bottoms lie on state 0's lid
/// bottoms and whose ends are the lid's, weighing together `lids.weight` times the discs.
fn assert_lids(
    scene: &Scene,
    rapier: &RecordedRun,
    atoms: &[(usize, usize, f64, f64, f64)],
    deck: &Path,
) {
    let model = std::fs::read_to_string(deck.join("model.lammps")).unwrap();
    let specs = intruder::sim::packing::lids(scene, 0.0);
    assert_eq!(specs.len(), scene.lids.count);
    let density = scene.discs.density / 1000.0;
    let disc_mass: f64 = rapier
        .radii
        .iter()
        .map(|&r| std::f64::consts::PI * (r as f64).powi(2) * density)
        .sum();
    assert_eq!(
        numbers_after(&model, "set group discs density/disc "),
        vec![density]
    );
    let mut lid_mass = 0.0;
    for (k, spec) in specs.iter().enumerate() {
        let ids: Vec<usize> = model
            .lines()
            .find(|l| l.starts_with(&format!("group lid{} id ", k + 1)))
            .unwrap()
            .rsplit(' ')
            .next()
            .unwrap()
            .split(':')
            .map(|n| n.parse().unwrap())
            .collect();
        let particles: Vec<_> = atoms
            .iter()
            .filter(|a| a.0 >= ids[0] && a.0 <= ids[1])
            .collect();
        assert!(
            particles.iter().all(|a| a.1 == 2),
            "lid particles are type 2"
        );
        let r = particles[0].2 / 2.0;
        let bottom = rapier.lids[0][k] as f64;
        for a in &particles {
            assert!(
                (a.4 - r - bottom).abs() < 1e-5,
                "lid {k}: bottom {} against {bottom}",
                a.4 - r
            );
        }
        let left = particles
            .iter()
            .map(|a| a.3 - r)
            .fold(f64::INFINITY, f64::min);
        let right = particles
            .iter()
            .map(|a| a.3 + r)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            (left - spec.x_range[0] as f64).abs() < 1e-5,
            "lid {k} left {left}"
        );
        assert!(
            (right - spec.x_range[1] as f64).abs() < 1e-5,
            "lid {k} right {right}"
        );
        // No gap in the bottom wider than the spacing the model names.
        let mut xs: Vec<f64> = particles.iter().map(|a| a.3).collect();
        xs.sort_by(f64::total_cmp);
        assert!(xs
            .windows(2)
            .all(|w| w[1] - w[0] <= intruder::dem::LID_PARTICLE_SPACING + 1e-9));
        let each = numbers_after(&model, &format!("set group lid{} mass ", k + 1))[0];
        lid_mass += each * particles.len() as f64;
    }
    assert!(
        (lid_mass / disc_mass - scene.lids.weight).abs() < 1e-5,
        "lids weigh {} discs' weights",
        lid_mass / disc_mass
    );
    let rigid = model
        .lines()
        .find(|l| l.starts_with("fix lids "))
        .expect("the lids' fix rigid");
    assert!(
        rigid.contains(&format!("rigid group {}", scene.lids.count))
            && rigid.ends_with("force * off on off torque * off off off"),
        "{rigid}"
    );
}

/// The cell, floor, slot, intruder and contact law of the model.
fn assert_geometry(scene: &Scene, model: &str) {
    let hw = scene.cell.width / 2.0;
    let floor = -scene.intruder.tip_height;
    let r = scene.intruder.width / 2.0;
    let m = &scene.material;
    let pair = numbers_after(model, "pair_style gran/hooke/history ");
    let (kn, kt, gn, gt, mu) = (pair[0], pair[1], pair[2], pair[3], pair[4]);
    assert_eq!(mu, m.friction);
    assert!((kt / kn - 2.0 / 7.0).abs() < 1e-12 && (gt / gn - 0.5).abs() < 1e-12);
    // The contact law: a small disc's weight presses it in by 1/60000 d_g; the lightest
    // pair is critically damped; the time step is a fiftieth of its contact time.
    let small_mass = std::f64::consts::PI * 0.25 * scene.discs.density / 1000.0;
    assert!((small_mass * GRAVITY / kn - 1.0 / 6e4).abs() < 1e-12);
    let omega = (kn / (small_mass / 2.0)).sqrt();
    assert!((gn / (2.0 * omega) - 1.0).abs() < 1e-9);
    let dt = numbers_after(model, "timestep ")[0];
    assert!((std::f64::consts::PI / omega / dt - 50.0).abs() < 1e-6);
    assert!(model.contains(&format!(
        "fix gravity all gravity {GRAVITY:?} vector 0 -1 0\n"
    )));
    // Every wall has the wall friction and the same law.
    let wall_law = |prefix: &str| numbers_after(model, prefix);
    for prefix in [
        "fix walls discs wall/gran hooke/history ",
        "fix floor near_floor wall/gran/region hooke/history ",
        "fix intruder_bar near_bar wall/gran/region hooke/history ",
        "fix intruder_tip near_tip wall/gran/region hooke/history ",
    ] {
        let law = wall_law(prefix);
        assert_eq!(&law[..5], &[kn, kt, gn, gt, m.wall_friction], "{prefix}");
    }
    let walls = model.lines().find(|l| l.starts_with("fix walls ")).unwrap();
    assert!(
        walls.ends_with(&format!("xplane {:?} {:?} contacts", -hw, hw)),
        "{walls}"
    );
    // Floor pieces: x <= -D/2 and x >= D/2, below the floor; the slot between them.
    assert_eq!(
        model
            .lines()
            .find(|l| l.starts_with("region floor_left "))
            .unwrap(),
        format!(
            "region floor_left block INF {:?} INF {floor:?} INF INF units box side out",
            -r
        )
    );
    assert_eq!(
        model
            .lines()
            .find(|l| l.starts_with("region floor_right "))
            .unwrap(),
        format!("region floor_right block {r:?} INF INF {floor:?} INF INF units box side out")
    );
    // The intruder: the bar below the tip's centre (0, -D/2), the tip's cylinder of radius
    // D/2, its top at y = 0; both moved by tip_y.
    assert_eq!(
        model.lines().find(|l| l.starts_with("region bar ")).unwrap(),
        format!(
            "region bar block {:?} {r:?} INF {:?} INF INF units box move NULL v_tip_y NULL side out",
            -r, -r
        )
    );
    assert_eq!(
        model
            .lines()
            .find(|l| l.starts_with("region tip "))
            .unwrap(),
        format!(
            "region tip cylinder z 0 {:?} {r:?} INF INF units box move NULL v_tip_y NULL side out",
            -r
        )
    );
    // Each moving wall is a fix on a region that moves itself: LAMMPS gives a wall fix the
    // wall's velocity (into the dashpots and the tangential springs) only from the motion
    // of the fix's own region, and an intersection of moving regions has none, so a wall
    // over one would slide past the discs without dragging them.
    for (fix, region) in [("fix intruder_bar ", "bar"), ("fix intruder_tip ", "tip")] {
        let line = model.lines().find(|l| l.starts_with(fix)).unwrap();
        assert!(
            line.ends_with(&format!(" region {region} contacts")),
            "{line}"
        );
        let region = model
            .lines()
            .find(|l| l.starts_with(&format!("region {region} ")))
            .unwrap();
        assert!(region.contains(" move NULL v_tip_y NULL"), "{region}");
    }
    assert!(
        !model.contains(" intersect 2 bar tip"),
        "no wall over an intersection"
    );
    // The discs below the tip's centre face the bar's sides, the others its cap.
    assert_eq!(
        model
            .lines()
            .find(|l| l.starts_with("region below_tip "))
            .unwrap(),
        format!(
            "region below_tip block INF INF INF {:?} INF INF units box move NULL v_tip_y NULL",
            -r
        )
    );
    assert!(model.contains("group near_bar intersect near_intruder below_tip\n"));
    assert!(model.contains("group near_tip subtract near_intruder near_bar\n"));
    // Every wall fix gives its contacts (the force on each disc and the contact point).
    for fix in [
        "fix walls ",
        "fix floor ",
        "fix intruder_bar ",
        "fix intruder_tip ",
    ] {
        let line = model.lines().find(|l| l.starts_with(fix)).unwrap();
        assert!(line.ends_with(" contacts"), "{line}");
    }
    assert!(model.contains("fix discs discs nve/sphere disc") && model.contains("enforce2d"));
}

/// A few steps of the small scene in LAMMPS: a run folder that reads back through
/// `RecordedRun::load`, says its source, keeps the disc order, comes to rest with small
/// overlaps, and from which `figures`, `snapshot` and `export --vtk` draw.
#[test]
fn a_few_dem_steps_make_a_run_folder_the_project_reads() {
    let python = dem_python();
    assert!(python.is_file());
    let dir = tempfile::tempdir().unwrap();
    let (scene, scene_path) = scene_in(dir.path());
    let deck = dir.path().join("deck");
    export(&scene_path, &deck, &["--no-packing-cache"]);
    let run_dir = dir.path().join("dem");
    let (code, said) = driver(&deck, &run_dir, &["--steps", "3"]);
    assert_eq!(code, Some(0), "{said}");
    assert!(said.contains("step 3/3"), "a line per step: {said}");
    let run = RecordedRun::load(&run_dir).unwrap();
    assert_eq!(run.positions.len(), 4);
    assert_eq!(run.info.discs, scene.discs.count);
    let json = std::fs::read_to_string(run_dir.join("run.json")).unwrap();
    let json: intruder::output::run_record::RunInfo = serde_json::from_str(&json).unwrap();
    assert_eq!(json, run.info, "run.json holds run.ron's record");
    let Source::Dem {
        engine,
        version,
        settings,
    } = &run.info.source
    else {
        panic!("source {:?}", run.info.source)
    };
    assert_eq!(engine, "LAMMPS");
    assert!(!version.is_empty());
    assert_eq!(settings.contact_model, "pair gran/hooke/history");
    assert_eq!((settings.friction, settings.wall_friction), (0.13, 0.11));
    assert_eq!(run.info.scene, scene);
    // The discs keep state 0's order and radii: the DEM's state 0 is the exported one
    // settled under the DEM's contacts, which moves discs by a fraction of a grain.
    let data = atoms(&deck.join("data.lammps"));
    for (k, r) in run.radii.iter().enumerate() {
        assert_eq!(*r as f64, data[k].2 / 2.0);
    }
    let moved: Vec<f64> = run.positions[0]
        .iter()
        .zip(&data)
        .map(|(p, a)| ((p[0] as f64 - a.3).powi(2) + (p[1] as f64 - a.4).powi(2)).sqrt())
        .collect();
    let mut sorted = moved.clone();
    sorted.sort_by(f64::total_cmp);
    assert!(
        sorted[sorted.len() / 2] < 0.05,
        "median move {}",
        sorted[sorted.len() / 2]
    );
    for (k, row) in run.steps.iter().enumerate() {
        assert_eq!(row.step, k);
        assert_eq!(row.tip_y, -(k as f64) * scene.intruder.step);
        assert!(row.settled, "state {k} at rest");
        assert!(
            row.max_overlap < 0.005,
            "state {k}: overlap {}",
            row.max_overlap
        );
        assert!(row.substeps > 0 && row.sim_time > 0.0);
    }
    assert!(run.lids.iter().all(|l| l.len() == scene.lids.count));
    assert_dem_forces(&run, &scene, settings.friction, settings.wall_friction);
    // The avalanche sizes are those of the recorded states.
    for k in 1..4 {
        let n_a = intruder::analysis::avalanches::sizes::avalanche_size(
            &run.positions[k - 1],
            &run.positions[k],
            scene.intruder.step,
        );
        assert_eq!(run.steps[k].avalanche_size, n_a);
    }
    // The project's readers take it unchanged.
    let figs = dir.path().join("figures");
    let report = common::figures_of(
        std::slice::from_ref(&run_dir),
        &figs,
        common::analysis_options(),
    )
    .unwrap();
    for drawn in ["displacement_map_D5.png", "profile_y3.png", "results.ron"] {
        assert!(
            figs.join(drawn).is_file(),
            "{drawn} in {:?}",
            report.written
        );
    }
    let snap = dir.path().join("snap.png");
    let (ok, out, err) = intruder_said(&[
        "snapshot",
        run_dir.to_str().unwrap(),
        "--out",
        snap.to_str().unwrap(),
    ]);
    assert!(ok && snap.is_file(), "{out}{err}");
    for drawn in ["force_pdf.png", "intruder_load_D5.png"] {
        assert!(
            figs.join(drawn).is_file(),
            "{drawn} in {:?}",
            report.written
        );
    }
    let chains = dir.path().join("chains.png");
    let (ok, out, err) = intruder_said(&[
        "snapshot",
        run_dir.to_str().unwrap(),
        "--forces",
        "--out",
        chains.to_str().unwrap(),
    ]);
    assert!(ok && chains.is_file(), "{out}{err}");
    let vtk = dir.path().join("vtk");
    let (ok, out, err) = intruder_said(&[
        "export",
        run_dir.to_str().unwrap(),
        "--vtk",
        "--out",
        vtk.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(ok && vtk.join("run.pvd").is_file(), "{out}{err}");
    assert!(vtk.join("contacts.pvd").is_file(), "{out}{err}");
    // As a reference for `compare`, the DEM run is described by its own contact model, time
    // step and rule of rest, not by the rapier solver of the scene it was exported from.
    let ensemble = dir.path().join("dem-ensemble");
    for seed in ["seed-1", "seed-2"] {
        copy_dir(&run_dir, &ensemble.join(seed));
    }
    let (ok, out, err) = intruder_said(&[
        "compare",
        "--reference",
        ensemble.to_str().unwrap(),
        ensemble.to_str().unwrap(),
        "--out",
        dir.path().join("compare").to_str().unwrap(),
    ]);
    assert!(ok, "{out}{err}");
    for row in [
        "tip load, mean (m_g g)",
        "force decay beta",
        "K = sigma_xx / sigma_yy (bulk), state 0",
        "K = sigma_xx / sigma_yy (bulk), last state",
        "sliding share",
        "coordination Z, state 0",
    ] {
        let line = out
            .lines()
            .find(|l| l.starts_with(row))
            .unwrap_or_else(|| panic!("no row {row} in {out}"));
        assert!(
            !line[row.len()..].trim().starts_with('-'),
            "the DEM's forces give {row}: {line}"
        );
    }
    let reference = out
        .lines()
        .find(|l| l.starts_with("reference: "))
        .unwrap_or_else(|| panic!("no reference line in {out}"));
    assert!(
        reference.starts_with(&format!(
            "reference: LAMMPS {version}, pair gran/hooke/history, dt "
        )) && reference.contains(" µs against a contact time of ")
            && reference.contains(&format!(
                "rest below {} d_g/s for {:.2} ms",
                settings.sleep_velocity,
                settings.sleep_time * 1e3
            )),
        "{reference}"
    );
    // A finished run is not overwritten unasked.
    let (code, said) = driver(&deck, &run_dir, &["--steps", "3"]);
    assert_eq!(code, Some(1), "{said}");
    assert!(
        said.contains("a finished run is already there; pass --force"),
        "{said}"
    );
    // A DEM run is no state 0 for another export.
    let (ok, _, err) = intruder_said(&[
        "export",
        scene_path.to_str().unwrap(),
        "--lammps",
        "--state0",
        run_dir.to_str().unwrap(),
        "--out",
        dir.path().join("again").to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("not a simulated run"), "{err}");
}

/// The DEM run's forces: a network at every rest state, whose loads are those of
/// `forces.csv` (made by the driver as the project makes them, with the DEM's own Coulomb
/// coefficients), which obeys Coulomb, balances each disc's weight within what the rule of
/// rest leaves, and whose supports carry the pile's weight.
fn assert_dem_forces(run: &RecordedRun, scene: &Scene, mu: f64, mu_w: f64) {
    use intruder::analysis::forces::loads;
    use intruder::output::contacts::body;
    let recorded = run.forces.as_ref().expect("the DEM run records its forces");
    let lids = scene.lids.count;
    let particle = |id: i32| id >= 0 || body::lid_index(id).is_some();
    let mu_of = |a: i32, b: i32| if particle(a) && particle(b) { mu } else { mu_w };
    let d = scene.discs.small_diameter;
    let discs_weight: f64 = run.radii.iter().map(|&r| loads::disc_weight(r, d)).sum();
    let lids_weight = scene.lids.weight * discs_weight;
    let mut residuals = Vec::new();
    for (k, loads) in recorded.loads.iter().enumerate() {
        let net = recorded.networks.state(k);
        assert!(
            net.len() > run.info.discs,
            "state {k}: {} contacts",
            net.len()
        );
        let cap_centre_y = run.steps[k].tip_y - scene.intruder.width / 2.0;
        let again = loads::loads(k, net, lids, cap_centre_y, mu_of);
        assert_eq!(again.contacts, loads.contacts, "state {k}");
        let pairs = [
            (again.at_coulomb_limit, loads.at_coulomb_limit),
            (again.intruder[1], loads.intruder[1]),
            (again.tip[1], loads.tip[1]),
            (again.floor[0], loads.floor[0]),
            (again.left_wall[1], loads.left_wall[1]),
            (again.right_wall[0], loads.right_wall[0]),
        ];
        for (a, b) in pairs
            .into_iter()
            .chain(again.lids.iter().copied().zip(loads.lids.iter().copied()))
        {
            assert!(
                (a - b).abs() <= 1e-6 * (1.0 + b.abs()),
                "state {k}: {a} against forces.csv's {b}"
            );
        }
        for c in net {
            let r = loads::coulomb_ratio(c, mu_of);
            assert!(r <= 1.0 + 1e-4, "state {k}: {c:?} beyond Coulomb ({r})");
        }
        let held = loads.floor[0] + loads.left_wall[1] + loads.right_wall[1] - loads.intruder[1];
        let pile = discs_weight + lids_weight;
        assert!(
            (held / pile - 1.0).abs() < 0.1,
            "state {k}: the supports carry {held} of {pile}"
        );
        let on_lids: f64 = loads.lids.iter().sum();
        assert!(
            (on_lids / lids_weight - 1.0).abs() < 0.1,
            "state {k}: the lids are held up by {on_lids} of {lids_weight}"
        );
        residuals.extend(loads::balance_residuals(net, &run.radii, d));
    }
    residuals.sort_by(f64::total_cmp);
    let median = loads::quantile(&residuals, 0.5).unwrap();
    let p99 = loads::quantile(&residuals, 0.99).unwrap();
    assert!(
        median < 0.1 && p99 < 0.5,
        "balance: median {median}, p99 {p99}"
    );
}

/// A run stopped after a checkpoint (as a kill leaves it) continues from there with the
/// same command and ends with every state, the stopped run's states unchanged.
#[test]
fn a_stopped_dem_run_resumes_from_its_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let (_, scene_path) = scene_in(dir.path());
    let deck = dir.path().join("deck");
    export(&scene_path, &deck, &["--no-packing-cache"]);
    let run_dir = dir.path().join("dem");
    let (code, said) = driver(&deck, &run_dir, &["--steps", "3", "--stop-after", "1"]);
    assert_eq!(code, Some(3), "{said}");
    assert!(run_dir.join("checkpoint.json").is_file());
    assert!(
        !run_dir.join("run.ron").exists(),
        "a stopped run is not finished"
    );
    let checkpoint = std::fs::read_to_string(run_dir.join("checkpoint.json")).unwrap();
    let (code, said) = driver(&deck, &run_dir, &["--steps", "3"]);
    assert_eq!(code, Some(0), "{said}");
    assert!(said.contains("resumed from state 1"), "{said}");
    let run = RecordedRun::load(&run_dir).unwrap();
    assert_eq!(run.positions.len(), 4);
    assert!(run.steps.iter().all(|r| r.settled));
    assert!(
        !run_dir.join("checkpoint.json").exists(),
        "the checkpoint goes once the run is finished"
    );
    // The rows of states 0 and 1 are the checkpoint's.
    let rows = &checkpoint[checkpoint.find("\"rows\"").unwrap()..];
    let first_substeps = format!("\"substeps\": {}", run.steps[1].substeps);
    assert!(rows.contains(&first_substeps), "{first_substeps} in {rows}");
}

/// Runs the deck halfway through the tip's first move and prints the bar's total normal
/// force on the discs touching its sides and its total friction on them along `y`
/// (`m_g g`), from the intruder's wall fixes.
const BAR_DRAG: &str = r#"
import json, os, sys
sys.path.insert(0, "dem")
import driver
driver.ensure_mpi_library_path()
import numpy as np
from lammps import lammps, LMP_STYLE_ATOM, LMP_TYPE_ARRAY
export = sys.argv[1]
p = json.load(open(os.path.join(export, "dem.json")))
os.chdir(export)
lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
lmp.file(p["deck"])
n = p["move_steps"]
lmp.command(f'variable tip_y equal "-{p["step"]!r}*ternary(step<{n},step/{n},1)"')
lmp.command(f"run {n // 2}")
r = p["intruder_width"] / 2
normal = friction = 0.0
for fix in ("intruder_bar", "intruder_tip"):
    a = np.asarray(lmp.numpy.extract_fix(fix, LMP_STYLE_ATOM, LMP_TYPE_ARRAY))
    side = (a[:, 0] > 0) & (np.abs(np.abs(a[:, 4]) - r) < 1e-9)
    normal += np.abs(a[side, 1]).sum()
    friction += a[side, 2].sum()
print(normal / p["weight_unit"], friction / p["weight_unit"])
"#;

/// While the intruder is withdrawn its bar slides down past the discs beside it, so their
/// contacts slide and the bar's friction drags them down at the Coulomb limit: `-mu_w`
/// times the normal force. (A wall fix over an intersection of moving regions moves with
/// zero velocity in LAMMPS's contact law, and its friction on them pointed up.)
#[test]
fn the_withdrawn_bar_drags_the_discs_beside_it_at_the_coulomb_limit() {
    let dir = tempfile::tempdir().unwrap();
    let (scene, scene_path) = scene_in(dir.path());
    let deck = dir.path().join("deck");
    export(&scene_path, &deck, &["--no-packing-cache"]);
    let script = dir.path().join("bar_drag.py");
    std::fs::write(&script, BAR_DRAG).unwrap();
    let out = Command::new(dem_python())
        .current_dir(ROOT)
        .arg(&script)
        .arg(&deck)
        .output()
        .expect("python starts");
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{said}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Vec<f64> = said
        .split_whitespace()
        .map(|w| w.parse().unwrap())
        .collect();
    let (normal, friction) = (v[0], v[1]);
    let mu_w = scene.material.wall_friction;
    assert!(normal > 10.0, "the discs press on the bar: {normal} m_g g");
    assert!(
        (friction + mu_w * normal).abs() <= 0.01 * mu_w * normal,
        "friction {friction} m_g g on the discs against -mu_w f_n = {}",
        -mu_w * normal
    );
}
