//! The rungs: the built-in ladder, rungs of one's own, the substep bounds scaled with the
//! time step, and the choice of the rungs to run.

use super::{AccuracyError, AccuracyOptions, RungError};
use crate::input::scene::{Scene, Solver};
use crate::plot::style;

/// One setting of the ladder.
#[derive(Debug, Clone, PartialEq)]
pub struct Rung {
    /// Short name, also the folder name, e.g. `dt-0.375ms`.
    pub name: String,
    /// The solver settings.
    pub solver: Solver,
}

/// A rung of one's own as given: `field=value[,field=value...]`, parsed once.
#[derive(Debug, Clone, PartialEq)]
pub struct CustomRung {
    /// The text as given (the rung's name and the messages are made from it).
    pub text: String,
    /// Each `(field, value)`, in order, as [`parse_rung`] splits the text.
    pub settings: Vec<(String, String)>,
}

/// The rest rule of the reference: a body is still below `velocity` (`d_g`/s) held for
/// `time` (s). The tight default is met by the small scenes; a full-size pile never gets
/// that still (its tall force chains keep a residual creep above 0.1 `d_g`/s), so a
/// full-size ladder needs a looser one, and its report says which it used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceRest {
    /// Sleep velocity, `d_g`/s.
    pub velocity: f64,
    /// Sleep time, s.
    pub time: f64,
}

impl ReferenceRest {
    /// 0.1 `d_g`/s for 0.1 s: twenty times stiller, for twenty times longer, than the
    /// defaults (2 `d_g`/s for 0.005 s).
    pub const TIGHT: ReferenceRest = ReferenceRest {
        velocity: 0.1,
        time: 0.1,
    };
}

/// A rung of one's own from its settings, the fields those of the scene's `solver` (with or
/// without the `solver.` prefix). Its name is the text with `=` written `-` and `,` written
/// `+` (`sleep_velocity-1+sleep_time-0.005`); its substep bounds are scaled with its time
/// step like every rung's unless it sets them itself.
pub fn custom_rung(base: &Scene, rung: &CustomRung) -> Result<Rung, RungError> {
    let mut scene = base.clone();
    let mut sets_bounds = false;
    for (field, value) in &rung.settings {
        let field = field.strip_prefix("solver.").unwrap_or(field);
        sets_bounds |= field == "max_substeps" || field == "packing_max_substeps";
        scene = crate::input::fields::set_field(&scene, &format!("solver.{field}"), value)
            .map_err(|reason| RungError::Setting {
                text: rung.text.clone(),
                reason,
            })?;
    }
    let solver = if sets_bounds {
        scene.solver
    } else {
        with_bounds(&base.solver, scene.solver)
    };
    Ok(Rung {
        name: rung
            .text
            .replace('=', "-")
            .replace(',', "+")
            .replace(' ', ""),
        solver,
    })
}

/// The settings of a rung of one's own, `field=value[,field=value...]`, split on the
/// commas outside brackets ([`crate::input::fields::split_values`]), each field and value
/// trimmed (the field as written, `solver.` prefix and all). Refused when a piece is not
/// `field=value` with both sides non-empty; the message does not name `--rung`.
pub fn parse_rung(text: &str) -> Result<Vec<(String, String)>, String> {
    crate::input::fields::split_values(text)?
        .into_iter()
        .map(|assignment| match assignment.split_once('=') {
            Some((field, value)) if !field.trim().is_empty() && !value.trim().is_empty() => {
                Ok((field.trim().to_string(), value.trim().to_string()))
            }
            _ => Err(format!(
                "`{assignment}` is not field=value (e.g. sleep_time=0.005)"
            )),
        })
        .collect()
}

/// The reference: the scene's contacts made [`REFERENCE_STIFFNESS`] times stiffer along the
/// stiffness axis ([`stiffer`]), under the tight rest rule `rest`. At the defaults (4000 Hz)
/// that is 8000 Hz at dt 0.125 ms, the stiffest setting measured at full size (against it
/// 4000 Hz is within the noise floor at `D = 10` but for the tail exponent, and not at
/// `D = 2.5`; docs/decisions.md).
pub fn reference_solver(base: &Solver, rest: ReferenceRest) -> Solver {
    let s = stiffer(base, REFERENCE_STIFFNESS);
    Solver {
        sleep_velocity: rest.velocity,
        sleep_time: rest.time,
        // The tight rule asks twenty times the scene's stillness for twenty times as long:
        // four times the scene's time to get there.
        max_substeps: 4 * s.max_substeps,
        ..s
    }
}

/// How many times stiffer than the scene's the reference's contacts are.
pub const REFERENCE_STIFFNESS: f64 = 2.0;

