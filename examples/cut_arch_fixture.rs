//! Cuts the arch fixture of `tests/suite/arch_fixture.rs` out of a recorded run: the discs near
//! the intruder's column over a range of consecutive rest states.
//!
//! `cargo run --release --example cut_arch_fixture -- RUN FIRST LAST OUT`
//!
//! writes into `OUT` the positions (`positions.npy`, `[states, discs, 2]`) and radii
//! (`radii.npy`) of the discs that lie within `|x| <= 4.5` and `-12.5 <= y <= 2` `d_g` in
//! any of the states `FIRST..=LAST`, `discs.csv` (each kept disc's index in the run) and
//! `states.csv` (state, tip height, `N_A` of the step that led to it). The fixture committed
//! was cut from `intruder run scenes/d2.5.ron --seed 3`, states 66 to 123.

use intruder::output::run_folder::{RecordedRun, RunFolder};
use std::io::Write;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, run, first, last, out] = args.as_slice() else {
        return Err("usage: cut_arch_fixture RUN FIRST LAST OUT".into());
    };
    let run = RecordedRun::load(std::path::Path::new(run))?;
    let (first, last): (usize, usize) = (first.parse()?, last.parse()?);
    let states = &run.positions[first..=last];
    let near = |p: &[f32; 2]| p[0].abs() <= 4.5 && (-12.5..=2.0).contains(&p[1]);
    let kept: Vec<usize> = (0..run.radii.len())
        .filter(|&i| states.iter().any(|s| near(&s[i])))
        .collect();
    let folder = RunFolder::new(out);
    folder.create()?;
    let cut: Vec<Vec<[f32; 2]>> = states
        .iter()
        .map(|s| kept.iter().map(|&i| s[i]).collect())
        .collect();
    folder.write_positions(&cut)?;
    folder.write_radii(&kept.iter().map(|&i| run.radii[i]).collect::<Vec<_>>())?;
    let mut discs = std::fs::File::create(folder.file("discs.csv"))?;
    writeln!(discs, "disc")?;
    for i in &kept {
        writeln!(discs, "{i}")?;
    }
    let mut rows = std::fs::File::create(folder.file("states.csv"))?;
    writeln!(rows, "state,tip_y,avalanche_size")?;
    for k in first..=last {
        let s = &run.steps[k];
        writeln!(rows, "{k},{},{}", s.tip_y, s.avalanche_size)?;
    }
    println!("{} discs x {} states into {out}", kept.len(), cut.len());
    Ok(())
}
