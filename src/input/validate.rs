//! Validation of a scene: every field against its allowed range, the whole against the cell,
//! and the contact load against what the engine's contacts can hold. Each message names the
//! field and what is allowed.

use super::contact_load::{ContactLoad, STRONG_CHAIN_FACTOR};
use super::scene::{Protocol, Scene, MAX_FREQUENCY_STEP};
use std::fmt;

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

/// A real number as a message shows it: as written for everyday magnitudes, in scientific
/// notation when very large or very small (never a 300-digit integer).
pub fn number(value: f64) -> String {
    let a = value.abs();
    if value.is_finite() && a != 0.0 && !(1e-4..1e7).contains(&a) {
        format!("{value:e}")
    } else {
        value.to_string()
    }
}

/// Checks that a real number is finite and strictly positive.
fn positive(field: &str, value: f64) -> Result<(), Invalid> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, number(value), "must be a finite number > 0"))
    }
}

/// Checks that a real number lies in `[lo, hi]`.
fn within(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), Invalid> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(invalid(
            field,
            number(value),
            format!("must lie in [{}, {}]", number(lo), number(hi)),
        ))
    }
}

/// Most discs a scene may hold: far beyond the study's 5500, within what one core runs.
pub const MAX_DISCS: usize = 1_000_000;

/// Most steps a withdrawal may take: the study takes 160.
pub const MAX_STEPS: usize = 100_000;

/// Longest side of the cell, `d_g`: the positions are recorded as f32, precise to about
/// 1e-4 `d_g` at this distance from the axis, well under the step that `N_A` compares with.
pub const MAX_CELL_SIDE: f64 = 2000.0;

/// Smallest step of the tip, `d_g`: `N_A` compares each disc's displacement with it, and the
/// recorded f32 positions are precise to about 4e-6 `d_g` across the full-size cell.
pub const MIN_STEP: f64 = 1e-4;

/// Range of the discs' density, kg/m^3: only ratios of masses enter, but the engine keeps
/// masses as f32, which must stay finite and far from zero.
pub const DENSITY_RANGE: (f64, f64) = (1.0, 1e5);

/// Largest part of a number ratio: ratios are only ever used divided by their sum.
pub const MAX_RATIO_PART: f64 = 1e6;

/// Largest bound of substeps of one step or one settling of the packing: 7 hours of
/// simulated time at the default time step.
pub const MAX_SUBSTEPS: usize = 100_000_000;

/// Most memory one run may need, bytes ([`Footprint`]).
pub const MAX_RUN_MEMORY: f64 = 16.0 * (1u64 << 30) as f64;

/// Most disk space one run folder may need, bytes ([`Footprint`]).
pub const MAX_RUN_DISK: f64 = 200e9;

/// What one run of a scene needs, estimated before it starts: its run folder on disk and
/// its memory at the end of the withdrawal (every recorded state and contact network, a
/// checkpoint's copy of them, and the engine). Measured on the full-size scene (a run folder
/// of 59 MB, 10 000 contacts a state), rounded up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    /// Bytes of the finished run folder, with every contact network kept (`--contacts all`).
    pub disk: f64,
    /// Bytes of memory the run holds at its largest.
    pub memory: f64,
}

/// Contacts per disc assumed by [`Footprint`] (1.84 at rest in the full-size pile).
const CONTACTS_PER_DISC: f64 = 2.0;
/// Bytes of one recorded contact: two body ids, its point, normal and force.
const CONTACT_BYTES: f64 = 4.0 * 2.0 + 4.0 * 6.0;
/// Bytes the engine holds per disc (body, collider, contact pairs, broad phase).
const ENGINE_BYTES_PER_DISC: f64 = 4096.0;

impl Footprint {
    /// The footprint of a run of `scene`.
    pub fn of(scene: &Scene) -> Footprint {
        let states = scene.intruder.steps as f64 + 1.0;
        let discs = scene.discs.count as f64;
        let positions = states * discs * 8.0 + discs * 4.0;
        let lids = states * scene.lids.count as f64 * 4.0;
        let networks = states * (discs * CONTACTS_PER_DISC * CONTACT_BYTES + 8.0);
        let recorded = positions + lids + networks + states * 200.0;
        Footprint {
            disk: recorded,
            memory: 2.0 * recorded + discs * ENGINE_BYTES_PER_DISC,
        }
    }
}

/// A number of bytes in words (`59 MB`, `1.2 GB`).
pub fn bytes_in_words(bytes: f64) -> String {
    let (value, unit) = match bytes {
        b if b >= 1e12 => (b / 1e12, "TB"),
        b if b >= 1e9 => (b / 1e9, "GB"),
        b if b >= 1e6 => (b / 1e6, "MB"),
        b => (b / 1e3, "kB"),
    };
    if value >= 100.0 {
        format!("{} {unit}", number(value.round()))
    } else {
        format!("{value:.1} {unit}")
    }
}