/// Scales the substep bounds with the time step so that every rung gets the same bound in
/// simulated time as the scene (a 0.5 ms rung gets twice the substeps of a 1 ms scene).
fn with_bounds(base: &Solver, s: Solver) -> Solver {
    let scale = base.dt / s.dt;
    Solver {
        max_substeps: ((base.max_substeps as f64) * scale).ceil() as usize,
        packing_max_substeps: ((base.packing_max_substeps as f64) * scale).ceil() as usize,
        ..s
    }
}

/// The factors of the stiffness axis: the rungs whose contacts are a quarter, half and twice
/// the scene's natural frequency (at the defaults 1000, 2000 and 8000 Hz, the axis measured
/// at full size: docs/decisions.md). It stops at twice: there the mean overlap has reached
/// the floor that the 4-iteration solve leaves (about 1e-4 `d_g`), and four times the
/// defaults' contacts (16000 Hz) no longer let the full-size pile come to rest.
pub const STIFFNESS_FACTORS: [f64; 3] = [0.25, 0.5, 2.0];

/// The scene's solver with contacts `factor` times stiffer in natural frequency (both the
/// moving-body and the fixed-body contacts) and the time step `factor` times shorter, so
/// that frequency × time step, and with it every coefficient the solver computes per
/// sub-substep, is the scene's (docs/decisions.md, "The stiffness axis"): the spring is
/// integrated exactly as stably, only its time scale shrinks. The substep bounds grow
/// with `factor` (the same simulated time); the rest rule, the iterations and the
/// corrective-velocity cap stay (the cap then holds `factor` times the force: contacts
/// yield less, as rigid discs never do).
pub fn stiffer(base: &Solver, factor: f64) -> Solver {
    with_bounds(
        base,
        Solver {
            dt: base.dt / factor,
            contact_frequency: base.contact_frequency * factor,
            static_contact_frequency: base.static_contact_frequency * factor,
            ..base.clone()
        },
    )
}

/// A time step in ms as the names and the table write it (`0.5`, `1.5`).
pub(super) fn ms(dt: f64) -> String {
    let v = dt * 1e3;
    style::tick_label(&v)
}

/// The ladder: the reference, the scene's own settings (`default`) and one rung for each
/// value of one setting that differs from the scene's. A rung whose settings equal another's
/// is dropped. The stiffness rungs keep the scene's ratio of the fixed-body contact
/// frequency to the moving-body one and its frequency × time step.
pub fn ladder(base: &Solver, reference_rest: ReferenceRest) -> Vec<Rung> {
    let mut rungs = vec![
        Rung {
            name: "reference".into(),
            solver: reference_solver(base, reference_rest),
        },
        Rung {
            name: "default".into(),
            solver: base.clone(),
        },
    ];
    let mut push = |name: String, s: Solver| {
        let s = with_bounds(base, s);
        if !rungs.iter().any(|r| r.solver == s) {
            rungs.push(Rung { name, solver: s });
        }
    };
    // The time step's rungs are relative to the scene's: 1.5 times it is the stability
    // limit at the default contacts (`Solver::max_dt`).
    for factor in [0.5, 1.5] {
        let dt = factor * base.dt;
        push(format!("dt-{}ms", ms(dt)), Solver { dt, ..base.clone() });
    }
    for iterations in [3, 4, 6, 8] {
        push(
            format!("iter-{iterations}"),
            Solver {
                iterations,
                ..base.clone()
            },
        );
    }
    for v in [0.1, 0.4, 1.0, 2.0, 4.0] {
        push(
            format!("sleepv-{v}"),
            Solver {
                sleep_velocity: v,
                ..base.clone()
            },
        );
    }
    for t in [0.001, 0.0025, 0.005, 0.01, 0.02, 0.05, 0.1] {
        push(
            format!("sleept-{t}"),
            Solver {
                sleep_time: t,
                ..base.clone()
            },
        );
    }
    push(
        "mcv-10x".into(),
        Solver {
            max_corrective_velocity: 10.0 * base.max_corrective_velocity,
            ..base.clone()
        },
    );
    for factor in STIFFNESS_FACTORS {
        let s = stiffer(base, factor);
        push(format!("stiff-{}Hz", s.contact_frequency), s);
    }
    rungs
}

/// The rungs to run on `scene`, each checked against `base` (the scene with the steps of
/// a run): the reference always (every error is measured against it); without `only`,
/// every rung of the ladder, but rungs of one's own alone mean the reference, the defaults
/// and those; then the rungs of one's own.
pub(super) fn chosen(
    scene: &Scene,
    base: &Scene,
    options: &AccuracyOptions,
) -> Result<Vec<Rung>, AccuracyError> {
    let all = ladder(&scene.solver, options.reference_rest);
    if let Some(unknown) = options
        .only
        .iter()
        .find(|name| !all.iter().any(|r| &r.name == *name))
    {
        return Err(AccuracyError::UnknownRung {
            name: unknown.clone(),
            known: all.into_iter().map(|r| r.name).collect(),
        });
    }
    let mut rungs: Vec<Rung> = all
        .into_iter()
        .enumerate()
        .filter(|(i, r)| {
            *i == 0
                || if options.only.is_empty() {
                    options.custom.is_empty() || *i == 1
                } else {
                    options.only.contains(&r.name)
                }
        })
        .map(|(_, r)| r)
        .collect();
    for custom in &options.custom {
        let rung = custom_rung(scene, custom)?;
        if let Some(same) = rungs.iter().find(|r| r.solver == rung.solver) {
            return Err(RungError::Repeats {
                text: custom.text.clone(),
                same: same.name.clone(),
            }
            .into());
        }
        rungs.push(rung);
    }
    refuse_invalid(&rungs, base)?;
    Ok(rungs)
}

