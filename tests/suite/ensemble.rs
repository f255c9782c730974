//! Ensembles, resuming and the packing cache, through the binary as a user runs them:
//! parallel runs equal serial ones, a run killed at any moment (kill -9, in the packing too)
//! resumes to the very bytes of an uninterrupted run, finished runs are skipped, and the
//! packing cache is reused exactly when the packing's physics is the same.

use crate::common;

use common::{intruder, positions, small, small_seeds};
use intruder::input::scene::Scene;
use intruder::output::contacts::files as force_files;
use intruder::output::run_folder::files;
use intruder::sim::checkpoint::{CHECKPOINT, CHECKPOINT_NETWORKS};
use intruder::sim::run_state::RunOptions;
use intruder::sim::withdrawal::run;
use std::path::{Path, PathBuf};
use std::process::Stdio;

/// Positions of an uninterrupted run of the small scene (seed 1 or 2), made in-process.
fn reference(seed: u64) -> Vec<u8> {
    positions(&small_seeds().runs[seed as usize - 1])
}

/// The bytes of every force file (the contact networks and forces.csv) of the run folder
/// `dir`, in the order of `force_files::ALL`.
fn forces(dir: &Path) -> Vec<Vec<u8>> {
    force_files::ALL
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}")))
        .collect()
}

/// The force files of an uninterrupted run of the small scene (seed 1 or 2).
fn reference_forces(seed: u64) -> Vec<Vec<u8>> {
    forces(&small_seeds().runs[seed as usize - 1])
}

/// `intruder run scenes/small.ron --no-figures --no-packing-cache ARGS --out OUT`, not yet
/// started: the runs of this file draw no figures and build every packing anew.
fn run_small(args: &[&str], out: &Path) -> std::process::Command {
    let mut c = intruder();
    c.args([
        "run",
        "scenes/small.ron",
        "--no-figures",
        "--no-packing-cache",
    ])
    .args(args)
    .arg("--out")
    .arg(out);
    c
}

#[test]
fn an_ensemble_runs_every_seed_in_parallel_as_it_would_alone() {
    let out = tempfile::tempdir().unwrap();
    let status = run_small(&["--seeds", "1..2", "--jobs", "2", "--quiet"], out.path())
        .status()
        .unwrap();
    assert!(status.success());
    for seed in [1, 2] {
        let d = out.path().join("small").join(format!("seed-{seed}"));
        assert_eq!(
            positions(&d),
            reference(seed),
            "seed {seed} differs from a lone run"
        );
        assert!(
            forces(&d) == reference_forces(seed),
            "seed {seed}'s forces differ"
        );
        assert!(
            !d.join(CHECKPOINT).exists(),
            "a finished run keeps no checkpoint"
        );
    }
    // Running it again with --resume skips both, touching nothing.
    let before = positions(&out.path().join("small/seed-1"));
    let o = run_small(&["--seeds", "1..2", "--resume", "--quiet"], out.path())
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("already finished"));
    assert_eq!(before, positions(&out.path().join("small/seed-1")));
}

