//! Reads the versions of the engine and of the random-number generator from Cargo.lock, so
//! that a run's record and the packing cache's key say what made them without repeating the
//! pins by hand: `RAPIER2D_VERSION` and `RAND_VERSION` for `env!`.

use std::path::Path;

/// The version of the dependency `name` of this package in the lock file's text: the one
/// named in the package's own dependency list (`"name x.y.z"` when several versions are
/// locked), else the only locked package of that name.
fn locked_version(lock: &str, name: &str) -> Option<String> {
    let packages: Vec<&str> = lock.split("[[package]]").collect();
    let field = |p: &str, key: &str| {
        p.lines()
            .find_map(|l| l.strip_prefix(&format!("{key} = \"")))
            .map(|v| v.trim_end_matches('"').to_string())
    };
    let own = packages
        .iter()
        .find(|p| field(p, "name").as_deref() == Some(env!("CARGO_PKG_NAME")))?;
    let listed = own
        .lines()
        .map(|l| l.trim().trim_matches(|c| c == '"' || c == ','))
        .find(|l| *l == name || l.starts_with(&format!("{name} ")))?;
    if let Some((_, version)) = listed.split_once(' ') {
        return Some(version.to_string());
    }
    let versions: Vec<String> = packages
        .iter()
        .filter(|p| field(p, "name").as_deref() == Some(name))
        .filter_map(|p| field(p, "version"))
        .collect();
    (versions.len() == 1).then(|| versions[0].clone())
}

fn main() {
    let lock_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.lock");
    println!("cargo:rerun-if-changed=Cargo.lock");
    let lock = std::fs::read_to_string(&lock_path).unwrap_or_default();
    for (name, var) in [("rapier2d", "RAPIER2D_VERSION"), ("rand", "RAND_VERSION")] {
        let version = locked_version(&lock, name).unwrap_or_else(|| "unknown".to_string());
        println!("cargo:rustc-env={var}={version}");
    }
}