/// A rung whose settings the scene's validation refuses (e.g. contacts that cannot hold
/// this pile's load) would measure a broken pile, not an error: refused before running.
fn refuse_invalid(rungs: &[Rung], base: &Scene) -> Result<(), RungError> {
    for rung in rungs {
        let mut s = base.clone();
        s.solver = rung.solver.clone();
        s.validate().map_err(|reason| RungError::Invalid {
            name: rung.name.clone(),
            reason,
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ladder_varies_one_setting_at_a_time() {
        let base = Solver::default();
        let l = ladder(&base, ReferenceRest::TIGHT);
        assert_eq!(l[0].name, "reference");
        assert_eq!(l[1].solver, base);
        let names: Vec<&str> = l.iter().map(|r| r.name.as_str()).collect();
        for n in [
            "dt-0.125ms",
            "dt-0.375ms",
            "iter-8",
            "sleepv-0.1",
            "sleept-0.1",
            "stiff-8000Hz",
        ] {
            assert!(names.contains(&n), "{names:?}");
        }
        // The defaults' own values are not repeated.
        assert!(!names.contains(&"dt-0.25ms") && !names.contains(&"iter-4"));
        assert_eq!(l[0].solver.sleep_velocity, ReferenceRest::TIGHT.velocity);
        assert_eq!(l[0].solver.sleep_time, ReferenceRest::TIGHT.time);
        let loose = ReferenceRest {
            velocity: 0.2,
            time: 0.05,
        };
        let reference = &ladder(&base, loose)[0].solver;
        assert_eq!(
            (reference.sleep_velocity, reference.sleep_time),
            (0.2, 0.05)
        );
        assert_eq!(
            (
                reference.dt,
                reference.iterations,
                reference.contact_frequency
            ),
            (base.dt / 2.0, base.iterations, 2.0 * base.contact_frequency)
        );
        for (name, factor) in [("stiff-8000Hz", 2.0), ("stiff-1000Hz", 0.25)] {
            let r = &l.iter().find(|r| r.name == name).expect(name).solver;
            assert_eq!(r.contact_frequency * r.dt, base.contact_frequency * base.dt);
            assert_eq!(
                r.static_contact_frequency,
                factor * base.static_contact_frequency
            );
            assert_eq!(
                r.max_substeps,
                (factor * base.max_substeps as f64).ceil() as usize
            );
            assert_eq!(
                (r.iterations, r.max_corrective_velocity, r.sleep_velocity),
                (
                    base.iterations,
                    base.max_corrective_velocity,
                    base.sleep_velocity
                )
            );
        }
        let half = l.iter().find(|r| r.name == "dt-0.125ms").unwrap();
        assert_eq!(half.solver.max_substeps, 2 * base.max_substeps);
        assert_eq!(half.solver.iterations, base.iterations);
    }

    /// A rung of one's own as the command line hands it over.
    fn own(text: &str) -> CustomRung {
        CustomRung {
            text: text.into(),
            settings: parse_rung(text).unwrap(),
        }
    }

    #[test]
    fn a_rung_of_ones_own_changes_the_named_solver_settings() {
        let scene = Scene::default();
        let r = custom_rung(&scene, &own("sleep_velocity=1,solver.sleep_time=0.005")).unwrap();
        assert_eq!(r.name, "sleep_velocity-1+solver.sleep_time-0.005");
        assert_eq!((r.solver.sleep_velocity, r.solver.sleep_time), (1.0, 0.005));
        assert_eq!(r.solver.dt, scene.solver.dt);
        let half = custom_rung(&scene, &own("dt=0.000125")).unwrap();
        assert_eq!(half.solver.max_substeps, 2 * scene.solver.max_substeps);
        let own_bounds = custom_rung(&scene, &own("dt=0.000125,max_substeps=10")).unwrap();
        assert_eq!(own_bounds.solver.max_substeps, 10);
        let e = custom_rung(&scene, &own("sleep_speed=1"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("--rung sleep_speed=1: ")
                && e.contains("sleep_speed")
                && e.contains("sleep_velocity"),
            "{e}"
        );
        let e = parse_rung("sleep_time").unwrap_err();
        assert!(e.contains("not field=value"), "{e}");
    }
}
