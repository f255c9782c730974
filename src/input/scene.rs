//! The scene: one RON file that says everything a run needs — the disc population, the
//! cell, the intruder and its withdrawal, the confining lids, the contact law, the solver
//! and where the run goes.
//!
//! Every length is in units of the small disc diameter `d_g` (4 mm in the experiment), every
//! time in seconds. Every field has a default, and the defaults are the real set-up of the
//! study (SPEC.md): 5500 discs of 1 and 1.25 `d_g` in number ratio 10 : 7, a cell 125 `d_g`
//! wide and 75 `d_g` high, friction 0.13, no restitution, a step of `d_g/16`, 160 steps.
//! A scene file therefore only has to say what differs, and unknown fields are refused so
//! that a misspelt setting never passes silently.
//!
//! The `///` comments on the fields below are the one text of each field's meaning: build.rs
//! copies them (by field path, e.g. `intruder.step`) into the comments of the template that
//! `intruder new` writes, a test fails for a field without one, and another for a field the
//! README's scene table leaves out.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Packing fraction assumed for a settled bidisperse 2D packing, used only to predict the
/// height of the pile before it is built (for `check` and for the "too many discs" test).
/// A random dense packing of bidisperse discs sits near 0.82–0.84; 0.82 is the cautious end:
/// the default `Tilt` packings, 0.837 in the bulk, stand 1% lower than it predicts (52.8
/// against 53.4 d_g at D = 10), the looser layers along the walls and floor included.
pub const EXPECTED_PACKING_FRACTION: f64 = 0.82;

/// Standard gravity in the scene's units, `d_g`/s² (9.81 m/s² over `d_g` = 4 mm).
pub const GRAVITY: f64 = 9.81 / 0.004;

/// Largest product of the stiffest contact's natural frequency (Hz) and the solver's
/// sub-substep `dt / iterations` (s) that `check` accepts: the stability limit of the
/// contact springs. Rapier integrates a spring with coefficients that depend on this product
/// alone, so the limit holds at every stiffness. Measured (`tests/stability.rs` and
/// `intruder accuracy`) with contacts of 1 and 2 kHz (damping ratio 1) over 4 iterations:
/// dt 1.5 ms (0.75) still comes to rest on the small and the full-size scene, while at 2 ms
/// (1.0; and 2.5, 3 ms) the contacts jitter, neither the packing nor any step ever reaches
/// rest, and overlaps grow with the step (0.17 `d_g` at 3 ms); 3 kHz at 1 ms (1.5) never
/// rests either.
pub const MAX_FREQUENCY_STEP: f64 = 0.75;

impl Solver {
    /// The largest time step the stability limit allows these contacts and iterations, s:
    /// [`MAX_FREQUENCY_STEP`] `* iterations / ` the stiffest contact's frequency.
    pub fn max_dt(&self) -> f64 {
        MAX_FREQUENCY_STEP * self.iterations as f64
            / self.contact_frequency.max(self.static_contact_frequency)
    }
}

/// A complete, validated description of one simulated experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scene {
    /// Name of the scene; the default run folder is `<output>/<name>/seed-<seed>`.
    pub name: String,
    /// Seed of the packing: the same scene and seed give the same packing and run, bit for bit.
    #[serde(deserialize_with = "whole::number")]
    pub seed: u64,
    /// The disc population.
    pub discs: Discs,
    /// The cell between the glass plates.
    pub cell: Cell,
    /// The intruder and its withdrawal.
    pub intruder: Intruder,
    /// The confining lids resting on the top of the packing.
    pub lids: Lids,
    /// The contact law.
    pub material: Material,
    /// The rigid-body solver and the rule of rest.
    pub solver: Solver,
    /// How the loose deposit is made into the packing of state 0.
    pub packing: Preparation,
    /// Folder under which runs of this scene are written, `<output>/<name>/seed-<seed>/`.
    pub output: PathBuf,
}

