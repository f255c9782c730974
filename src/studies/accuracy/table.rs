//! The table of a ladder: as text for the terminal and as `accuracy.csv`.

use super::ladder::ms;
use super::{AccuracyReport, Errors, RungReport};
use crate::input::scene::Solver;
use crate::output::atomic::{write_atomic, WriteError};
use std::fmt::Write as _;
use std::path::Path;

/// A number in the CSV: six decimals, `nan` for NaN.
fn num(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else {
        format!("{v:.6}")
    }
}

/// Writes [`table_csv`] to `path` whole.
pub(super) fn write_csv(path: &Path, report: &AccuracyReport) -> Result<(), WriteError> {
    write_atomic(path, |w| {
        std::io::Write::write_all(w, table_csv(report).as_bytes())
    })
}

/// The table as CSV: one row per rung, then the noise floor.
pub fn table_csv(report: &AccuracyReport) -> String {
    let mut s = String::from(
        "rung,dt,iterations,contact_frequency,sleep_velocity,sleep_time,seeds,steps,\
         median_step_wall_time,total_wall_time,median_substeps,max_overlap,mean_overlap,\
         max_rest_speed,median_rest_speed,unsettled_steps,field_error,ks_na,gamma_0_change,\
         d_p_change,arch_share_change,ks_arch_size,tail_alpha_change,arch_ends_change,\
         within_noise_floor\n",
    );
    for r in &report.rungs {
        let v = &r.rung.solver;
        let e = &r.errors;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.rung.name,
            v.dt,
            v.iterations,
            v.contact_frequency,
            v.sleep_velocity,
            v.sleep_time,
            report.seeds,
            r.steps,
            num(r.median_step_wall_time),
            num(r.total_wall_time),
            r.median_substeps,
            num(r.max_overlap),
            num(r.mean_overlap),
            num(r.max_rest_speed),
            num(r.median_rest_speed),
            r.unsettled_steps,
            num(e.field),
            num(e.ks),
            num(e.gamma_0),
            num(e.d_p),
            num(e.arch_share),
            num(e.arch_ks),
            num(e.tail),
            num(e.arch_ends),
            r.within(&report.noise_floor)
        );
    }
    let f = &report.noise_floor;
    let _ = writeln!(
        s,
        "noise-floor,,,,,,{},{},,,,,,,,,{},{},{},{},{},{},{},{},",
        report.seeds,
        report.steps,
        num(f.field),
        num(f.ks),
        num(f.gamma_0),
        num(f.d_p),
        num(f.arch_share),
        num(f.arch_ks),
        num(f.tail),
        num(f.arch_ends)
    );
    s
}

/// The table as text for the terminal: a header, a row per rung, the noise floor, and
/// what was measured how.
pub fn table_text(report: &AccuracyReport) -> String {
    let mut s = header();
    for r in &report.rungs {
        s += &row(r, &report.noise_floor);
    }
    s += &floor_row(&report.noise_floor);
    s += &notes(report);
    s
}

/// An error in the text table: three decimals, `-` for NaN.
fn short(v: f64) -> String {
    if v.is_nan() {
        "-".to_string()
    } else {
        format!("{v:.3}")
    }
}

/// The errors, each in its column of the text table.
fn error_columns(e: &Errors) -> String {
    format!(
        "{:>7} {:>6} {:>7} {:>7} {:>7} {:>6} {:>7} {:>6}",
        short(e.field),
        short(e.ks),
        short(e.gamma_0),
        short(e.d_p),
        short(e.arch_share),
        short(e.arch_ks),
        short(e.tail),
        short(e.arch_ends)
    )
}

fn header() -> String {
    format!(
        "{:<14} {:>9} {:>8} {:>8} {:>7} {:>7} {:>8} {:>5} {:>7} {:>6} {:>7} {:>7} {:>7} {:>6} {:>7} {:>6}  within\n",
        "rung",
        "step(ms)",
        "total(s)",
        "substeps",
        "maxovl",
        "meanovl",
        "restspd",
        "unset",
        "field",
        "KS",
        "dgamma0",
        "dD_p",
        "darches",
        "KSarch",
        "dalpha",
        "dends"
    )
}

fn row(r: &RungReport, floor: &Errors) -> String {
    format!(
        "{:<14} {:>9.1} {:>8.1} {:>8} {:>7.4} {:>7.4} {:>8.3} {:>5} {}  {}\n",
        r.rung.name,
        r.median_step_wall_time * 1e3,
        r.total_wall_time,
        r.median_substeps,
        r.max_overlap,
        r.mean_overlap,
        r.max_rest_speed,
        r.unsettled_steps,
        error_columns(&r.errors),
        if r.within(floor) { "yes" } else { "no" }
    )
}

