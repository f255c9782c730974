//! Parameter sweeps: any scene field over a list of values (or several fields over every
//! combination), one derived scene per point, its ensemble of runs, and every fitted
//! quantity drawn against the swept value.
//!
//! Fields are named by their path in the scene, as in the RON file: `intruder.width`,
//! `material.friction`, `lids.weight`, `discs.large_diameter`. A derived scene differs from
//! the base scene in the swept fields only (and in its name,
//! `<base>-<field>=<value>[,<field>=<value>...]`), and is validated like any scene before
//! anything runs.

use crate::input::fields::set_field;
use crate::input::scene::Scene;
use crate::input::validate::Invalid;
use crate::output::sweep_record::{Point, Sweep};

pub use crate::input::fields::parse_set;
pub use crate::output::sweep_record::Axis;

/// Why the scenes of a sweep could not be derived.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A swept field is not a field of the scene, or a value not one it takes (the message
    /// of [`set_field`]).
    #[error("{0}")]
    Field(String),
    /// A derived scene is not valid.
    #[error("{0}")]
    Invalid(Invalid),
    /// Two points of the sweep are the same scene (`3` and `3.0`): their runs would be
    /// the same runs twice.
    #[error("the points {0} and {1} are the same scene; give each value once")]
    Repeated(String, String),
}

/// Every combination of the axes' values applied to `base`, validated, with its name.
pub fn derive(base: &Scene, axes: &[Axis]) -> Result<(Sweep, Vec<Scene>), SweepError> {
    let mut combos: Vec<Vec<String>> = vec![Vec::new()];
    for axis in axes {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                axis.values.iter().map(move |v| {
                    let mut c = c.clone();
                    c.push(v.clone());
                    c
                })
            })
            .collect();
    }
    let mut scenes = Vec::new();
    let mut points = Vec::new();
    for values in combos {
        let mut scene = base.clone();
        for (axis, v) in axes.iter().zip(&values) {
            scene = set_field(&scene, &axis.field, v).map_err(SweepError::Field)?;
        }
        scene.name = format!(
            "{}-{}",
            base.name,
            axes.iter()
                .zip(&values)
                .map(|(a, v)| format!("{}={v}", a.field))
                .collect::<Vec<_>>()
                .join(",")
        );
        scene.validate().map_err(SweepError::Invalid)?;
        let label = || {
            axes.iter()
                .zip(&values)
                .map(|(a, v)| format!("{}={v}", a.field))
                .collect::<Vec<_>>()
                .join(",")
        };
        let same = |s: &Scene| {
            Scene {
                name: scene.name.clone(),
                ..s.clone()
            } == scene
        };
        if let Some(k) = scenes.iter().position(same) {
            let earlier: &Point = &points[k];
            let earlier = axes
                .iter()
                .zip(&earlier.values)
                .map(|(a, v)| format!("{}={v}", a.field))
                .collect::<Vec<_>>()
                .join(",");
            return Err(SweepError::Repeated(earlier, label()));
        }
        points.push(Point {
            scene: scene.name.clone(),
            values,
        });
        scenes.push(scene);
    }
    Ok((
        Sweep {
            base: base.name.clone(),
            axes: axes.to_vec(),
            points,
        },
        scenes,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_field_is_set_by_its_path_and_nothing_else_changes() {
        let base = Scene::default();
        let s = set_field(&base, "intruder.width", "3.5").unwrap();
        assert_eq!(s.intruder.width, 3.5);
        assert_eq!(
            Scene {
                intruder: base.intruder.clone(),
                ..s.clone()
            },
            base
        );
        let s = set_field(&base, "material.friction", "0.2").unwrap();
        assert_eq!(s.material.friction, 0.2);
        // An enum's variant is set by its name, and the other fields keep theirs.
        let s = set_field(&base, "packing.protocol", "Deposit").unwrap();
        assert_eq!(s.packing.protocol, crate::input::scene::Protocol::Deposit);
        assert_eq!(
            set_field(&s, "packing.deposit_friction", "0.1")
                .unwrap()
                .packing
                .protocol,
            crate::input::scene::Protocol::Deposit
        );
        // An integer is accepted for a real field.
        assert_eq!(
            set_field(&base, "material.friction", "0")
                .unwrap()
                .material
                .friction,
            0.0
        );
        // Weightless lids cannot press the discs together for the default `Tilt`.
        let weightless = set_field(&base, "lids.weight", "0").unwrap_err();
        assert!(weightless.contains("packing.protocol"), "{weightless}");
        // A value that the contacts could not hold is refused, naming the solver field.
        let heavy = set_field(&base, "lids.weight", "25").unwrap_err();
        assert!(heavy.contains("solver.max_corrective_velocity"), "{heavy}");
    }

    #[test]
    fn bad_paths_and_values_are_refused_with_the_field_named() {
        let base = Scene::default();
        let e = set_field(&base, "intruder.widht", "3").unwrap_err();
        assert!(e.contains("intruder.widht") && e.contains("`width`"), "{e}");
        let e = set_field(&base, "nosuch", "3").unwrap_err();
        assert!(
            e.contains("unknown field `nosuch`") && e.contains("`intruder`"),
            "{e}"
        );
        let e = set_field(&base, "intruder", "3").unwrap_err();
        assert!(e.contains("group of fields"), "{e}");
        let e = set_field(&base, "intruder.width", "-1").unwrap_err();
        assert!(e.contains("intruder.width") && e.contains("> 0"), "{e}");
        let e = set_field(&base, "intruder.steps", "2.5").unwrap_err();
        assert!(e.contains("intruder.steps"), "{e}");
        let e = set_field(&base, "packing.protocol", "Shake").unwrap_err();
        assert!(
            e.contains("packing.protocol") && e.contains("Shake") && e.contains("`Tilt`"),
            "{e}"
        );
        assert!(parse_set("intruder.width").is_err());
        assert!(parse_set("intruder.width=").is_err());
    }

    #[test]
    fn combinations_are_named_after_their_values() {
        let base = Scene {
            name: "d10".into(),
            ..Scene::default()
        };
        let axes = [
            parse_set("intruder.width=2.5,5").unwrap(),
            parse_set("material.friction=0.1,0.2").unwrap(),
        ];
        let (sweep, scenes) = derive(&base, &axes).unwrap();
        assert_eq!(scenes.len(), 4);
        assert_eq!(
            sweep.points[1].scene,
            "d10-intruder.width=2.5,material.friction=0.2"
        );
        assert_eq!(scenes[3].intruder.width, 5.0);
        assert_eq!(scenes[3].material.friction, 0.2);
    }
}