/// The disc population: two diameters mixed at random in a given number ratio.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Discs {
    /// Total number of discs.
    #[serde(deserialize_with = "whole::number")]
    pub count: usize,
    /// Diameter of the small discs, `d_g` (1 by definition of the unit in the study).
    pub small_diameter: f64,
    /// Diameter of the large discs, `d_g`.
    pub large_diameter: f64,
    /// Number ratio small : large, e.g. `(10, 7)`.
    pub number_ratio: (f64, f64),
    /// Material density, kg/m^3 (nickel-plated brass: 8500). Only ratios of masses enter
    /// the quasistatic dynamics; the value is kept for the record and for lid weights.
    pub density: f64,
}

/// The rectangular cell: floor, two side walls; the lids close it from above.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Cell {
    /// Inner width between the side walls, `d_g`.
    pub width: f64,
    /// Inner height from the floor to the top of the side walls, `d_g`.
    pub height: f64,
}

/// The intruder: a vertical bar of width `D` with a semicircular tip, pulled down out of the
/// packing through a slot in the floor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Intruder {
    /// Width `D` of the bar, which is also the diameter of its round tip, `d_g`.
    pub width: f64,
    /// Initial height of the tip's top above the floor, `d_g`.
    pub tip_height: f64,
    /// Downward displacement of the tip per quasistatic step, `d_g` (`1/16` in the study).
    pub step: f64,
    /// Number of quasistatic steps (160 in the study: a withdrawal of 10 `d_g`).
    #[serde(deserialize_with = "whole::number")]
    pub steps: usize,
}

/// The confining lids: rigid blocks side by side over the top of the packing, each free to
/// move vertically only, so the confining pressure stays uniform on an uneven surface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Lids {
    /// Number of blocks across the cell (0: a free surface).
    #[serde(deserialize_with = "whole::number")]
    pub count: usize,
    /// Total weight of all the blocks, as a multiple of the total weight of the discs.
    pub weight: f64,
    /// Height of each block, `d_g` (only its look and the room it takes depend on it).
    pub thickness: f64,
}

/// The contact law: Coulomb friction, no restitution, no cohesion, no rolling resistance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Material {
    /// Coulomb friction coefficient between two discs (and between discs and lids).
    pub friction: f64,
    /// Coulomb friction coefficient between a disc and a wall, the floor or the intruder.
    pub wall_friction: f64,
    /// Coefficient of restitution (0: perfectly inelastic contacts).
    pub restitution: f64,
}

/// Settings of the rigid-body solver and of the rule of rest. These are chosen by
/// measurement of speed against error (`intruder accuracy`), not copied from a game engine.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Solver {
    /// Time step of one engine substep, s; at most `0.75 * iterations /` the stiffer of the
    /// two contact frequencies, the stability limit of the contact springs.
    pub dt: f64,
    /// Solver iterations per substep.
    #[serde(deserialize_with = "whole::number")]
    pub iterations: usize,
    /// Natural frequency of the contact constraint between a disc and a body the engine
    /// moves (another disc, a lid, the intruder), Hz: the contact stiffness. The grain time
    /// scale is sqrt(d_g/g) = 20 ms, so this must be far above 50 Hz or the pile sinks into
    /// itself.
    pub contact_frequency: f64,
    /// Damping ratio of the contact constraints (1: critical).
    pub contact_damping: f64,
    /// Natural frequency of contacts with a fixed body (the walls and the floor), Hz. The
    /// intruder's contacts take `contact_frequency`: the engine solves it as a body with a
    /// velocity of its own, though its motion is imposed.
    pub static_contact_frequency: f64,
    /// Largest speed at which an overlap is pushed out, `d_g`/s. It also caps the force a
    /// contact can hold at rest ([`crate::input::contact_load::ContactLoad`]): too low for the pile's load and the pile
    /// is crushed, so validation refuses it.
    pub max_corrective_velocity: f64,
    /// A body is still when its fastest point (centre speed plus rim speed of rotation) is
    /// slower than this, `d_g`/s.
    pub sleep_velocity: f64,
    /// A body must stay still this long before it rests, s.
    pub sleep_time: f64,
    /// Largest number of substeps one quasistatic step may take to come to rest; a step that
    /// reaches it is recorded as unsettled.
    #[serde(deserialize_with = "whole::number")]
    pub max_substeps: usize,
    /// Largest number of substeps the deposit of the packing may take to come to rest.
    #[serde(deserialize_with = "whole::number")]
    pub packing_max_substeps: usize,
}