impl Scene {
    /// Checks every field against its allowed range and the whole against the cell: the
    /// first field found wrong is reported.
    pub fn validate(&self) -> Result<(), Invalid> {
        self.validate_name()?;
        self.validate_discs()?;
        self.validate_cell_and_intruder()?;
        self.validate_lids_and_material()?;
        self.validate_solver()?;
        self.validate_packing()?;
        self.validate_pile()?;
        self.validate_load()?;
        self.validate_footprint()
    }

    /// The name names the run folder.
    fn validate_name(&self) -> Result<(), Invalid> {
        if self.name.is_empty()
            || self.name == "."
            || self.name == ".."
            || self
                .name
                .chars()
                .any(|c| c == '/' || c == '\\' || c.is_control())
        {
            return Err(invalid(
                "name",
                format!("{:?}", self.name),
                "must be a non-empty name without slashes, not `.` or `..` (it names the run \
                 folder inside the output folder)",
            ));
        }
        Ok(())
    }

    /// The disc population.
    fn validate_discs(&self) -> Result<(), Invalid> {
        let d = &self.discs;
        if d.count == 0 || d.count > MAX_DISCS {
            return Err(invalid(
                "discs.count",
                d.count,
                format!("must be 1 to {MAX_DISCS}"),
            ));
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
        let part = 0.0..=MAX_RATIO_PART;
        if !(part.contains(&rs) && part.contains(&rl) && rs + rl > 0.0) {
            return Err(invalid(
                "discs.number_ratio",
                format!("({}, {})", number(rs), number(rl)),
                format!(
                    "must be two numbers in [0, {}], not both 0 (small : large, e.g. (10, 7))",
                    number(MAX_RATIO_PART)
                ),
            ));
        }
        let (lo, hi) = DENSITY_RANGE;
        within("discs.density", d.density, lo, hi).map_err(|e| Invalid {
            allowed: format!(
                "must lie in [{}, {}] kg/m^3 (brass: 8500; only ratios of masses enter, but \
                 the engine's f32 masses must stay finite)",
                number(lo),
                number(hi)
            ),
            ..e
        })?;
        Ok(())
    }

    /// The cell, and the intruder inside it.
    fn validate_cell_and_intruder(&self) -> Result<(), Invalid> {
        let d = &self.discs;
        for (field, side) in [
            ("cell.width", self.cell.width),
            ("cell.height", self.cell.height),
        ] {
            positive(field, side)?;
            if side > MAX_CELL_SIDE {
                return Err(invalid(
                    field,
                    number(side),
                    format!(
                        "must be at most {MAX_CELL_SIDE} d_g (positions are recorded as f32, \
                         precise to 1e-4 d_g at that distance)"
                    ),
                ));
            }
        }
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
        if i.steps > MAX_STEPS {
            return Err(invalid(
                "intruder.steps",
                i.steps,
                format!("must be at most {MAX_STEPS} (the study takes 160)"),
            ));
        }
        positive("intruder.step", i.step)?;
        if i.step < MIN_STEP {
            return Err(invalid(
                "intruder.step",
                number(i.step),
                format!(
                    "must be at least {MIN_STEP} d_g: N_A compares each disc's displacement with \
                     the step, and the recorded f32 positions are precise to about 4e-6 d_g"
                ),
            ));
        }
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
        Ok(())
    }

    /// The lids and the contact law.
    fn validate_lids_and_material(&self) -> Result<(), Invalid> {
        let d = &self.discs;
        let l = &self.lids;
        if l.count > 0 {
            within("lids.weight", l.weight, 0.0, 1000.0)?;
            positive("lids.thickness", l.thickness)?;
            let room = self.cell.height - self.intruder.tip_height - d.large_diameter;
            if l.thickness > room {
                return Err(invalid(
                    "lids.thickness",
                    number(l.thickness),
                    format!(
                        "must leave room for the discs above the tip: at most cell.height - \
                         intruder.tip_height - discs.large_diameter = {} d_g",
                        number(room)
                    ),
                ));
            }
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
        Ok(())
    }

    /// The solver settings.
    fn validate_solver(&self) -> Result<(), Invalid> {
        let s = &self.solver;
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
        let max_dt = s.max_dt();
        within("solver.dt", s.dt, 1e-7, max_dt * (1.0 + 1e-9)).map_err(|e| Invalid {
            allowed: format!(
                "must lie in [1e-7, {max_dt:.3e}] s: with contacts of {} Hz over {} iterations \
                 that is the stability limit of the contact springs (frequency x dt / \
                 iterations at most {MAX_FREQUENCY_STEP}); beyond it the pile never comes to \
                 rest. Lower solver.dt, or soften the contacts",
                s.contact_frequency.max(s.static_contact_frequency),
                s.iterations
            ),
            ..e
        })?;
        positive("solver.max_corrective_velocity", s.max_corrective_velocity)?;
        positive("solver.sleep_velocity", s.sleep_velocity)?;
        // A disc that drops freely into the room the tip left reaches this speed: a rule
        // that calls it still would end the step while the avalanche is under way.
        let fall = (2.0 * super::scene::GRAVITY * self.intruder.step).sqrt();
        if s.sleep_velocity >= fall {
            return Err(invalid(
                "solver.sleep_velocity",
                number(s.sleep_velocity),
                format!(
                    "must be below {:.1} d_g/s, the speed of a disc that has fallen one step \
                     (intruder.step = {} d_g) under gravity: a faster body is still falling",
                    fall,
                    number(self.intruder.step)
                ),
            ));
        }
        within("solver.sleep_time", s.sleep_time, 0.0, 100.0)?;
        for (field, bound) in [
            ("solver.max_substeps", s.max_substeps),
            ("solver.packing_max_substeps", s.packing_max_substeps),
        ] {
            if bound == 0 || bound > MAX_SUBSTEPS {
                return Err(invalid(
                    field,
                    bound,
                    format!("must be 1 to {MAX_SUBSTEPS}"),
                ));
            }
        }
        Ok(())
    }

    /// The preparation of the packing: its frictions, and what its protocol needs.
    fn validate_packing(&self) -> Result<(), Invalid> {
        let p = &self.packing;
        within("packing.deposit_friction", p.deposit_friction, 0.0, 10.0)?;
        if p.protocol != Protocol::Tilt {
            return Ok(());
        }
        positive("packing.tilt_time", p.tilt_time)?;
        if p.press_speed.is_nan() || p.press_speed <= 0.0 {
            return Err(invalid(
                "packing.press_speed",
                p.press_speed,
                "must be a number > 0 (d_g/s; inf: the lids fall freely)",
            ));
        }
        let substeps = p.tilt_substeps(self.solver.dt);
        if substeps > self.solver.packing_max_substeps {
            return Err(invalid(
                "packing.tilt_time",
                p.tilt_time,
                format!(
                    "the tilt takes {substeps} substeps of solver.dt = {} s, more than \
                     solver.packing_max_substeps = {}: shorten it or raise the bound",
                    self.solver.dt, self.solver.packing_max_substeps
                ),
            ));
        }
        if self.lids.count == 0 || self.lids.weight <= 0.0 {
            return Err(invalid(
                "packing.protocol",
                p.protocol.name(),
                format!(
                    "Tilt (the default) pushes the discs together with the lids while the cell \
                     lies flat, so it needs lids with a weight (lids.count = {}, lids.weight = \
                     {}); choose packing: (protocol: Rain) or Deposit for a free surface",
                    self.lids.count, self.lids.weight
                ),
            ));
        }
        Ok(())
    }

    /// The pile the discs make: it must fit under the lids and cover the tip.
    fn validate_pile(&self) -> Result<(), Invalid> {
        let (d, i, l) = (&self.discs, &self.intruder, &self.lids);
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
                    number((d.count as f64 * room / r.expected_pile_height).floor())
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
        Ok(())
    }

    /// What a run needs of the machine: refused before any work starts when it is more than
    /// one run may take.
    fn validate_footprint(&self) -> Result<(), Invalid> {
        let f = Footprint::of(self);
        if f.memory > MAX_RUN_MEMORY || f.disk > MAX_RUN_DISK {
            return Err(invalid(
                "intruder.steps",
                self.intruder.steps,
                format!(
                    "a run of {} discs over {} rest states would need about {} of memory and \
                     {} of disk, more than one run may take ({} and {}): fewer steps or discs",
                    self.discs.count,
                    self.intruder.steps + 1,
                    bytes_in_words(f.memory),
                    bytes_in_words(f.disk),
                    bytes_in_words(MAX_RUN_MEMORY),
                    bytes_in_words(MAX_RUN_DISK)
                ),
            ));
        }
        Ok(())
    }

    /// The load on the contacts, against what they hold at the solver's settings.
    fn validate_load(&self) -> Result<(), Invalid> {
        let s = &self.solver;
        let load = ContactLoad::of(self);
        if s.max_corrective_velocity < load.min_max_corrective_velocity {
            return Err(invalid(
                "solver.max_corrective_velocity",
                s.max_corrective_velocity,
                format!(
                    "must be at least {:.0} d_g/s for this load: the contacts at the floor carry \
                     about {:.0} disc weights ({:.0} in the strongest force chains), but at {} d_g/s \
                     a contact holds at most {:.0} and beyond that the pile is crushed; raise \
                     it, or lighten lids.weight (docs/decisions.md: heavy confining weights, the least corrective speed)",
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
}