/// Starts a run in a child process logging one line per step, and kills it with SIGKILL
/// as soon as it prints a line for which `now(line)` holds and `also(dir)` holds.
fn kill_run_at(dir: &Path, now: impl Fn(&str) -> bool, also: impl Fn(&Path) -> bool) {
    use std::io::BufRead;
    let mut child = run_small(&["--log", "--checkpoint-interval", "0"], dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = std::io::BufReader::new(child.stderr.take().unwrap());
    for line in stderr.lines() {
        if now(&line.unwrap()) {
            break;
        }
    }
    // Polling a condition, not timing: the sleep only spares the CPU.
    while !also(dir) && child.try_wait().unwrap().is_none() {
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    child.kill().unwrap(); // SIGKILL on unix
    child.wait().unwrap();
}

fn resume(dir: &Path) -> String {
    let o = run_small(&["--resume", "--quiet"], dir).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn a_run_killed_during_the_withdrawal_resumes_to_identical_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    // Killed as step 20 ends, before its state reaches the disk: the checkpoint of
    // state 19 (or one just before) is what it resumes from.
    kill_run_at(&dir, |l| l.starts_with("step 20/"), |_| true);
    assert!(
        !dir.join(files::RUN).exists(),
        "the run finished before it was killed"
    );
    let stdout = resume(&dir);
    let from: usize = stdout
        .lines()
        .find_map(|l| l.strip_prefix("resumed:    from state "))
        .expect("the run resumed from a checkpoint")
        .trim()
        .parse()
        .unwrap();
    assert!(from > 0, "{stdout}");
    assert_eq!(positions(&dir), reference(1));
    // The contact networks and loads too: the checkpoint carried those of the states
    // before it.
    assert!(
        forces(&dir) == reference_forces(1),
        "the resumed run's force files differ from an uninterrupted run's"
    );
}

#[test]
fn a_run_killed_during_the_packing_resumes_to_identical_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    // Killed once the run folder exists, the packing under way (its line comes when the
    // packing is done).
    kill_run_at(&dir, |l| l.starts_with("small:"), |d| d.exists());
    assert!(!dir.join(CHECKPOINT).exists(), "killed after the packing");
    resume(&dir);
    assert_eq!(positions(&dir), reference(1));
    assert!(forces(&dir) == reference_forces(1));
}

fn cached_run(cache: &Path, scene: &Scene, dir: PathBuf) -> Vec<u8> {
    run(
        scene,
        &RunOptions {
            packing_cache: Some(cache.to_owned()),
            ..RunOptions::new(&dir)
        },
    )
    .unwrap();
    positions(&dir)
}

fn cache_entries(cache: &Path) -> usize {
    std::fs::read_dir(cache).map_or(0, |d| d.count())
}

#[test]
fn the_packing_cache_is_reused_only_for_the_same_packing() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("packings");
    let scene = small();
    // Built and stored; the run is the same as without a cache.
    assert_eq!(
        cached_run(&cache, &scene, tmp.path().join("a")),
        reference(1)
    );
    assert_eq!(cache_entries(&cache), 1);
    // Read back: still the same run, bit for bit.
    assert_eq!(
        cached_run(&cache, &scene, tmp.path().join("b")),
        reference(1)
    );
    // Fewer steps and another step bound use the same packing...
    let shorter = Scene {
        intruder: intruder::input::scene::Intruder {
            steps: 4,
            ..scene.intruder.clone()
        },
        solver: intruder::input::scene::Solver {
            max_substeps: 3000,
            ..scene.solver.clone()
        },
        ..scene.clone()
    };
    cached_run(&cache, &shorter, tmp.path().join("c"));
    assert_eq!(cache_entries(&cache), 1);
    // ...while other friction or another seed never reuse a stale one.
    let rougher = Scene {
        material: intruder::input::scene::Material {
            friction: 0.3,
            ..scene.material.clone()
        },
        intruder: shorter.intruder.clone(),
        ..scene.clone()
    };
    cached_run(&cache, &rougher, tmp.path().join("d"));
    assert_eq!(cache_entries(&cache), 2);
    let other_seed = Scene {
        seed: 2,
        ..shorter.clone()
    };
    cached_run(&cache, &other_seed, tmp.path().join("e"));
    assert_eq!(cache_entries(&cache), 3);
}

#[test]
fn a_damaged_checkpoint_is_refused_as_corrupt_and_the_run_starts_afresh() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    kill_run_at(&dir, |l| l.starts_with("step 20/"), |_| true);
    let checkpoint = dir.join(CHECKPOINT);
    let mut bytes = std::fs::read(&checkpoint).unwrap();
    // One bit deep inside the saved engine state: the structure would still decode.
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x10;
    std::fs::write(&checkpoint, &bytes).unwrap();
    let o = run_small(&["--resume", "--quiet"], &dir).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains(&checkpoint.display().to_string()), "{err}");
    assert!(err.contains("corrupt"), "{err}");
    assert!(err.contains("with --force instead of --resume"), "{err}");
    // Cut short: said so, with the lengths.
    std::fs::write(&checkpoint, &bytes[..middle]).unwrap();
    let o = run_small(&["--resume", "--quiet"], &dir).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&format!("truncated: {middle} bytes")), "{err}");
    // Without either flag it is refused too: a checkpoint is never dropped unasked.
    let o = run_small(&["--quiet"], &dir).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("a checkpoint that cannot be read"), "{err}");
    // As the message says: with --force the run starts afresh, to the same end.
    let o = run_small(&["--force", "--quiet"], &dir).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(positions(&dir), reference(1));
}

