//! `docs/python.md`'s script, run as written in the pinned Python environment against a run
//! of the small scene and the figures of two: it reads every file it shows, prints what
//! the Rust side recorded, and draws its figure.

use crate::common;

use common::{analysis_options, figures_of, python::pinned_python, small_run, small_seeds};
use std::process::Command;

/// The Python blocks of `docs/python.md`, in order, as one script.
fn script() -> String {
    let doc =
        std::fs::read_to_string(std::path::Path::new(common::ROOT).join("docs/python.md")).unwrap();
    let mut code = String::new();
    let mut inside = false;
    for line in doc.lines() {
        if inside && line.trim_start().starts_with("```") {
            inside = false;
        } else if inside {
            code.push_str(line);
            code.push('\n');
        } else if line.trim_start() == "```python" {
            inside = true;
        }
    }
    assert!(!code.is_empty(), "docs/python.md has no python block");
    code
}

#[test]
fn the_python_reader_of_the_docs_reads_a_run_and_the_results() {
    let python = pinned_python();
    let run = small_run();
    let figures = tempfile::tempdir().unwrap();
    let report = figures_of(
        &[small_seeds().root.path().to_owned()],
        figures.path(),
        analysis_options(),
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let script_path = dir.path().join("read.py");
    std::fs::write(&script_path, script()).unwrap();
    let png = dir.path().join("n_a.png");
    let out = Command::new(&python)
        .arg(&script_path)
        .env("RUN", &run.run_dir)
        .env("FIGURES", figures.path())
        .env("OUT", &png)
        .env("MPLCONFIGDIR", dir.path())
        .output()
        .unwrap();
    let said = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{said}");

    let rec = &run.run;
    let states = rec.positions.len();
    let discs = rec.radii.len();
    assert!(
        said.contains(&format!(
            "run: {states} states of {discs} discs, D = 5.0, seed 1"
        )),
        "{said}"
    );
    assert!(
        said.contains(&format!(
            "positions ({states}, {discs}, 2), radii ({discs},)"
        )),
        "{said}"
    );
    let n_a: Vec<u32> = rec.steps.iter().map(|r| r.avalanche_size).collect();
    let largest = *n_a.iter().max().unwrap();
    let at = n_a.iter().position(|&n| n == largest).unwrap();
    assert!(
        said.contains(&format!("largest avalanche: N_A = {largest} at step {at}")),
        "{said}"
    );
    let w = &report.results.widths[0];
    assert!(
        said.contains(&format!(
            "D = 5.0: 2 runs, gamma_0 = {:.4}, D_p = {:.4} d_g",
            w.gamma_0.value, w.d_p.value
        )),
        "{said}"
    );
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "the figure is a PNG");
    let picture = image::load_from_memory(&bytes).unwrap();
    assert_eq!((picture.width(), picture.height()), (840, 420));
}

/// Without python3 the tests that need the environment fail, saying what to install.
#[test]
fn without_python3_the_environment_is_refused_saying_what_to_install() {
    let dir = tempfile::tempdir().unwrap();
    let requirements = dir.path().join("requirements.txt");
    std::fs::write(&requirements, "numpy\n").unwrap();
    let venv = dir.path().join("venv");
    let failed = std::panic::catch_unwind(|| {
        common::python::make_with("python3-not-installed", &venv, &requirements)
    })
    .unwrap_err();
    let said = failed.downcast_ref::<String>().cloned().unwrap_or_default();
    assert!(
        said.contains("python3-not-installed, which is not on PATH"),
        "{said}"
    );
    assert!(
        said.contains("apt-get install python3 python3-venv"),
        "{said}"
    );
    assert!(!venv.exists(), "nothing made");
}

/// A made environment is made again when the requirements change, and not otherwise:
/// the copy of the requirements inside it says which it holds.
#[test]
fn the_environment_is_remade_exactly_when_the_requirements_change() {
    let dir = tempfile::tempdir().unwrap();
    let requirements = dir.path().join("requirements.txt");
    // No package to fetch: an environment of pip alone.
    std::fs::write(&requirements, "# nothing\n").unwrap();
    let venv = dir.path().join("venv");
    let python = common::python::make_with("python3", &venv, &requirements);
    assert!(python.is_file());
    let marker = venv.join("marker");
    std::fs::write(&marker, "").unwrap();
    common::python::make_with("python3", &venv, &requirements);
    assert!(marker.exists(), "the same requirements: kept");
    std::fs::write(&requirements, "# nothing, again\n").unwrap();
    common::python::make_with("python3", &venv, &requirements);
    assert!(!marker.exists(), "other requirements: made again");
    assert_eq!(
        std::fs::read_to_string(venv.join("requirements.txt")).unwrap(),
        "# nothing, again\n"
    );
}
