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

use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};

/// Packing fraction assumed for a settled bidisperse 2D packing, used only to predict the
/// height of the pile before it is built (for `check` and for the "too many discs" test).
/// A random dense packing of bidisperse discs sits near 0.82–0.84; 0.82 is the cautious end.
pub const EXPECTED_PACKING_FRACTION: f64 = 0.82;

/// Largest time step `check` accepts, s. Measured (`tests/stability.rs` and `intruder
/// accuracy`): with the default contacts (1 kHz, damping ratio 1) a step of 1.5 ms still comes
/// to rest on the small and the full-size scene, while at 2 ms (and 2.5, 3 ms) the contacts
/// jitter, neither the packing nor any step ever reaches rest, and overlaps grow with the
/// step (0.17 `d_g` at 3 ms). The stability limit lies between 1.5 and 2 ms.
pub const MAX_DT: f64 = 1.5e-3;

/// A complete, validated description of one simulated experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scene {
    /// Name of the scene; the default run folder is `<output>/<name>/seed-<seed>`.
    pub name: String,
    /// Seed of the packing: the same scene and seed give the same packing and run, bit for bit.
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
    /// Folder under which runs of this scene are written, `<output>/<name>/seed-<seed>/`.
    pub output: PathBuf,
}

/// The disc population: two diameters mixed at random in a given number ratio.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Discs {
    /// Total number of discs.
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
    pub steps: usize,
}

/// The confining lids: rigid blocks side by side over the top of the packing, each free to
/// move vertically only, so the confining pressure stays uniform on an uneven surface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Lids {
    /// Number of blocks across the cell (0: a free surface).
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
    /// Time step of one engine substep, s.
    pub dt: f64,
    /// Solver iterations per substep.
    pub iterations: usize,
    /// Natural frequency of the contact constraint between two moving bodies, Hz: the
    /// contact stiffness. The grain time scale is sqrt(d_g/g) = 20 ms, so this must be far
    /// above 50 Hz or the pile sinks into itself.
    pub contact_frequency: f64,
    /// Damping ratio of the contact constraints (1: critical).
    pub contact_damping: f64,
    /// Natural frequency of contacts with a fixed or kinematic body (walls, floor, intruder), Hz.
    pub static_contact_frequency: f64,
    /// Largest speed at which an overlap is pushed out, `d_g`/s. It also caps the force a
    /// contact can hold at rest ([`ContactLoad`]): too low for the pile's load and the pile
    /// is crushed, so validation refuses it.
    pub max_corrective_velocity: f64,
    /// A body is still when its fastest point (centre speed plus rim speed of rotation) is
    /// slower than this, `d_g`/s.
    pub sleep_velocity: f64,
    /// A body must stay still this long before it rests, s.
    pub sleep_time: f64,
    /// Largest number of substeps one quasistatic step may take to come to rest; a step that
    /// reaches it is recorded as unsettled.
    pub max_substeps: usize,
    /// Largest number of substeps the deposit of the packing may take to come to rest.
    pub packing_max_substeps: usize,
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
            dt: 1.0e-3,
            iterations: 4,
            contact_frequency: 1000.0,
            contact_damping: 1.0,
            static_contact_frequency: 2000.0,
            max_corrective_velocity: 50.0,
            sleep_velocity: 2.0,
            sleep_time: 0.005,
            max_substeps: 4000,
            packing_max_substeps: 20000,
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

/// A field outside its allowed range, before the file name is attached.
#[derive(Debug, Clone, PartialEq)]
pub struct Invalid {
    /// Path of the field in the scene, e.g. `intruder.width`.
    pub field: String,
    /// The value found.
    pub value: String,
    /// What is allowed.
    pub allowed: String,
}

impl fmt::Display for Invalid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "field `{}` = {}: {}",
            self.field, self.value, self.allowed
        )
    }
}

fn invalid(field: &str, value: impl fmt::Display, allowed: impl Into<String>) -> Invalid {
    Invalid {
        field: field.into(),
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

/// Checks that a real number is finite and strictly positive.
fn positive(field: &str, value: f64) -> Result<(), Invalid> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, value, "must be a finite number > 0"))
    }
}

