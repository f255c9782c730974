//! The recorded forces against the physics, on the small scene: at rest every disc's
//! contacts balance its weight, the supports carry the weight of the discs and lids, the
//! lids are held up by their own weight's worth, and no contact breaks Coulomb's law. And
//! the force files as a user meets them: `--contacts ends|none`, recording that leaves the
//! run unchanged, folders without force files, damaged force files.

use crate::common;

use common::{small, small_run};
use intruder::analysis::forces::loads::{
    balance_residuals, coulomb_ratio, disc_weight, friction_between, loads, net_forces, quantile,
    AT_LIMIT,
};
use intruder::output::contacts::{files as force_files, ContactsKept};
use intruder::output::run_folder::{files, RecordedRun};
use intruder::sim::run_state::RunOptions;
use intruder::sim::withdrawal::run;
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

/// A copy of the small run without its force files and without `contacts` in its run.ron:
/// a run folder as written before forces were recorded.
fn folder_without_forces(to: &Path) {
    let from = &small_run().run_dir;
    std::fs::create_dir_all(to).unwrap();
    for f in files::ALL {
        std::fs::copy(from.join(f), to.join(f)).unwrap();
    }
    let ron = std::fs::read_to_string(to.join(files::RUN)).unwrap();
    let ron: String = ron
        .lines()
        .filter(|l| !l.trim_start().starts_with("contacts:"))
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(to.join(files::RUN), ron).unwrap();
}

#[test]
fn the_vertical_stress_of_each_slice_carries_the_weight_above_it() {
    // Love-Weber's sigma_yy, averaged over a horizontal slice of the whole width, times the
    // width, is the weight above the slice's middle (lids and discs) less what the walls and
    // the intruder hold up above it through their contacts: a second way of measuring the
    // same load, from the weights and the boundaries' forces alone.
    use intruder::output::contacts::body;
    let run = &small_run().run;
    let f = intruder::analysis::forces::statistics::run_forces(run).expect("forces");
    let s = &run.info.scene;
    let d = s.discs.small_diameter;
    let weights: Vec<f64> = run.radii.iter().map(|&r| disc_weight(r, d)).collect();
    let total: f64 = weights.iter().sum();
    let lids = s.lids.weight * total;
    let top = intruder::analysis::packing::structure::cell_of(run, 0).top_y;
    let network = run.forces.as_ref().unwrap().networks.state(0);
    let mut worst = 0.0f64;
    // The inner slices: the top one straddles the lids' contacts, the bottom one the
    // floor's, where a disc's stress moment is split between two slices.
    for slice in &f.slices[1..f.slices.len() - 1] {
        let y = top - slice[0];
        let above: f64 = run.positions[0]
            .iter()
            .zip(&weights)
            .filter(|(p, _)| p[1] as f64 > y)
            .map(|(_, w)| w)
            .sum();
        let held: f64 = network
            .iter()
            .filter(|c| c.point[1] as f64 > y)
            .filter(|c| [body::LEFT_WALL, body::RIGHT_WALL, body::INTRUDER].contains(&c.a))
            .map(|c| c.force_on(c.b)[1])
            .chain(
                network
                    .iter()
                    .filter(|c| c.point[1] as f64 > y)
                    .filter(|c| [body::LEFT_WALL, body::RIGHT_WALL, body::INTRUDER].contains(&c.b))
                    .map(|c| c.force_on(c.a)[1]),
            )
            .sum();
        let expected = (lids + above - held) / s.cell.width;
        eprintln!(
            "depth {:.0}: sigma_yy {:.2}, (weight above - held by walls and intruder) / width {expected:.2}",
            slice[0], slice[1]
        );
        worst = worst.max((slice[1] - expected).abs() / expected);
    }
    eprintln!("slice stress against the load above it: worst relative difference {worst:.3}");
    assert!(worst < 0.1, "{worst}");
}

