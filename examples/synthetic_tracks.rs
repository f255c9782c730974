//! A synthetic experiment from a recorded run, to try `intruder import` end to end: the
//! run's rest states as a film tracked by trackpy, written in trackpy's column order.
//!
//! `cargo run --release --example synthetic_tracks -- RUN OUT_DIR NOISE DROP [SEED]`
//!
//! Positions become pixels (25 px per `d_g`, image y downward, the tip of state 0 at
//! (640, 1200) px); every coordinate gets Gaussian noise of NOISE `d_g`; a fraction DROP of
//! the detections is left out; one track in 200 breaks half-way and goes on under a new
//! id. Writes `OUT_DIR/tracks.csv` and `OUT_DIR/calibration.ron` (sizes by a threshold on
//! trackpy's `size`, the radius of gyration of a uniform disc, radius / sqrt(2)).

use intruder::output::run_folder::RecordedRun;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::io::Write;

const PX_PER_DG: f64 = 25.0;
const AXIS_X_PX: f64 = 640.0;
const TIP_Y_PX: f64 = 1200.0;

fn gaussian(rng: &mut StdRng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 5 {
        return Err("usage: synthetic_tracks RUN OUT_DIR NOISE DROP [SEED]".into());
    }
    let run = RecordedRun::load(std::path::Path::new(&args[1]))?;
    let out = std::path::Path::new(&args[2]);
    let (noise, drop): (f64, f64) = (args[3].parse()?, args[4].parse()?);
    let seed: u64 = args.get(5).map_or(Ok(1), |s| s.parse())?;
    std::fs::create_dir_all(out)?;
    let mut rng = StdRng::seed_from_u64(seed);
    let states = run.positions.len();
    let mut table = std::io::BufWriter::new(std::fs::File::create(out.join("tracks.csv"))?);
    writeln!(
        table,
        ",y,x,mass,size,ecc,signal,raw_mass,ep,frame,particle"
    )?;
    let mut row = 0usize;
    let discs = run.radii.len();
    for (frame, state) in run.positions.iter().enumerate() {
        for (i, p) in state.iter().enumerate() {
            if rng.random::<f64>() < drop {
                continue;
            }
            // One track in 200 is relabelled from the middle of the film on.
            let id = if i % 200 == 7 && frame >= states / 2 {
                discs + i
            } else {
                i
            };
            let x = f64::from(p[0]) + noise * gaussian(&mut rng);
            let y = f64::from(p[1]) + noise * gaussian(&mut rng);
            let (xp, yp) = (AXIS_X_PX + x * PX_PER_DG, TIP_Y_PX - y * PX_PER_DG);
            let size = f64::from(run.radii[i]) * PX_PER_DG / 2f64.sqrt();
            writeln!(
                table,
                "{row},{yp:.3},{xp:.3},1000.0,{size:.3},0.02,50.0,5000.0,0.01,{frame},{id}"
            )?;
            row += 1;
        }
    }
    table.flush()?;
    let threshold = 0.5 * (0.5 + 0.625) * PX_PER_DG / 2f64.sqrt();
    std::fs::write(
        out.join("calibration.ron"),
        format!(
            "Calibration(\n    d_g_per_pixel: {},\n    axis_x_px: {AXIS_X_PX},\n    tip_y_px: {TIP_Y_PX},\n    rest_frames: All,\n    tip_heights: FromScene,\n    sizes: Threshold({threshold}),\n)\n",
            1.0 / PX_PER_DG
        ),
    )?;
    println!(
        "{row} detections of {discs} discs in {states} frames into {}",
        out.display()
    );
    Ok(())
}
