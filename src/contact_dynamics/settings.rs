//! The settings of the contact-dynamics engine: the time step, the theta of the Moreau–Jean
//! scheme, the convergence tolerance and the iteration bound of the Gauss–Seidel solver,
//! and the few numbers of the contact detection and of the gap correction. The defaults are
//! a starting point (the study's time step, 1e-4 s); the ones for production runs are
//! chosen by convergence at full size (docs/contact-dynamics.md).

use serde::{Deserialize, Serialize};

/// The engine's settings. Lengths in `d_g`, times in s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Settings {
    /// Time step `h`, s (the study's: 1e-4).
    pub dt: f64,
    /// Theta of the Moreau–Jean scheme: positions advance with `(1 - theta) v_k + theta
    /// v_k+1` (1/2: the midpoint rule, LMGC90's usual choice).
    pub theta: f64,
    /// Convergence tolerance of the Gauss–Seidel solver: a time step's impulses are
    /// converged when a sweep changes them by less than this, relatively (Euclidean norm of
    /// the change over the norm of the impulses).
    pub tolerance: f64,
    /// Largest number of Gauss–Seidel sweeps per time step; a time step that reaches it is
    /// counted as unconverged (in `contact_dynamics.csv`) and goes on with its impulses. It
    /// is a guard, not a setting of the accuracy: impulses cut off before the tolerance
    /// leave the pile creeping, and on the small scene a step then never came to rest.
    pub max_iterations: usize,
    /// Over-relaxation of the Gauss–Seidel update (1: none; between 0 and 2). Each contact's
    /// new impulse is `r_old + relaxation (r_exact - r_old)`, projected back into the
    /// Coulomb cone.
    pub relaxation: f64,
    /// Contact candidates are the pairs whose gap is below this, `d_g`, plus the distance
    /// the fastest body could close in two time steps (so no contact is missed at any
    /// speed). Only candidates whose gap, predicted half a step ahead, is closed enter the
    /// contact problem.
    pub activation_distance: f64,
    /// Overlap left alone by the gap correction, `d_g`: when some overlap exceeds it, the
    /// positions (never the velocities) are projected until every overlap is below half of it.
    /// The default is rapier's own allowed penetration (0.005 `d_g`), above the overlaps of
    /// rapier's state 0 (at most about 0.003): a slop below those makes the correction lift
    /// the pile at every time step, opening gaps the discs then fall into, and a full-size
    /// pile never comes to rest (docs/contact-dynamics.md, "The gap correction").
    pub overlap_slop: f64,
    /// Largest number of Gauss–Seidel sweeps of the gap correction per time step: a guard
    /// (a correction cut off before it is done leaves some gaps opened and others closed).
    pub projection_sweeps: usize,
    /// Longest simulated time one quasistatic step may take to come to rest, s (`None`: the
    /// scene's bound, `solver.max_substeps` times `solver.dt`).
    pub max_step_time: Option<f64>,
    /// Longest simulated time the settling of state 0 may take, s (`None`: the step bound).
    pub max_state0_time: Option<f64>,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            dt: 1.0e-4,
            theta: 0.5,
            tolerance: 1.0e-4,
            max_iterations: 20_000,
            relaxation: 1.0,
            activation_distance: 0.02,
            overlap_slop: 5.0e-3,
            projection_sweeps: 1000,
            max_step_time: None,
            max_state0_time: None,
        }
    }
}

/// A setting outside what the engine accepts: the field, its value and what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("contact dynamics: `{field}` = {value}: {allowed}")]
pub struct SettingsError {
    /// The field, e.g. `dt`.
    pub field: &'static str,
    /// The value given.
    pub value: String,
    /// What is allowed.
    pub allowed: &'static str,
}

