//! `intruder new`: a commented scene template that `check` accepts.

use super::CliError;
use crate::input::scene::Scene;
use crate::input::template::template;
use crate::output::run_folder::write_atomic;
use clap::Args;
use std::io::Write;
use std::path::PathBuf;

/// The options of `intruder new`.
#[derive(Debug, Args)]
pub struct NewArgs {
    /// Where to write it.
    path: PathBuf,
    /// Intruder width D, d_g.
    #[arg(long, default_value_t = 10.0)]
    width: f64,
    /// Overwrite an existing file.
    #[arg(long)]
    force: bool,
}

/// Runs `intruder new`.
pub fn execute(args: NewArgs) -> Result<(), CliError> {
    let NewArgs { path, width, force } = args;
    if path.exists() && !force {
        return Err(CliError::Exists(path));
    }
    let name = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("scene")
        .to_string();
    let text = template(&name, width);
    // Refuse to write a template that would not pass `check` (e.g. a width too large).
    Scene::parse(&text, &path)?;
    write_atomic(&path, |w| w.write_all(text.as_bytes()))?;
    println!(
        "{}: scene template written (D = {width} d_g)",
        path.display()
    );
    Ok(())
}