#[test]
fn the_checkpoints_networks_file_is_cut_to_what_its_checkpoint_saved_and_refused_when_short() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    kill_run_at(&dir, |l| l.starts_with("step 20/"), |_| true);
    let networks = dir.join(CHECKPOINT_NETWORKS);
    let bytes = std::fs::read(&networks).unwrap();
    assert!(!bytes.is_empty(), "the checkpoint saved no networks");
    // Bytes beyond the checkpoint's share, as a kill during the next append leaves them:
    // cut off, and the run ends as an uninterrupted one.
    let mut longer = bytes.clone();
    longer.extend_from_slice(b"INTRNETW half an envelope");
    std::fs::write(&networks, &longer).unwrap();
    let saved = dir.with_extension("saved");
    copy_folder(&dir, &saved);
    resume(&dir);
    assert_eq!(positions(&dir), reference(1));
    assert!(forces(&dir) == reference_forces(1));
    assert!(!dir.join(CHECKPOINT_NETWORKS).exists());
    // Fewer bytes than the checkpoint's networks take: refused, naming the file.
    let short = saved.join(CHECKPOINT_NETWORKS);
    std::fs::write(&short, &bytes[..bytes.len() / 2]).unwrap();
    let o = run_small(&["--resume", "--quiet"], &saved)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains(&short.display().to_string()), "{err}");
    assert!(err.contains("truncated"), "{err}");
    assert!(err.contains("with --force instead of --resume"), "{err}");
}

/// An interrupted run's checkpoint is progress: `run` without `--resume` or `--force`
/// refuses to throw it away, saying which state it holds, and leaves it as it was; a
/// checkpoint of another seed is refused the same way. `--resume` then ends as an
/// uninterrupted run.
#[test]
fn a_checkpoint_is_kept_unless_resume_or_force_says_what_to_do_with_it() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    kill_run_at(&dir, |l| l.starts_with("step 20/"), |_| true);
    let checkpoint = dir.join(CHECKPOINT);
    let before = std::fs::read(&checkpoint).unwrap();
    let o = run_small(&["--quiet"], &dir).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "the checkpoint was dropped: {err}");
    assert!(
        err.contains(&checkpoint.display().to_string())
            && err.contains("interrupted run of this scene at state")
            && err.contains("of 48")
            && err.contains("--resume")
            && err.contains("--force"),
        "{err}"
    );
    assert_eq!(std::fs::read(&checkpoint).unwrap(), before);
    let o = run_small(&["--seed", "2", "--quiet"], &dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("of another scene (or seed)"), "{err}");
    assert_eq!(std::fs::read(&checkpoint).unwrap(), before);
    resume(&dir);
    assert_eq!(positions(&dir), reference(1));
}

fn copy_folder(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

#[test]
fn a_truncated_packing_cache_entry_is_named_and_rebuilt() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("packings");
    let run_cached = |dir: &Path| {
        intruder()
            .args([
                "run",
                "scenes/small.ron",
                "--no-figures",
                "--quiet",
                "--packings",
            ])
            .arg(&cache)
            .arg("--out")
            .arg(dir)
            .output()
            .unwrap()
    };
    assert!(run_cached(&tmp.path().join("a")).status.success());
    let entry = std::fs::read_dir(&cache)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let bytes = std::fs::read(&entry).unwrap();
    std::fs::write(&entry, &bytes[..bytes.len() / 3]).unwrap();
    let o = run_cached(&tmp.path().join("b"));
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    let lines: Vec<&str> = err.lines().filter(|l| l.contains("unreadable")).collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(lines[0].contains(&entry.display().to_string()), "{err}");
    assert!(
        lines[0].contains("truncated") && lines[0].contains("building"),
        "{err}"
    );
    assert_eq!(positions(&tmp.path().join("b")), reference(1));
    // Rebuilt whole: the next run reads it without a word.
    let o = run_cached(&tmp.path().join("c"));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("unreadable"));
}

/// The small scene whose two steps never rest (one substep each): its runs fail fast, once
/// the packing is made.
fn restless_scene(dir: &Path) -> PathBuf {
    let path = dir.join("restless.ron");
    std::fs::write(
        &path,
        "Scene(name: \"restless\", discs: (count: 500), cell: (width: 30.0, height: 30.0), \
         intruder: (width: 5.0, tip_height: 8.0, steps: 2), lids: (count: 2), \
         packing: (protocol: Rain), solver: (max_substeps: 1))",
    )
    .unwrap();
    path
}