#[test]
fn figures_report_the_forces_and_draw_them() {
    let s = small_run();
    let out = s.dir.path().join("force-figures");
    let report = common::figures_of(
        std::slice::from_ref(&s.run_dir),
        &out,
        common::analysis_options(),
    )
    .expect("figures");
    assert!(report.notes.is_empty(), "{:?}", report.notes);
    let w = &report.results.widths[0];
    let f = w.forces.as_ref().expect("force results");
    assert_eq!(f.runs, 1);
    // The balance of results.ron is the tests' own bound on the recorded networks.
    assert!(f.balance.median < BALANCE_MEDIAN, "{:?}", f.balance);
    assert!(f.balance.p99 < BALANCE_P99, "{:?}", f.balance);
    assert!(f.balance.supports_error < SUPPORTS, "{:?}", f.balance);
    assert!(
        f.force_decay.value > 0.3 && f.force_decay.value < 5.0,
        "{f:?}"
    );
    assert!(f.at_coulomb_limit.value > 0.0 && f.at_coulomb_limit.value < 0.5);
    assert_eq!(f.drop_correlation.len(), 7);
    // Janssen's fit and the direct ratio are both made (their agreement is a full-size
    // measurement: in this cell of 30 d_g the intruder of 5 holds much of the load, and the
    // pile is too shallow to tell the fit's top load from its K).
    let j = f.janssen.as_ref().expect("Janssen");
    eprintln!("{j:?}");
    assert!(j.k.value > 0.0 && j.k_direct.value > 0.0, "{j:?}");
    // The stress ratio of the last state too: a pile at rest carries both stresses, in a
    // ratio of order one.
    assert!(
        j.k_direct_last.value > 0.2 && j.k_direct_last.value < 1.5,
        "{j:?}"
    );
    let p = w.packing.as_ref().expect("packing results");
    assert!(p.contacts_from_forces);
    for st in [&p.initial, &p.last] {
        assert!(
            st.packing_fraction.value > 0.75 && st.packing_fraction.value < 0.91,
            "{st:?}"
        );
        assert!(
            st.coordination.value > 2.5 && st.coordination.value < 6.0,
            "{st:?}"
        );
    }
    for name in [
        "force_pdf.png",
        "force_pdf.csv",
        "janssen.png",
        "janssen.csv",
        "pressure_axis.png",
        "intruder_load_D5.png",
        "intruder_load_D5.csv",
        "stress_yy_D5.png",
        "stress_xx_D5.png",
        "stress_xy_D5.png",
        "stress_map_D5.csv",
        "packing_fraction_D5_initial.png",
        "coordination_D5_last.png",
        "structure_map_D5.csv",
    ] {
        assert!(out.join(name).is_file(), "{name} not written");
    }
    // The load table holds every state of the run, with N_A of the step into it.
    let text = std::fs::read_to_string(out.join("intruder_load_D5.csv")).unwrap();
    assert_eq!(text.lines().count(), 1 + s.run.info.states);
}