/// Checks that a real number lies in `[lo, hi]`.
fn within(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), Invalid> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(invalid(field, value, format!("must lie in [{lo}, {hi}]")))
    }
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

    /// Checks every field against its allowed range and the whole against the cell.
    pub fn validate(&self) -> Result<(), Invalid> {
        let d = &self.discs;
        if self.name.is_empty()
            || self
                .name
                .chars()
                .any(|c| c == '/' || c == '\\' || c.is_control())
        {
            return Err(invalid(
                "name",
                format!("{:?}", self.name),
                "must be a non-empty name without slashes (it names the run folder)",
            ));
        }
        if d.count == 0 {
            return Err(invalid("discs.count", d.count, "must be at least 1"));
        }
        positive("discs.small_diameter", d.small_diameter)?;
        positive("discs.large_diameter", d.large_diameter)?;
        if d.large_diameter < d.small_diameter {
            return Err(invalid(
                "discs.large_diameter",
                d.large_diameter,
                format!(
                    "must be at least discs.small_diameter = {}",
                    d.small_diameter
                ),
            ));
        }
        if d.large_diameter > 10.0 * d.small_diameter {
            return Err(invalid(
                "discs.large_diameter",
                d.large_diameter,
                "must be at most 10 times discs.small_diameter",
            ));
        }
        let (rs, rl) = d.number_ratio;
        if !(rs.is_finite() && rl.is_finite() && rs >= 0.0 && rl >= 0.0 && rs + rl > 0.0) {
            return Err(invalid(
                "discs.number_ratio",
                format!("({rs}, {rl})"),
                "must be two numbers >= 0, not both 0",
            ));
        }
        positive("discs.density", d.density)?;
        positive("cell.width", self.cell.width)?;
        positive("cell.height", self.cell.height)?;
        let i = &self.intruder;
        positive("intruder.width", i.width)?;
        if i.width >= self.cell.width - 2.0 * d.large_diameter {
            return Err(invalid(
                "intruder.width",
                i.width,
                format!(
                    "must be narrower than the cell less two large discs (< {})",
                    self.cell.width - 2.0 * d.large_diameter
                ),
            ));
        }
        positive("intruder.tip_height", i.tip_height)?;
        if i.tip_height >= self.cell.height {
            return Err(invalid(
                "intruder.tip_height",
                i.tip_height,
                format!("must be below the cell height {}", self.cell.height),
            ));
        }
        positive("intruder.step", i.step)?;
        if i.step > d.small_diameter {
            return Err(invalid(
                "intruder.step",
                i.step,
                format!(
                    "must be at most one small diameter ({}) to stay quasistatic",
                    d.small_diameter
                ),
            ));
        }
        if i.steps as f64 * i.step > i.tip_height {
            return Err(invalid(
                "intruder.steps",
                i.steps,
                format!(
                    "steps * step must not exceed intruder.tip_height = {} (the tip would pass the floor)",
                    i.tip_height
                ),
            ));
        }
        let l = &self.lids;
        if l.count > 0 {
            within("lids.weight", l.weight, 0.0, 1000.0)?;
            positive("lids.thickness", l.thickness)?;
            if self.cell.width / (l.count as f64) < 2.0 * d.large_diameter {
                return Err(invalid(
                    "lids.count",
                    l.count,
                    "each lid must be at least two large discs wide",
                ));
            }
        }
        within("material.friction", self.material.friction, 0.0, 10.0)?;
        within(
            "material.wall_friction",
            self.material.wall_friction,
            0.0,
            10.0,
        )?;
        within("material.restitution", self.material.restitution, 0.0, 1.0)?;
        let s = &self.solver;
        within("solver.dt", s.dt, 1e-6, MAX_DT).map_err(|e| Invalid {
            allowed: format!(
                "must lie in [1e-6, {MAX_DT}] s: beyond the stability limit of the stiff \
                 grain contacts (measured between 1.5 and 2 ms) the pile never comes to rest"
            ),
            ..e
        })?;
        if s.iterations == 0 || s.iterations > 1000 {
            return Err(invalid(
                "solver.iterations",
                s.iterations,
                "must be 1 to 1000",
            ));
        }
        positive("solver.contact_frequency", s.contact_frequency)?;
        positive("solver.contact_damping", s.contact_damping)?;
        positive(
            "solver.static_contact_frequency",
            s.static_contact_frequency,
        )?;
        positive("solver.max_corrective_velocity", s.max_corrective_velocity)?;
        positive("solver.sleep_velocity", s.sleep_velocity)?;
        within("solver.sleep_time", s.sleep_time, 0.0, 100.0)?;
        if s.max_substeps == 0 {
            return Err(invalid(
                "solver.max_substeps",
                s.max_substeps,
                "must be at least 1",
            ));
        }
        if s.packing_max_substeps == 0 {
            return Err(invalid(
                "solver.packing_max_substeps",
                s.packing_max_substeps,
                "must be at least 1",
            ));
        }
        let r = self.resolve();
        let room = self.cell.height - l.count.min(1) as f64 * l.thickness;
        if r.expected_pile_height > room {
            return Err(invalid(
                "discs.count",
                d.count,
                format!(
                    "too many discs for the cell: they would pile {:.1} d_g high, but only {:.1} d_g \
                     are free under the lids (fewer than about {} discs fit)",
                    r.expected_pile_height,
                    room,
                    (d.count as f64 * room / r.expected_pile_height).floor()
                ),
            ));
        }
        if r.expected_pile_height < i.tip_height + d.large_diameter {
            return Err(invalid(
                "discs.count",
                d.count,
                format!(
                    "too few discs: the pile ({:.1} d_g) would not cover the intruder tip at {} d_g",
                    r.expected_pile_height, i.tip_height
                ),
            ));
        }
        let load = ContactLoad::of(self);
        if s.max_corrective_velocity < load.min_max_corrective_velocity {
            return Err(invalid(
                "solver.max_corrective_velocity",
                s.max_corrective_velocity,
                format!(
                    "must be at least {:.0} d_g/s for this load: the contacts at the floor carry \
                     about {:.0} disc weights ({:.0} in the strongest force chains), but at {} d_g/s \
                     a contact holds at most {:.0} and beyond that the pile is crushed; raise \
                     it, or lighten lids.weight (README: Heavy confining weights)",
                    load.min_max_corrective_velocity.ceil(),
                    load.bottom_contact_load,
                    STRONG_CHAIN_FACTOR * load.bottom_contact_load,
                    s.max_corrective_velocity,
                    load.contact_hold_limit
                ),
            ));
        }
        Ok(())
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

/// The largest contact forces at rest exceed the mean force by this factor: in 2D
/// frictional packings the distribution of contact forces falls off exponentially above its
/// mean, and the strongest force chains at the floor carry 4 to 6 times the mean load.
pub const STRONG_CHAIN_FACTOR: f64 = 4.0;

/// Bottom overlap above which `check` warns that the contacts are too soft for the load, `d_g`.
pub const SOFT_CONTACT_OVERLAP: f64 = 0.02;

/// How hard the scene loads its grain contacts, against what the engine's soft contacts can
/// hold. Forces are in weights of one small disc.
///
/// The engine's contacts are damped springs (natural frequency `f`, damping ratio `z`,
/// solved on `iterations` sub-substeps of `h = dt / iterations`). At rest a contact of
/// projected mass `m` holds the force `F = m * b / (c * h)`, where `b` is the velocity at
/// which the overlap is pushed out, `erp / h` times the overlap, and `c` the contact's
/// compliance coefficient (rapier's `cfm_coeff`). That bias `b` is capped by
/// `solver.max_corrective_velocity`, so no contact can hold more than
/// `m * max_corrective_velocity / (c * h)`: a contact loaded beyond it yields, its discs
/// creep into each other step after step, and a heavily loaded pile is crushed (seen with
/// 100 times the default lid weight: discs passed through each other).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLoad {
    /// Mean normal force on a grain contact at the floor: the weight of the discs and lids
    /// above one grain's share of the floor, carried by two contacts at 30 degrees.
    pub bottom_contact_load: f64,
    /// Largest force a contact between two small discs can hold at rest.
    pub contact_hold_limit: f64,
    /// Overlap of a mean contact at the floor at rest, `d_g` (the springs' compliance).
    pub bottom_overlap: f64,
    /// The smallest `solver.max_corrective_velocity` whose hold limit covers the strongest
    /// force chains, [`STRONG_CHAIN_FACTOR`] times the mean bottom load, `d_g`/s.
    pub min_max_corrective_velocity: f64,
}

