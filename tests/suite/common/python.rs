//! The pinned Python environment of `dem/requirements.txt` (LAMMPS for the DEM yardstick,
//! numpy and matplotlib for the Python reader of `docs/python.md`), made by the tests that
//! need it on first use.
//!
//! It lives in `<repo>/.venv-dem`, which git ignores and where the README's DEM commands
//! find it. Test processes share one copy: the first one to need it makes it while holding
//! a file lock, the others wait for the lock and find it made. A copy of the requirements
//! inside the environment, written last, says which requirements it holds: when
//! `dem/requirements.txt` changes, or a make was interrupted before that copy was written,
//! the environment is made again. `$INTRUDER_DEM_PYTHON`, when set, names a Python to use
//! instead, taken as it is.

use super::ROOT;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// What a machine without a usable `python3` needs, for the failure messages.
const INSTALL: &str = "install Python 3 with its venv module (Debian and Ubuntu: \
                       `apt-get install python3 python3-venv`; elsewhere python.org's installer), \
                       or point INTRUDER_DEM_PYTHON at the python of an environment made from \
                       dem/requirements.txt";

/// The Python of the pinned environment, made on first use.
pub fn pinned_python() -> PathBuf {
    static PYTHON: OnceLock<PathBuf> = OnceLock::new();
    PYTHON.get_or_init(make).clone()
}

fn make() -> PathBuf {
    if let Some(path) = std::env::var_os("INTRUDER_DEM_PYTHON").map(PathBuf::from) {
        assert!(
            path.is_file(),
            "INTRUDER_DEM_PYTHON names {}, which is not a file",
            path.display()
        );
        return path;
    }
    let root = Path::new(ROOT);
    make_with(
        "python3",
        &root.join(".venv-dem"),
        &root.join("dem/requirements.txt"),
    )
}

/// Makes the environment `venv` from `requirements` with the Python named `python3`,
/// unless it already holds them, and returns its python.
pub fn make_with(python3: &str, venv: &Path, requirements: &Path) -> PathBuf {
    let python = venv.join("bin/python");
    let stamp = venv.join("requirements.txt");
    let wanted = std::fs::read(requirements)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", requirements.display()));

    // The lock sits in Cargo's target folder, which a clean checkout ignores too.
    let lock_path = Path::new(env!("CARGO_TARGET_TMPDIR")).join("venv-dem.lock");
    let lock = std::fs::File::create(&lock_path)
        .unwrap_or_else(|e| panic!("cannot create the lock {}: {e}", lock_path.display()));
    lock.lock()
        .unwrap_or_else(|e| panic!("cannot take the lock {}: {e}", lock_path.display()));

    let made = std::fs::read(&stamp).is_ok_and(|s| s == wanted) && python.is_file();
    if !made {
        eprintln!(
            "making the pinned Python environment {} from {} (once; a few minutes)",
            venv.display(),
            requirements.display()
        );
        match Command::new(python3).arg("--version").output() {
            Ok(out) if out.status.success() => {}
            _ => panic!(
                "the tests of the DEM yardstick and of docs/python.md need {python3}, which \
                 is not on PATH: {INSTALL}"
            ),
        }
        if venv.exists() {
            std::fs::remove_dir_all(venv)
                .unwrap_or_else(|e| panic!("cannot remove the old {}: {e}", venv.display()));
        }
        run(
            Command::new(python3).args(["-m", "venv"]).arg(venv),
            &format!("{python3} -m venv"),
        );
        run(
            Command::new(&python)
                .args([
                    "-m",
                    "pip",
                    "install",
                    "--quiet",
                    "--disable-pip-version-check",
                    "-r",
                ])
                .arg(requirements),
            &format!("pip install -r {}", requirements.display()),
        );
        std::fs::write(&stamp, &wanted)
            .unwrap_or_else(|e| panic!("cannot write {}: {e}", stamp.display()));
    }
    drop(lock);
    python
}

/// Runs a step of the make, failing with what it said.
fn run(command: &mut Command, what: &str) {
    let out = command
        .output()
        .unwrap_or_else(|e| panic!("{what} did not start ({e}): {INSTALL}"));
    assert!(
        out.status.success(),
        "{what} failed ({}):\n{}{}\n{INSTALL}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