/// The preparation of the packing: how the discs, laid loosely in rows around the intruder,
/// are made into the packing at rest that is state 0. Every protocol is deterministic from
/// the seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Preparation {
    /// The protocol. `Rain`: the discs settle under gravity with the material's friction.
    /// `Deposit`: they settle under gravity with `deposit_friction` on every contact, then the
    /// material's friction is restored and the pile settles again. `Tilt` (the study's): the
    /// cell lies flat (no gravity in its plane) and the lids, pressed with their weight, push
    /// the discs together with `deposit_friction`; the material's friction is restored and
    /// the cell is raised to vertical over `tilt_time`.
    pub protocol: Protocol,
    /// Coulomb coefficient of every contact (discs, lids, walls, floor, intruder) while the
    /// discs are made dense, in `Deposit` and in the flat compaction of `Tilt` (0:
    /// frictionless); not used by `Rain`.
    pub deposit_friction: f64,
    /// Time over which `Tilt` raises the cell from flat to vertical, s: the gravity in the
    /// cell's plane grows as `g sin(pi t / (2 tilt_time))` while the lids' push falls so that
    /// they always press with their weight; not used by the other protocols.
    pub tilt_time: f64,
    /// Fastest approach of the lids in `Tilt`'s flat compaction, `d_g`/s: each lid is damped
    /// so that its weight alone drives it no faster, as a press that comes down slowly (the
    /// damping is gone once the pile is compact). `inf` lets the lids fall freely onto the
    /// loose deposit; not used by the other protocols.
    pub press_speed: f64,
}

/// A protocol of preparation of the packing (see [`Preparation::protocol`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Protocol {
    /// Settling under gravity with the material's friction.
    Rain,
    /// Settling under gravity with `deposit_friction`, then with the material's.
    Deposit,
    /// Compaction by the lids with the cell flat, then raising the cell to vertical: the
    /// study's preparation, and the default.
    #[default]
    Tilt,
}

impl Protocol {
    /// The protocol's name as a scene writes it.
    pub fn name(self) -> &'static str {
        match self {
            Protocol::Rain => "Rain",
            Protocol::Deposit => "Deposit",
            Protocol::Tilt => "Tilt",
        }
    }
}

impl Preparation {
    /// Substeps of `Tilt`'s raising of the cell at the substep `dt` (at least one).
    pub fn tilt_substeps(&self, dt: f64) -> usize {
        (self.tilt_time / dt).ceil().max(1.0) as usize
    }
}

impl Default for Preparation {
    fn default() -> Self {
        Preparation {
            protocol: Protocol::Tilt,
            deposit_friction: 0.0,
            tilt_time: 1.0,
            press_speed: 10.0,
        }
    }
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            name: "intruder".into(),
            seed: 1,
            discs: Discs::default(),
            cell: Cell::default(),
            intruder: Intruder::default(),
            lids: Lids::default(),
            material: Material::default(),
            solver: Solver::default(),
            packing: Preparation::default(),
            output: PathBuf::from("output"),
        }
    }
}

impl Default for Discs {
    fn default() -> Self {
        Discs {
            count: 5500,
            small_diameter: 1.0,
            large_diameter: 1.25,
            number_ratio: (10.0, 7.0),
            density: 8500.0,
        }
    }
}

impl Default for Cell {
    fn default() -> Self {
        Cell {
            width: 125.0,
            height: 75.0,
        }
    }
}

impl Default for Intruder {
    fn default() -> Self {
        Intruder {
            width: 10.0,
            tip_height: 20.0,
            step: 1.0 / 16.0,
            steps: 160,
        }
    }
}

impl Default for Lids {
    fn default() -> Self {
        Lids {
            count: 5,
            weight: 0.25,
            thickness: 2.0,
        }
    }
}