/// With its output in a log (no terminal), an ensemble says how every run ended and why
/// each failure failed, one plain line a run, as `sweep` does; `--jobs` beyond the cores is
/// brought down to them, saying so.
#[test]
fn without_a_terminal_every_run_says_how_it_ended_and_why() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = restless_scene(tmp.path());
    let out = tmp.path().join("ens");
    let o = intruder()
        .arg("run")
        .arg(&scene)
        .args([
            "--seeds",
            "1..2",
            "--jobs",
            "100000",
            "--no-figures",
            "--no-packing-cache",
            "--out",
        ])
        .arg(&out)
        .stderr(Stdio::piped())
        .stdout(Stdio::piped())
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    assert!(
        err.contains(&format!("--jobs 100000: this machine has {cores} core"))
            && err.contains(&format!("running {cores} at a time")),
        "{err}"
    );
    for seed in [1, 2] {
        let dir = out.join(format!("restless/seed-{seed}"));
        let line = err
            .lines()
            .find(|l| l.starts_with("FAILED") && l.contains(&dir.display().to_string()))
            .unwrap_or_else(|| panic!("no line for seed {seed}:\n{err}"));
        assert!(line.contains("2 unsettled steps (allowed 0)"), "{line}");
    }
    // A sweep reports its runs the same way.
    let o = intruder()
        .arg("sweep")
        .arg(&scene)
        .args([
            "--set",
            "intruder.width=4",
            "--seeds",
            "1",
            "--bootstrap",
            "10",
            "--out",
        ])
        .arg(tmp.path().join("sweep"))
        .stderr(Stdio::piped())
        .stdout(Stdio::piped())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.lines()
            .any(|l| l.starts_with("FAILED") && l.contains("unsettled steps")),
        "{err}"
    );
}

/// A kill as the run's files are renamed into place leaves a temporary file; a kill while
/// the run's own figures are drawn leaves some of them and no report. `--resume` removes the
/// temporaries, draws what is missing, and leaves no `.lock` in a finished run.
#[test]
fn a_resume_finishes_what_a_kill_left_half_done() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let o = intruder()
        .args(["run", "scenes/small.ron", "--quiet", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        !dir.join(".lock").exists(),
        "a finished run keeps its .lock"
    );
    // What a kill leaves: a temporary beside radii.npy, the figures without their report.
    let leftover = dir.join(".radii.npy.Xy12Zq.npy");
    std::fs::write(&leftover, b"half").unwrap();
    let figures = dir.join("figures");
    let drawn = std::fs::read_dir(&figures).unwrap().count();
    std::fs::remove_file(figures.join("index.html")).unwrap();
    std::fs::remove_file(figures.join("profile_y3.png")).unwrap();
    let half_figure = figures.join(".profile_y3.png.Ab34Cd.png");
    std::fs::write(&half_figure, b"half").unwrap();
    let o = intruder()
        .args(["run", "scenes/small.ron", "--resume", "--quiet", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(said.contains("figures were incomplete"), "{said}");
    assert!(!leftover.exists() && !half_figure.exists());
    assert!(figures.join("index.html").is_file() && figures.join("profile_y3.png").is_file());
    assert_eq!(std::fs::read_dir(&figures).unwrap().count(), drawn);
    assert!(!dir.join(".lock").exists());
    // Finished and whole: nothing to do.
    let o = intruder()
        .args(["run", "scenes/small.ron", "--resume", "--quiet", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&o.stdout).contains("nothing to do"));
}

/// Every file a run writes is as readable as the umask allows, for colleagues on a cluster:
/// under umask 022 the run's files, its figures and the packing cache are readable by all.
#[cfg(unix)]
#[test]
fn a_runs_files_are_readable_as_the_umask_allows() {
    use std::os::unix::fs::PermissionsExt;
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("ens");
    let o = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!(
            "umask 022 && exec {} run scenes/small.ron --seeds 1 --quiet --out {}",
            env!("CARGO_BIN_EXE_intruder"),
            dir.display()
        ))
        .current_dir(common::ROOT)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    fn walk(d: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(d).unwrap().flatten() {
            if e.path().is_dir() {
                walk(&e.path(), out);
            } else {
                out.push(e.path());
            }
        }
    }
    let mut all = Vec::new();
    walk(&dir, &mut all);
    assert!(all.iter().any(|p| p.ends_with("index.html")));
    assert!(
        all.iter().any(|p| p.starts_with(dir.join("packings"))),
        "{all:?}"
    );
    for p in all {
        let mode = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o644, "{}: mode {mode:o}", p.display());
    }
}