fn floor_row(f: &Errors) -> String {
    format!(
        "{:<14} {:>9} {:>8} {:>8} {:>7} {:>7} {:>8} {:>5} {}\n",
        "noise floor",
        "",
        "",
        "",
        "",
        "",
        "",
        "",
        error_columns(f)
    )
}

/// The lines under the table: runs and steps, the reference's settings, the packings.
fn notes(report: &AccuracyReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} x {} steps per rung; noise floor: the errors between halves of the \
         reference's {} seeds; measured in {:.0} s",
        report.runs_per_setting(),
        report.steps,
        report.seeds,
        report.wall_time
    );
    let _ = writeln!(s, "reference: {}", report.reference);
    let _ = writeln!(s, "packings: {}", report.packings);
    s
}

/// Where a ladder's packings came from: each rung's own, or one per seed shared.
pub fn packings_line(own_packings: bool) -> &'static str {
    if own_packings {
        "each setting deposited its own (the errors include the deposit's)"
    } else {
        "one per seed, deposited with the reference settings and shared (the settings differ \
         by the withdrawal only; --own-packings to include the deposit)"
    }
}

/// The settings of a rapier reference, as the notes under the table give them.
pub(super) fn describe_solver(v: &Solver) -> String {
    format!(
        "dt {} ms, {} iterations, overlaps pushed out at {} d_g/s, rest below {} d_g/s for {} s",
        ms(v.dt),
        v.iterations,
        v.max_corrective_velocity,
        v.sleep_velocity,
        v.sleep_time
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::studies::accuracy::Rung;

    /// A rung of `runs` runs of 3 steps whose errors are `e` (one not computed).
    fn rung(name: &str, e: f64, runs: usize) -> RungReport {
        RungReport {
            rung: Rung {
                name: name.into(),
                solver: Solver::default(),
            },
            median_step_wall_time: 0.0107,
            total_wall_time: 0.1,
            median_substeps: 49.5,
            max_overlap: 0.0098,
            mean_overlap: 0.0017,
            max_rest_speed: 0.471,
            median_rest_speed: 0.3,
            unsettled_steps: 0,
            steps: 3 * runs,
            runs,
            errors: Errors::from_values([e, e, e, f64::NAN, 0.0, 0.0, e, 0.0]),
        }
    }

    #[test]
    fn the_text_table_keeps_its_columns() {
        let report = AccuracyReport {
            rungs: vec![rung("reference", 0.0, 2), rung("default", 0.343, 2)],
            noise_floor: Errors::from_values([0.841, 1.0, 0.108, 0.217, 0.0, 0.0, 0.05, 0.1]),
            seeds: 2,
            steps: 3,
            wall_time: 1.0,
            packings: packings_line(false).into(),
            reference: describe_solver(&Solver::default()),
        };
        let text = table_text(&report);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[0],
            "rung            step(ms) total(s) substeps  maxovl meanovl  restspd unset   field     \
             KS dgamma0    dD_p darches KSarch  dalpha  dends  within"
        );
        assert_eq!(
            lines[2],
            "default             10.7      0.1     49.5  0.0098  0.0017    0.471     0   0.343  \
             0.343   0.343       -   0.000  0.000   0.343  0.000  no"
        );
        assert_eq!(
            lines[3],
            "noise floor                                                                 0.841  \
             1.000   0.108   0.217   0.000  0.000   0.050  0.100"
        );
        assert!(lines[4].starts_with("2 seeds x 3 steps per rung"));
        assert!(lines[5].starts_with("reference: dt "));
        assert_eq!(lines.len(), 7);
    }

    #[test]
    fn ensembles_of_other_sizes_are_counted_as_runs() {
        let mut report = AccuracyReport {
            rungs: Vec::new(),
            noise_floor: Errors::from_values([0.0; crate::studies::accuracy::ERRORS]),
            seeds: 4,
            steps: 160,
            wall_time: 1.0,
            packings: packings_line(true).into(),
            reference: "LAMMPS".into(),
        };
        assert!(notes(&report).starts_with("4 seeds x 160 steps per rung"));
        report.rungs = vec![rung("dem", 0.0, 4), rung("a", 0.1, 8), rung("b", 0.2, 8)];
        let text = notes(&report);
        assert!(text.starts_with(
            "4 to 8 runs x 160 steps per rung; noise floor: the errors between halves of the \
             reference's 4 seeds"
        ));
        assert!(text.contains("\nreference: LAMMPS\n"));
    }
}