impl Default for Material {
    fn default() -> Self {
        Material {
            friction: 0.13,
            wall_friction: 0.13,
            restitution: 0.0,
        }
    }
}

impl Default for Solver {
    fn default() -> Self {
        Solver {
            dt: 0.25e-3,
            iterations: 4,
            contact_frequency: 4000.0,
            contact_damping: 1.0,
            static_contact_frequency: 8000.0,
            max_corrective_velocity: 50.0,
            sleep_velocity: 2.0,
            sleep_time: 0.005,
            max_substeps: 16000,
            packing_max_substeps: 80000,
        }
    }
}

/// Counts (discs, steps, lids, iterations, bounds, the seed) read as whole numbers: a
/// fraction or a negative number is refused as such, where the RON parser alone would
/// stop at the decimal point with "Expected comma".
mod whole {
    use serde::de::{self, Deserializer, Visitor};

    /// A whole number `>= 0` that fits `T`.
    pub fn number<'de, D, T>(d: D) -> Result<T, D::Error>
    where
        D: Deserializer<'de>,
        T: TryFrom<u64>,
    {
        let n = d.deserialize_any(Whole)?;
        T::try_from(n).map_err(|_| de::Error::custom(format!("{n} is too large for this count")))
    }

    struct Whole;

    impl Visitor<'_> for Whole {
        type Value = u64;

        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a whole number >= 0")
        }

        fn visit_u64<E: de::Error>(self, v: u64) -> Result<u64, E> {
            Ok(v)
        }

        fn visit_i64<E: de::Error>(self, v: i64) -> Result<u64, E> {
            u64::try_from(v)
                .map_err(|_| E::custom(format!("expected a whole number >= 0, found {v}")))
        }

        fn visit_u128<E: de::Error>(self, v: u128) -> Result<u64, E> {
            u64::try_from(v).map_err(|_| E::custom(format!("{v} is too large for this count")))
        }

        fn visit_i128<E: de::Error>(self, v: i128) -> Result<u64, E> {
            u64::try_from(v).map_err(|_| {
                E::custom(format!(
                    "expected a whole number >= 0 that fits 64 bits, found {v}"
                ))
            })
        }

        fn visit_f64<E: de::Error>(self, v: f64) -> Result<u64, E> {
            // 5500.0 is a whole number; 500.5 and 1e300 are not counts.
            if v.fract() == 0.0 && (0.0..=9.007e15).contains(&v) {
                Ok(v as u64)
            } else {
                Err(E::custom(format!(
                    "expected a whole number >= 0, found {}",
                    super::super::validate::number(v)
                )))
            }
        }
    }
}

/// Why a scene could not be read or accepted. Every message names the file and, for a
/// syntax error, the line and column; for a bad value, the field and what is allowed.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{path}: cannot read the scene: {source}")]
    Io {
        /// The scene file.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// The file is not valid RON for the scene schema (syntax error, unknown field, wrong type).
    #[error("{path}:{line}:{column}: {message}")]
    Syntax {
        /// The scene file.
        path: PathBuf,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// What the parser found wrong.
        message: String,
    },
    /// A field holds a value outside its allowed range.
    #[error("{path}: field `{field}` = {value}: {allowed}")]
    Invalid {
        /// The scene file (or `<scene>` for a scene built in code).
        path: PathBuf,
        /// Path of the field in the scene, e.g. `intruder.width`.
        field: String,
        /// The value found.
        value: String,
        /// What is allowed.
        allowed: String,
    },
}

/// What a scene resolves to: the numbers a user checks before a long run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Resolved {
    /// Number of small discs.
    pub small_discs: usize,
    /// Number of large discs.
    pub large_discs: usize,
    /// Total area of all discs, `d_g^2`.
    pub disc_area: f64,
    /// Predicted height of the settled pile above the floor, `d_g`, at the packing
    /// fraction [`EXPECTED_PACKING_FRACTION`].
    pub expected_pile_height: f64,
    /// Height of the floor in the frame of the run (the tip starts at `y = 0`), `d_g`.
    pub floor_y: f64,
    /// Final tip height, `d_g`.
    pub final_tip_y: f64,
    /// Total withdrawal, `d_g`.
    pub withdrawal: f64,
}