impl ContactLoad {
    /// The contact load of a scene, from its discs, lids and solver settings.
    pub fn of(scene: &Scene) -> ContactLoad {
        let s = &scene.solver;
        let d = &scene.discs;
        let h = s.dt / s.iterations as f64;
        let omega = 2.0 * std::f64::consts::PI * s.contact_frequency;
        let zeta = s.contact_damping;
        // rapier's SpringCoefficients::erp and cfm_coeff, on the solver's sub-substep.
        let erp = h * omega / (h * omega + 2.0 * zeta);
        let inv_erp_minus_one = 1.0 / erp - 1.0;
        let cfm_coeff =
            inv_erp_minus_one * inv_erp_minus_one / ((1.0 + inv_erp_minus_one) * 4.0 * zeta * zeta);
        let g = crate::world::GRAVITY;
        // Projected mass of a contact between two equal discs: half a disc's mass.
        let hold_per_bias = 0.5 / (cfm_coeff * h * g);
        let contact_hold_limit = hold_per_bias * s.max_corrective_velocity;
        let overlap_per_load = 1.0 / (hold_per_bias * erp / h);
        let r = scene.resolve();
        let small_area = std::f64::consts::FRAC_PI_4 * d.small_diameter * d.small_diameter;
        let lid_weight = if scene.lids.count > 0 {
            scene.lids.weight
        } else {
            0.0
        };
        let weight_per_width = r.disc_area / small_area * (1.0 + lid_weight) / scene.cell.width;
        let n = (r.small_discs + r.large_discs).max(1) as f64;
        let mean_diameter =
            (r.small_discs as f64 * d.small_diameter + r.large_discs as f64 * d.large_diameter) / n;
        let bottom_contact_load =
            weight_per_width * mean_diameter / (2.0 * (std::f64::consts::PI / 6.0).cos());
        ContactLoad {
            bottom_contact_load,
            contact_hold_limit,
            bottom_overlap: bottom_contact_load * overlap_per_load,
            min_max_corrective_velocity: STRONG_CHAIN_FACTOR * bottom_contact_load / hold_per_bias,
        }
    }
}