impl Settings {
    /// Checks every setting; the first one out of range is named.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let bad = |field, value: f64, allowed| SettingsError {
            field,
            value: value.to_string(),
            allowed,
        };
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(self.dt) {
            return Err(bad("dt", self.dt, "must be a time step > 0 (s)"));
        }
        if !(self.theta.is_finite() && self.theta >= 0.5 && self.theta <= 1.0) {
            return Err(bad(
                "theta",
                self.theta,
                "must lie in [0.5, 1] (0.5: midpoint, 1: implicit Euler)",
            ));
        }
        if !positive(self.tolerance) || self.tolerance >= 1.0 {
            return Err(bad(
                "tolerance",
                self.tolerance,
                "must be a relative change in (0, 1)",
            ));
        }
        if self.max_iterations == 0 {
            return Err(SettingsError {
                field: "max_iterations",
                value: "0".into(),
                allowed: "must be at least 1",
            });
        }
        if !(self.relaxation.is_finite() && self.relaxation > 0.0 && self.relaxation < 2.0) {
            return Err(bad(
                "relaxation",
                self.relaxation,
                "must lie in (0, 2) (1: plain Gauss-Seidel)",
            ));
        }
        if !(self.activation_distance.is_finite() && self.activation_distance >= 0.0) {
            return Err(bad(
                "activation_distance",
                self.activation_distance,
                "must be a distance >= 0 (d_g)",
            ));
        }
        if !positive(self.overlap_slop) {
            return Err(bad(
                "overlap_slop",
                self.overlap_slop,
                "must be an overlap > 0 (d_g)",
            ));
        }
        for (field, v) in [
            ("max_step_time", self.max_step_time),
            ("max_state0_time", self.max_state0_time),
        ] {
            if let Some(t) = v {
                if !positive(t) {
                    return Err(bad(field, t, "must be a time > 0 (s)"));
                }
            }
        }
        Ok(())
    }

    /// The settings in which `other` differs from these, each as `` `name` ours against
    /// other's ``, by the field names of the checkpoint and of `run.ron` (empty when they are
    /// the same).
    pub fn differences(&self, other: &Settings) -> Vec<String> {
        let fields = |s: &Settings| match serde_json::to_value(s) {
            Ok(serde_json::Value::Object(map)) => map,
            _ => unreachable!("the settings are a struct of numbers"),
        };
        let show = |v: &serde_json::Value| match v {
            serde_json::Value::Null => "the scene's".to_string(),
            v => v.to_string(),
        };
        let theirs = fields(other);
        fields(self)
            .iter()
            .filter(|(name, ours)| theirs.get(name.as_str()) != Some(ours))
            .map(|(name, ours)| {
                let other = theirs.get(name.as_str()).map_or("none".into(), show);
                format!("`{name}` {} against {other}", show(ours))
            })
            .collect()
    }

    /// The bound on one step's simulated time for `scene`, s.
    pub fn step_time_bound(&self, scene: &crate::input::scene::Scene) -> f64 {
        self.max_step_time
            .unwrap_or(scene.solver.max_substeps as f64 * scene.solver.dt)
    }

    /// The bound on the settling of state 0 for `scene`, s.
    pub fn state0_time_bound(&self, scene: &crate::input::scene::Scene) -> f64 {
        self.max_state0_time
            .unwrap_or_else(|| self.step_time_bound(scene))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_valid_and_bad_values_are_named() {
        Settings::default().validate().unwrap();
        let e = Settings {
            dt: 0.0,
            ..Settings::default()
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.field, "dt");
        let e = Settings {
            theta: 0.3,
            ..Settings::default()
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("`theta` = 0.3"), "{e}");
        let e = Settings {
            max_step_time: Some(-1.0),
            ..Settings::default()
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.field, "max_step_time");
    }

    #[test]
    fn differing_settings_are_named() {
        let old = Settings {
            overlap_slop: 1e-4,
            projection_sweeps: 50,
            ..Settings::default()
        };
        assert_eq!(
            old.differences(&Settings::default()),
            [
                "`overlap_slop` 0.0001 against 0.005",
                "`projection_sweeps` 50 against 1000"
            ]
        );
        assert!(old.differences(&old.clone()).is_empty());
    }
}