#[test]
fn runs_without_forces_leave_the_force_figures_out_saying_why() {
    let tmp = tempfile::tempdir().unwrap();
    let old = tmp.path().join("old");
    folder_without_forces(&old);
    let out = tmp.path().join("figures");
    let report = common::figures_of(std::slice::from_ref(&old), &out, common::analysis_options())
        .expect("figures");
    assert_eq!(report.notes.len(), 1, "{:?}", report.notes);
    assert!(
        report.notes[0].contains("no run has force files"),
        "{:?}",
        report.notes
    );
    let w = &report.results.widths[0];
    assert!(w.forces.is_none());
    // The packing is still measured, its contacts from gaps.
    let p = w.packing.as_ref().expect("packing from positions");
    assert!(!p.contacts_from_forces);
    assert!(!out.join("force_pdf.png").exists());
    assert!(!out.join("janssen.png").exists());
    // Through the command line: one line, and success.
    let (ok, stdout, stderr) = common::intruder_said(&[
        "figures",
        old.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(ok, "{stderr}");
    assert_eq!(stdout.matches("left out:").count(), 1, "{stdout}");
}

#[test]
fn contacts_from_gaps_agree_with_the_recorded_network() {
    // Two ways of counting a disc's contacts: the force-carrying contacts of the engine,
    // and the pairs closer than the gap tolerance.
    use intruder::analysis::packing::state::{
        contacts_from_gaps, contacts_from_network, structure, BulkRegion, CoveredPoints,
        CONTACT_GAP, SAMPLE_SPACING,
    };
    let run = &small_run().run;
    let k = run.info.states - 1;
    let cell = intruder::analysis::packing::structure::cell_of(run, k);
    let region = BulkRegion::of(cell);
    let p = &run.positions[k];
    let cov = CoveredPoints::new(&cell, p, &run.radii, SAMPLE_SPACING);
    let forces = run.forces.as_ref().unwrap();
    let by_force = structure(
        &region,
        p,
        &contacts_from_network(forces.networks.state(k), p.len()),
        &cov,
    );
    let by_gap = structure(
        &region,
        p,
        &contacts_from_gaps(p, &run.radii, CONTACT_GAP),
        &cov,
    );
    eprintln!(
        "Z from forces {:.3}, from gaps {:.3}",
        by_force.coordination, by_gap.coordination
    );
    // The count grows with the gap without a plateau (the table of CONTACT_GAP).
    for g in [1e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2] {
        let z = structure(&region, p, &contacts_from_gaps(p, &run.radii, g), &cov);
        eprintln!("gap {g}: Z {:.3}", z.coordination);
    }
    assert!(
        (by_force.coordination - by_gap.coordination).abs() < 0.12,
        "{by_force:?} against {by_gap:?}"
    );
    assert_eq!(by_force.packing_fraction, by_gap.packing_fraction);
}

#[test]
fn snapshot_forces_needs_a_network_and_says_so_naming_the_run() {
    let tmp = tempfile::tempdir().unwrap();
    let old = tmp.path().join("old");
    folder_without_forces(&old);
    let (ok, _, stderr) = common::intruder_said(&[
        "snapshot",
        old.to_str().unwrap(),
        "--forces",
        "--out",
        tmp.path().join("s.png").to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        stderr.contains(old.to_str().unwrap()) && stderr.contains("no contact forces"),
        "{stderr}"
    );
    assert!(!tmp.path().join("s.png").exists());
    // A run that kept the ends only: the states between have no network.
    let ends = short_run(&tmp.path().join("ends"), ContactsKept::Ends);
    let (ok, _, stderr) = common::intruder_said(&[
        "snapshot",
        ends.folder.dir.to_str().unwrap(),
        "--forces",
        "--state",
        "1",
        "--out",
        tmp.path().join("e.png").to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        stderr.contains("state 1") && stderr.contains("--contacts ends"),
        "{stderr}"
    );
    // The last state has it: the chains are drawn, darker than the discs without them.
    let with = tmp.path().join("with.png");
    let without = tmp.path().join("without.png");
    for (path, forces) in [(&with, true), (&without, false)] {
        let mut args = vec![
            "snapshot",
            ends.folder.dir.to_str().unwrap(),
            "--zoom",
            "--out",
            path.to_str().unwrap(),
        ];
        if forces {
            args.push("--forces");
        }
        let (ok, _, stderr) = common::intruder_said(&args);
        assert!(ok, "{stderr}");
    }
    let dark = |p: &Path| {
        image::open(p)
            .unwrap()
            .to_rgb8()
            .pixels()
            .filter(|px| px.0.iter().all(|&c| c < 40))
            .count()
    };
    assert!(
        dark(&with) > 2 * dark(&without),
        "{} {}",
        dark(&with),
        dark(&without)
    );
}

#[test]
fn the_vtk_export_writes_each_network_as_lines_with_its_forces() {
    let tmp = tempfile::tempdir().unwrap();
    let ends = short_run(&tmp.path().join("ends"), ContactsKept::Ends);
    let out = tmp.path().join("vtk");
    let export = intruder::render::export_vtk(
        &ends,
        Some(&out),
        intruder::output::progress::Progress::Quiet,
    )
    .unwrap();
    let collection = std::fs::read_to_string(export.contacts.expect("contacts")).unwrap();
    // States 0 and 3 kept their networks, and only they are listed.
    assert_eq!(collection.matches("<DataSet").count(), 2, "{collection}");
    let forces = ends.forces.as_ref().unwrap();
    for k in [0, 3] {
        let text =
            std::fs::read_to_string(out.join(intruder::render::vtk_contacts_file(k))).unwrap();
        let n = forces.networks.state(k).len();
        assert!(
            text.contains(&format!(r#"NumberOfLines="{n}""#))
                && text.contains(&format!(r#"NumberOfPoints="{}""#, 2 * n)),
            "state {k}"
        );
        // The normal forces, in the order of the network.
        let start = text.find(r#"Name="normal_force""#).unwrap();
        let body = &text[start..];
        let values: Vec<f32> = body
            .lines()
            .skip(1)
            .take(n)
            .map(|l| l.trim().parse().unwrap())
            .collect();
        let recorded: Vec<f32> = forces
            .networks
            .state(k)
            .iter()
            .map(|c| c.normal_force)
            .collect();
        assert_eq!(values, recorded, "state {k}");
    }
    assert!(!out.join(intruder::render::vtk_contacts_file(1)).exists());
}

#[test]
fn animate_forces_draws_every_frame_with_its_network() {
    let tmp = tempfile::tempdir().unwrap();
    let all = short_run(&tmp.path().join("all"), ContactsKept::All);
    let path = tmp.path().join("chains.gif");
    let picture = intruder::render::animate(
        &all,
        &intruder::render::AnimateOptions {
            out: Some(path.clone()),
            view: intruder::render::View {
                zoom: true,
                forces: true,
                ..Default::default()
            },
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(picture.states, vec![0, 1, 2, 3]);
    assert!(path.is_file());
    // With the ends only, the frames between have no network: refused, naming the state.
    let ends = short_run(&tmp.path().join("ends"), ContactsKept::Ends);
    let err = intruder::render::animate(
        &ends,
        &intruder::render::AnimateOptions {
            out: Some(tmp.path().join("ends.gif")),
            view: intruder::render::View {
                forces: true,
                ..Default::default()
            },
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("state 1") && err.contains("--contacts ends"),
        "{err}"
    );
    assert!(!tmp.path().join("ends.gif").exists());
}
