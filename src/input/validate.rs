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
        self.validate_load()
    }

    /// The name names the run folder.
    fn validate_name(&self) -> Result<(), Invalid> {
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
        Ok(())
    }

    /// The disc population.
    fn validate_discs(&self) -> Result<(), Invalid> {
        let d = &self.discs;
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
        Ok(())
    }

    /// The cell, and the intruder inside it.
    fn validate_cell_and_intruder(&self) -> Result<(), Invalid> {
        let d = &self.discs;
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
        Ok(())
    }

    /// The lids and the contact law.
    fn validate_lids_and_material(&self) -> Result<(), Invalid> {
        let d = &self.discs;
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