/// A commented scene template for an intruder of width `width`, accepted by `check`: the
/// full-size set-up of the study with every field written out and explained.
pub fn template(name: &str, width: f64) -> String {
    let s = Scene::default();
    format!(
        r#"// Scene of the intruder-withdrawal experiment. Lengths in d_g (small disc diameter,
// 4 mm), times in seconds. Any field left out takes the default shown here.
Scene(
    name: "{name}",
    // Seed of the packing: same scene and seed, same run, bit for bit.
    seed: {seed},
    discs: (
        count: {count},              // total number of discs
        small_diameter: {sd:?},      // d_g
        large_diameter: {ld:?},     // d_g
        number_ratio: ({rs:?}, {rl:?}),  // small : large, mixed at random
        density: {rho:?},         // kg/m^3 (nickel-plated brass)
    ),
    cell: (
        width: {cw:?},   // between the side walls, d_g
        height: {ch:?},   // floor to the top of the walls, d_g
    ),
    intruder: (
        width: {width:?},      // D, also the diameter of the round tip, d_g
        tip_height: {th:?}, // initial tip height above the floor, d_g
        step: {st:?},   // withdrawal per quasistatic step, d_g (1/16)
        steps: {steps},      // number of steps: 160 x 1/16 = 10 d_g in all
    ),
    lids: (
        count: {lc},        // blocks side by side, each moving vertically only
        weight: {lw:?},    // total weight of the blocks / total weight of the discs
        thickness: {lt:?},  // height of a block, d_g
    ),
    material: (
        friction: {mf:?},       // Coulomb, disc-disc and disc-lid
        wall_friction: {mw:?},  // Coulomb, disc-wall, disc-floor, disc-intruder
        restitution: {mr:?},     // inelastic contacts
    ),
    solver: (
        dt: {dt:?},                      // s per engine substep
        iterations: {it},                   // solver iterations per substep
        contact_frequency: {cf:?},       // Hz, contact stiffness between moving bodies
        contact_damping: {cd:?},            // damping ratio of contacts
        static_contact_frequency: {sf:?}, // Hz, contacts with walls and the intruder
        max_corrective_velocity: {mc:?},   // d_g/s, speed at which overlaps are pushed out; caps contact forces
        sleep_velocity: {sv:?},             // d_g/s, a body whose every point is slower is still
        sleep_time: {stime:?},                // s a body must stay still to be at rest
        max_substeps: {ms},              // a step not at rest after this many is unsettled
        packing_max_substeps: {pms},     // the same bound for the deposit of the packing
    ),
    output: "output",
)
"#,
        seed = s.seed,
        count = s.discs.count,
        sd = s.discs.small_diameter,
        ld = s.discs.large_diameter,
        rs = s.discs.number_ratio.0,
        rl = s.discs.number_ratio.1,
        rho = s.discs.density,
        cw = s.cell.width,
        ch = s.cell.height,
        th = s.intruder.tip_height,
        st = s.intruder.step,
        steps = s.intruder.steps,
        lc = s.lids.count,
        lw = s.lids.weight,
        lt = s.lids.thickness,
        mf = s.material.friction,
        mw = s.material.wall_friction,
        mr = s.material.restitution,
        dt = s.solver.dt,
        it = s.solver.iterations,
        cf = s.solver.contact_frequency,
        cd = s.solver.contact_damping,
        sf = s.solver.static_contact_frequency,
        mc = s.solver.max_corrective_velocity,
        sv = s.solver.sleep_velocity,
        stime = s.solver.sleep_time,
        ms = s.solver.max_substeps,
        pms = s.solver.packing_max_substeps,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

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