impl Scene {
    /// Reads and validates a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            path: path.to_owned(),
            source,
        })?;
        Scene::parse(&text, path)
    }

    /// Parses and validates scene text; `path` is only used in messages.
    pub fn parse(text: &str, path: &Path) -> Result<Scene, SceneError> {
        let scene: Scene =
            ron::Options::default()
                .from_str(text)
                .map_err(|e: ron::error::SpannedError| SceneError::Syntax {
                    path: path.to_owned(),
                    line: e.position.line,
                    column: e.position.col,
                    message: e.code.to_string(),
                })?;
        scene.validate().map_err(|e| SceneError::Invalid {
            path: path.to_owned(),
            field: e.field,
            value: e.value,
            allowed: e.allowed,
        })?;
        Ok(scene)
    }

    /// The scene as RON text, fully resolved (every field written).
    pub fn to_ron(&self) -> String {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default().struct_names(true))
            .expect("a scene always serialises")
    }

    /// Number of small and large discs: the ratio applied to the count, rounded.
    pub fn disc_numbers(&self) -> (usize, usize) {
        let (rs, rl) = self.discs.number_ratio;
        let small = ((self.discs.count as f64) * rs / (rs + rl)).round() as usize;
        let small = small.min(self.discs.count);
        (small, self.discs.count - small)
    }

    /// What the scene resolves to (counts, predicted pile height, frame).
    pub fn resolve(&self) -> Resolved {
        let (small, large) = self.disc_numbers();
        let quarter_pi = std::f64::consts::FRAC_PI_4;
        let disc_area = quarter_pi
            * (small as f64 * self.discs.small_diameter.powi(2)
                + large as f64 * self.discs.large_diameter.powi(2));
        // Room taken by the intruder inside the pile: the bar up to the tip, round end.
        let d = self.intruder.width;
        let intruder_area =
            d * (self.intruder.tip_height - d / 2.0).max(0.0) + quarter_pi * d * d / 2.0;
        let expected_pile_height =
            (disc_area / EXPECTED_PACKING_FRACTION + intruder_area) / self.cell.width;
        Resolved {
            small_discs: small,
            large_discs: large,
            disc_area,
            expected_pile_height,
            floor_y: -self.intruder.tip_height,
            final_tip_y: -(self.intruder.steps as f64) * self.intruder.step,
            withdrawal: self.intruder.steps as f64 * self.intruder.step,
        }
    }

    /// The run folder for this scene and its seed under the scene's output folder.
    pub fn default_run_dir(&self) -> PathBuf {
        self.output
            .join(&self.name)
            .join(format!("seed-{}", self.seed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::template::template;

    #[test]
    fn defaults_are_the_real_setup_and_valid() {
        let s = Scene::default();
        s.validate().unwrap();
        assert_eq!(s.disc_numbers(), (3235, 2265));
        let r = s.resolve();
        // 5500 discs of mean area 0.967 d_g^2 at phi = 0.82 over 125 d_g: about 53 d_g.
        assert!((50.0..56.0).contains(&r.expected_pile_height), "{r:?}");
        assert_eq!(r.withdrawal, 10.0);
    }

    #[test]
    fn template_is_accepted_and_resolves_to_defaults() {
        let text = template("t", 7.5);
        let s = Scene::parse(&text, Path::new("t.ron")).unwrap();
        assert_eq!(s.intruder.width, 7.5);
        assert_eq!(
            Scene {
                name: "t".into(),
                intruder: Intruder {
                    width: 7.5,
                    ..Intruder::default()
                },
                ..Scene::default()
            },
            s
        );
    }

    #[test]
    fn resolved_scene_round_trips() {
        let s = Scene::default();
        let back = Scene::parse(&s.to_ron(), Path::new("x")).unwrap();
        assert_eq!(s, back);
    }
}
