//! The LAMMPS input of a scene: what `intruder export SCENE --lammps --out DIR` writes.
//!
//! ```text
//! DIR/deck.lammps     the deck: units, dimension, box and atoms (read_data), then model.lammps
//! DIR/model.lammps    the model: contacts, walls, floor, intruder, lids, integration, the
//!                     quantities of the rule of rest (also read after a restart)
//! DIR/data.lammps     state 0: the discs (ids 1..N in the population's order, type 1) and
//!                     the particles of the lids (type 2, one id range per lid)
//! DIR/dem.json        the numbers of the quasistatic loop and of the geometry, for the driver
//! DIR/scene.ron       the fully resolved scene (its seed is state 0's), for run.ron
//! DIR/settings.ron    the model's settings as run.ron's `source: Dem(..)` records them
//! DIR/scene.json      the same two, as run.json records them
//! DIR/settings.json
//! ```
//!
//! The geometry is the one [`crate::sim::world`] builds for rapier, in the run's frame (`x`
//! from the intruder's axis, `y` up from the tip's initial height): side walls at `x =
//! +-W/2` (`fix wall/gran`, planes), the floor at `y = -tip_height` in two pieces that leave
//! the slot `|x| < D/2` (two blocks, `fix wall/gran/region`), the intruder as a moving
//! granular wall of two regions (a block `|x| <= D/2` below the centre of the tip's
//! half-disc, and that half-disc's cylinder, each its own fix; their displacement is the
//! variable `tip_y`), the lids as
//! rigid bodies of particles (`fix rigid`, vertical force only, no torque). Every file is
//! written under a temporary name and renamed into place.

use super::{
    DemError, Model, State0, BAND_MARGIN, DAMPING_RATIO, LID_PARTICLE_RADIUS, LID_PARTICLE_SPACING,
    MOVE_TIME, SAMPLE_EVERY, WINDOWS_PER_SLEEP_TIME,
};
use crate::input::scene::{Scene, GRAVITY};
use crate::output::atomic::write_atomic;
use crate::output::record_error::RecordError;
use crate::output::run_record::DemSettings;
use crate::sim::world::{areal_density, CellGeometry};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Names of the files of an export.
pub mod files {
    /// The deck LAMMPS runs.
    pub const DECK: &str = "deck.lammps";
    /// The model, included by the deck and after a restart.
    pub const MODEL: &str = "model.lammps";
    /// State 0's atoms.
    pub const DATA: &str = "data.lammps";
    /// The numbers of the loop, for the driver.
    pub const PARAMETERS: &str = "dem.json";
    /// The resolved scene.
    pub const SCENE: &str = "scene.ron";
    /// The settings as `run.ron` records them.
    pub const SETTINGS: &str = "settings.ron";
    /// The resolved scene as `run.json` records it.
    pub const SCENE_JSON: &str = "scene.json";
    /// The settings as `run.json` records them.
    pub const SETTINGS_JSON: &str = "settings.json";
}

/// LAMMPS atom type of the discs.
pub const DISC_TYPE: usize = 1;
/// LAMMPS atom type of the lid particles.
pub const LID_TYPE: usize = 2;

/// One lid as rigid body of particles: a row of `count` particles of radius
/// [`LID_PARTICLE_RADIUS`] whose lowest points lie on the lid's bottom face and whose
/// outermost rims are the lid's ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidBody {
    /// Left and right ends, `d_g`.
    pub x_range: [f64; 2],
    /// Height of the bottom face, `d_g`.
    pub bottom_y: f64,
    /// Number of particles.
    pub count: usize,
    /// Distance between neighbouring centres, `d_g` (0 for a single particle).
    pub spacing: f64,
    /// Mass of the whole lid, engine mass unit.
    pub mass: f64,
    /// LAMMPS id of its first particle (the others follow).
    pub first_id: usize,
}

impl LidBody {
    /// Centres of its particles, `d_g`.
    pub fn centres(&self) -> impl Iterator<Item = [f64; 2]> + '_ {
        let y = self.bottom_y + LID_PARTICLE_RADIUS;
        (0..self.count).map(move |k| {
            [
                if self.count == 1 {
                    (self.x_range[0] + self.x_range[1]) / 2.0
                } else {
                    self.x_range[0] + LID_PARTICLE_RADIUS + k as f64 * self.spacing
                },
                y,
            ]
        })
    }
}

/// The lids of a scene with the bottoms of state 0, as rigid bodies of particles, their ids
/// following the `discs` discs.
pub fn lid_bodies(scene: &Scene, bottoms: &[f32], discs: usize) -> Vec<LidBody> {
    let specs = crate::sim::packing::lids(scene, 0.0);
    let mut first_id = discs + 1;
    specs
        .iter()
        .zip(bottoms)
        .map(|(spec, &bottom)| {
            let x_range = [spec.x_range[0] as f64, spec.x_range[1] as f64];
            let span = x_range[1] - x_range[0] - 2.0 * LID_PARTICLE_RADIUS;
            let (count, spacing) = if span <= 0.0 {
                (1, 0.0)
            } else {
                let gaps = (span / LID_PARTICLE_SPACING).ceil().max(1.0) as usize;
                (gaps + 1, span / gaps as f64)
            };
            let body = LidBody {
                x_range,
                bottom_y: bottom as f64,
                count,
                spacing,
                mass: spec.mass as f64,
                first_id,
            };
            first_id += count;
            body
        })
        .collect()
}

/// The numbers of the rule of rest and of the loop, in time steps of the model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Loop {
    /// Time steps over which the tip moves by one step.
    pub move_steps: usize,
    /// Time steps of a window of the rule of rest (a multiple of [`SAMPLE_EVERY`]).
    pub window: usize,
    /// Consecutive still windows that make a rest (their time is at least the sleep time).
    pub windows_needed: usize,
    /// Longest settling of one step, time steps (a whole number of windows).
    pub max_step_steps: usize,
    /// Longest settling of state 0, time steps (a whole number of windows).
    pub max_state0_steps: usize,
}

impl Loop {
    /// The loop of `scene` at the model's time step: the scene's rule of rest and bounds
    /// (`solver.max_substeps` and `packing_max_substeps` substeps of `solver.dt` each, as
    /// simulated time).
    pub fn of(scene: &Scene, model: &Model) -> Loop {
        let s = &scene.solver;
        let sleep_steps = s.sleep_time / model.dt;
        let samples = ((sleep_steps / WINDOWS_PER_SLEEP_TIME as f64) / SAMPLE_EVERY as f64).round();
        let window = SAMPLE_EVERY * (samples.max(1.0) as usize);
        let windows_needed = (sleep_steps / window as f64).ceil().max(1.0) as usize;
        let windows_of = |time: f64| ((time / model.dt) / window as f64).ceil().max(1.0) as usize;
        Loop {
            move_steps: ((MOVE_TIME / model.dt).round() as usize).max(1),
            window,
            windows_needed,
            max_step_steps: window * windows_of(s.max_substeps as f64 * s.dt),
            max_state0_steps: window * windows_of(s.packing_max_substeps as f64 * s.dt),
        }
    }
}

/// What an export wrote.
#[derive(Debug, Clone)]
pub struct Export {
    /// The folder.
    pub dir: PathBuf,
    /// Number of discs.
    pub discs: usize,
    /// Number of lid particles.
    pub lid_particles: usize,
    /// The model.
    pub model: Model,
    /// The loop.
    pub lp: Loop,
}

/// A number as LAMMPS and JSON read it back exactly: Rust's shortest round-trip form.
fn num(x: f64) -> String {
    format!("{x:?}")
}

/// What the model file, the parameters and the settings are written from.
struct Deck<'a> {
    /// The scene, with the packing's seed.
    scene: &'a Scene,
    /// The contact law and time step.
    model: Model,
    /// The withdrawal loop's counts of time steps.
    lp: Loop,
    /// The lids as rigid rows of particles.
    lids: Vec<LidBody>,
    /// The state the run starts from.
    state0: &'a State0,
}

impl<'a> Deck<'a> {
    fn parts(&self) -> (&'a Scene, &Model, &Loop, &[LidBody], &'a State0) {
        (self.scene, &self.model, &self.lp, &self.lids, self.state0)
    }
}

/// Writes the LAMMPS input of `scene` from `state0` into `dir` (created).
pub fn write(scene: &Scene, state0: &State0, dir: &Path) -> Result<Export, DemError> {
    std::fs::create_dir_all(dir).map_err(|source| DemError::Io {
        path: dir.to_owned(),
        source,
    })?;
    let mut scene = scene.clone();
    scene.seed = state0.seed;
    let model = Model::of(&scene);
    let lp = Loop::of(&scene, &model);
    let discs = state0.positions.len();
    let lids = lid_bodies(&scene, &state0.lid_bottoms, discs);
    let lid_particles: usize = lids.iter().map(|l| l.count).sum();
    let put = |name: &str, text: String| -> Result<(), DemError> {
        write_atomic(&dir.join(name), |w| {
            std::io::Write::write_all(w, text.as_bytes())
        })
        .map_err(RecordError::from)?;
        Ok(())
    };
    put(files::DATA, data_file(&scene, state0, &lids))?;
    put(files::DECK, deck_file(&scene))?;
    let deck = Deck {
        scene: &scene,
        model,
        lp,
        lids,
        state0,
    };
    put(files::MODEL, model_file(&deck))?;
    put(files::PARAMETERS, parameters(&deck))?;
    put(files::SCENE, scene.to_ron())?;
    put(
        files::SCENE_JSON,
        serde_json::to_string_pretty(&scene).expect("a scene always serialises"),
    )?;
    let settings = settings(&deck);
    let text = ron::ser::to_string_pretty(&settings, ron::ser::PrettyConfig::default())
        .expect("the settings always serialise");
    put(files::SETTINGS, text)?;
    put(
        files::SETTINGS_JSON,
        serde_json::to_string_pretty(&settings).expect("the settings always serialise"),
    )?;
    Ok(Export {
        dir: dir.to_owned(),
        discs,
        lid_particles,
        model: deck.model,
        lp: deck.lp,
    })
}

/// The box: the cell between its walls, from just below the floor to a cell's height above
/// the top of the walls or of the lids (as rapier's walls rise), periodic along `z` as 2D
/// needs.
fn box_bounds(scene: &Scene, state0: &State0) -> [f64; 4] {
    let cell = CellGeometry::of(scene);
    let highest = state0
        .positions
        .iter()
        .zip(&state0.radii)
        .map(|(p, &r)| (p[1] + r) as f64)
        .chain(
            state0
                .lid_bottoms
                .iter()
                .map(|&b| b as f64 + 2.0 * LID_PARTICLE_RADIUS),
        )
        .fold(cell.top_y, f64::max);
    [
        -cell.half_width - 1.0,
        cell.half_width + 1.0,
        cell.floor_y - 1.0,
        highest + scene.cell.height,
    ]
}

fn data_file(scene: &Scene, state0: &State0, lids: &[LidBody]) -> String {
    let [xlo, xhi, ylo, yhi] = box_bounds(scene, state0);
    let atoms = state0.positions.len() + lids.iter().map(|l| l.count).sum::<usize>();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "intruder {}: state 0 of scene {} (lengths d_g; columns: id type diameter density x y z)\n",
        crate::output::run_record::INTRUDER_VERSION,
        scene.name
    );
    let _ = writeln!(s, "{atoms} atoms\n2 atom types\n");
    let _ = writeln!(s, "{} {} xlo xhi", num(xlo), num(xhi));
    let _ = writeln!(s, "{} {} ylo yhi", num(ylo), num(yhi));
    let _ = writeln!(s, "-0.5 0.5 zlo zhi\n\nAtoms # sphere\n");
    // The density column is overwritten by model.lammps (`set ... density/disc` and the lid
    // particles' masses); 1 keeps read_data content.
    for (i, (p, r)) in state0.positions.iter().zip(&state0.radii).enumerate() {
        let _ = writeln!(s, "{} {DISC_TYPE} {} 1 {} {} 0", i + 1, 2.0 * r, p[0], p[1]);
    }
    for lid in lids {
        for (k, c) in lid.centres().enumerate() {
            let _ = writeln!(
                s,
                "{} {LID_TYPE} {} 1 {} {} 0",
                lid.first_id + k,
                num(2.0 * LID_PARTICLE_RADIUS),
                num(c[0]),
                num(c[1])
            );
        }
    }
    s
}

fn deck_file(scene: &Scene) -> String {
    format!(
        "# intruder {}: the DEM yardstick's deck for scene {} (docs/dem.md).\n\
         # Run by dem/driver.py, which carries out the quasistatic loop; by hand:\n\
         #   lmp -in deck.lammps   (sets up state 0; nothing moves until a run command)\n\
         # Units: lj, read as lengths in d_g, times in s, masses in the unit in which a disc\n\
         # of radius r weighs pi r^2 density/1000 (rapier's world); gravity {} d_g/s^2.\n\
         units lj\n\
         dimension 2\n\
         boundary f f p\n\
         atom_style sphere\n\
         atom_modify map array\n\
         read_data {}\n\
         include {}\n",
        crate::output::run_record::INTRUDER_VERSION,
        scene.name,
        num(GRAVITY),
        files::DATA,
        files::MODEL
    )
}

fn model_file(deck: &Deck) -> String {
    let (scene, model, lp, lids, state0) = deck.parts();
    let cell = CellGeometry::of(scene);
    let m = &scene.material;
    let hw = cell.half_width;
    let r = scene.intruder.width / 2.0;
    let floor = cell.floor_y;
    let r_max = state0.radii.iter().copied().fold(0.0f32, f32::max) as f64;
    let law = |mu: f64| {
        format!(
            "hooke/history {} {} {} {} {} 1",
            num(model.kn),
            num(model.kt),
            num(model.gamma_n),
            num(model.gamma_t),
            num(mu)
        )
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# intruder {}: the model of scene {} (docs/dem.md). Read by deck.lammps after\n\
         # read_data, and by dem/driver.py after read_restart.\n",
        crate::output::run_record::INTRUDER_VERSION,
        scene.name
    );
    let _ = writeln!(s, "comm_modify vel yes\nthermo_modify lost error\n");
    let _ = writeln!(
        s,
        "# Groups: the discs, and each lid's particles.\n\
         group discs type {DISC_TYPE}\n\
         group lid_particles type {LID_TYPE}"
    );
    for (k, lid) in lids.iter().enumerate() {
        let _ = writeln!(
            s,
            "group lid{} id {}:{}",
            k + 1,
            lid.first_id,
            lid.first_id + lid.count - 1
        );
    }
    let _ = writeln!(
        s,
        "\n# Masses: a disc of radius r weighs pi r^2 {}; a lid its share of {} x the\n\
         # discs' weight, spread evenly over its particles.\n\
         set group discs density/disc {}",
        num(areal_density(scene) as f64),
        num(scene.lids.weight),
        num(areal_density(scene) as f64)
    );
    for (k, lid) in lids.iter().enumerate() {
        let _ = writeln!(
            s,
            "set group lid{} mass {}",
            k + 1,
            num(lid.mass / lid.count as f64)
        );
    }
    let excludes: String = (1..=lids.len())
        .map(|k| format!(" exclude group lid{k} lid{k}"))
        .collect();
    let _ = writeln!(
        s,
        "\n# Contacts (Cundall-Strack): k_n = {} weights of a small disc per d_g, k_t = 2/7 k_n,\n\
         # gamma_n critical (damping ratio {}) for two small discs, gamma_t = gamma_n/2, Coulomb\n\
         # {} between discs and between discs and lids; the particles of one lid never\n\
         # touch each other (excluded). Contact time {} s, time step {} s.\n\
         neighbor 0.1 bin\n\
         neigh_modify delay 0 every 1 check yes{excludes}\n\
         pair_style gran/{}\n\
         pair_coeff * *\n\
         timestep {}\n\
         fix gravity all gravity {} vector 0 -1 0\n",
        num(super::STIFFNESS_IN_WEIGHTS),
        num(DAMPING_RATIO),
        num(m.friction),
        num(model.contact_time),
        num(model.dt),
        law(m.friction),
        num(model.dt),
        num(GRAVITY)
    );
    let _ = writeln!(
        s,
        "# The side walls: planes at x = +-{hw} (Coulomb {}).\n\
         fix walls discs wall/gran {} xplane {} {} contacts\n",
        num(m.wall_friction),
        law(m.wall_friction),
        num(-hw),
        num(hw)
    );
    // Regions are solids here; `side out` makes their outside the discs' space, and the
    // intersection of the two outsides is the outside of the two pieces together.
    let _ = writeln!(
        s,
        "# The floor at y = {floor}, in two pieces that leave the slot |x| < {r} for the\n\
         # intruder. Only the discs in the band near_floor (renewed by the driver every\n\
         # window) are tested against it: testing a region costs as much as a contact.\n\
         region floor_left block INF {} INF {} INF INF units box side out\n\
         region floor_right block {} INF INF {} INF INF units box side out\n\
         region floor intersect 2 floor_left floor_right\n\
         region floor_band block INF INF INF {} INF INF units box\n\
         group near_floor region floor_band\n\
         fix floor near_floor wall/gran/region {} region floor contacts\n",
        num(-r),
        num(floor),
        num(r),
        num(floor),
        num(floor + r_max + BAND_MARGIN),
        law(m.wall_friction)
    );
    // Two primitive regions, each moved by tip_y, each with its own fix: LAMMPS gives a
    // wall fix the wall's velocity only from the motion of the fix's own region, and an
    // intersection of moving regions has none of its own (Region::velocity_contact), so
    // one wall over `intersect 2 bar tip` moves without dragging the discs by friction.
    // The discs are split by the height of their centre against the tip's centre, where
    // the stadium's side meets its cap: below it a disc's nearest point of the intruder
    // lies on a straight side, above it on the cap. A wall fix takes no dynamic group, so
    // the driver sorts them with the bands, every window; within a window the tip moves
    // at most 0.03 d_g, and a disc it passes meets the bar's top corner instead of the
    // cap, which lies within 0.03^2 / D of it there (4e-4 d_g at D = 2.5).
    let _ = writeln!(
        s,
        "# The intruder: the bar |x| <= {r} below the centre (0, {c}) of its round tip, and\n\
         # the tip's cylinder of radius {r}; both move down by the variable tip_y (the tip's\n\
         # height, 0 at the start), which the driver sets at every step. The band\n\
         # near_intruder holds the discs that can reach it: those whose centre lies below\n\
         # the tip's centre touch the bar's sides (near_bar), the others the tip (near_tip),\n\
         # sorted again with the bands.\n\
         variable tip_y equal 0.0\n\
         region bar block {} {r} INF {c} INF INF units box move NULL v_tip_y NULL side out\n\
         region tip cylinder z 0 {c} {r} INF INF units box move NULL v_tip_y NULL side out\n\
         region below_tip block INF INF INF {c} INF INF units box move NULL v_tip_y NULL\n\
         region intruder_band block {} {} INF {} INF INF units box\n\
         group near_intruder region intruder_band\n\
         group below_tip region below_tip\n\
         group near_bar intersect near_intruder below_tip\n\
         group near_tip subtract near_intruder near_bar\n\
         fix intruder_bar near_bar wall/gran/region {law} region bar contacts\n\
         fix intruder_tip near_tip wall/gran/region {law} region tip contacts\n",
        num(-r),
        num(-(r + r_max + BAND_MARGIN)),
        num(r + r_max + BAND_MARGIN),
        num(r_max + BAND_MARGIN),
        r = num(r),
        c = num(-r),
        law = law(m.wall_friction)
    );
    let _ = writeln!(
        s,
        "# Motion: discs by velocity Verlet with the inertia of a disc (I = m r^2/2); each\n\
         # lid a rigid body free to move vertically only (no horizontal force, no torque).\n\
         fix discs discs nve/sphere disc"
    );
    if !lids.is_empty() {
        let names: Vec<String> = (1..=lids.len()).map(|k| format!("lid{k}")).collect();
        let _ = writeln!(
            s,
            "fix lids lid_particles rigid group {} {} force * off on off torque * off off off",
            lids.len(),
            names.join(" ")
        );
    }
    let _ = writeln!(s, "fix flat all enforce2d\n");
    let _ = writeln!(
        s,
        "# The contact network, read by the driver at each rest state: every pair in contact\n\
         # (the two atoms; the offset x_i - x_j, the normal force, positive apart, and the\n\
         # tangential force on i), and each wall fix's per-atom contacts (the force on the\n\
         # disc and the contact point on the wall).\n\
         compute contact_atoms all property/local patom1 patom2 cutoff radius\n\
         compute contact_forces all pair/local dx dy force p1 p2 cutoff radius\n"
    );
    let _ = writeln!(
        s,
        "# The rule of rest: a step rests when no point of any disc or lid was faster than\n\
         # {} d_g/s (v_point_speed: the fastest point of a disc, centre speed plus rim speed of its\n\
         # rotation) in {} consecutive windows of {} time steps, sampled every {} steps\n\
         # (f_rest: the share of the window's samples with motion). Bound of a step: {} time\n\
         # steps, the scene's max_substeps x dt.\n\
         compute spin all property/atom omegaz\n\
         variable point_speed atom sqrt(vx*vx+vy*vy)+abs(c_spin)*radius\n\
         variable centre_speed atom sqrt(vx*vx+vy*vy)\n\
         compute fastest_point all reduce max v_point_speed\n\
         compute fastest_centre all reduce max v_centre_speed\n\
         variable moving equal c_fastest_point>{}\n\
         fix rest all ave/time {} {} {} v_moving",
        num(scene.solver.sleep_velocity),
        lp.windows_needed,
        lp.window,
        SAMPLE_EVERY,
        lp.max_step_steps,
        num(scene.solver.sleep_velocity),
        SAMPLE_EVERY,
        lp.window / SAMPLE_EVERY,
        lp.window
    );
    s
}

fn parameters(deck: &Deck) -> String {
    let (scene, model, lp, lids, state0) = deck.parts();
    let cell = CellGeometry::of(scene);
    let (m_friction, m_wall_friction) = (scene.material.friction, scene.material.wall_friction);
    let r_max = state0.radii.iter().copied().fold(0.0f32, f32::max) as f64;
    let pairs = |v: Vec<String>| format!("[{}]", v.join(", "));
    let lid_ids = pairs(
        lids.iter()
            .map(|l| format!("[{}, {}]", l.first_id, l.first_id + l.count - 1))
            .collect(),
    );
    let lid_x = pairs(
        lids.iter()
            .map(|l| format!("[{}, {}]", num(l.x_range[0]), num(l.x_range[1])))
            .collect(),
    );
    let fields: Vec<(&str, String)> = vec![
        ("format", "2".into()),
        ("scene_name", format!("{:?}", scene.name)),
        ("seed", scene.seed.to_string()),
        ("discs", state0.positions.len().to_string()),
        ("lid_ids", lid_ids),
        ("lid_x_ranges", lid_x),
        ("lid_particle_radius", num(LID_PARTICLE_RADIUS)),
        ("lid_thickness", num(scene.lids.thickness)),
        ("half_width", num(cell.half_width)),
        ("floor_y", num(cell.floor_y)),
        ("intruder_width", num(scene.intruder.width)),
        ("r_max", num(r_max)),
        ("band_margin", num(BAND_MARGIN)),
        ("dt", num(model.dt)),
        ("step", num(scene.intruder.step)),
        ("steps", scene.intruder.steps.to_string()),
        ("move_steps", lp.move_steps.to_string()),
        ("window", lp.window.to_string()),
        ("windows_needed", lp.windows_needed.to_string()),
        ("max_step_steps", lp.max_step_steps.to_string()),
        ("max_state0_steps", lp.max_state0_steps.to_string()),
        ("sleep_velocity", num(scene.solver.sleep_velocity)),
        (
            "weight_unit",
            num(crate::sim::world::World::weight_unit(scene)),
        ),
        ("friction", num(m_friction)),
        ("wall_friction", num(m_wall_friction)),
        ("deck", format!("{:?}", files::DECK)),
        ("model", format!("{:?}", files::MODEL)),
        ("scene", format!("{:?}", files::SCENE)),
        ("settings", format!("{:?}", files::SETTINGS)),
        ("scene_json", format!("{:?}", files::SCENE_JSON)),
        ("settings_json", format!("{:?}", files::SETTINGS_JSON)),
        (
            "intruder_version",
            format!("{:?}", crate::output::run_record::INTRUDER_VERSION),
        ),
    ];
    let body: Vec<String> = fields
        .iter()
        .map(|(k, v)| format!("  {k:?}: {v}"))
        .collect();
    format!("{{\n{}\n}}\n", body.join(",\n"))
}

fn settings(deck: &Deck) -> DemSettings {
    let (scene, model, lp, _, state0) = deck.parts();
    DemSettings {
        contact_model: "pair gran/hooke/history".into(),
        kn: model.kn,
        kt: model.kt,
        gamma_n: model.gamma_n,
        gamma_t: model.gamma_t,
        damping_ratio: DAMPING_RATIO,
        restitution: model.restitution,
        contact_time: model.contact_time,
        dt: model.dt,
        friction: scene.material.friction,
        wall_friction: scene.material.wall_friction,
        intruder: "moving granular wall regions (fix wall/gran/region): the bar's sides and the round tip, one fix each".into(),
        move_time: lp.move_steps as f64 * model.dt,
        lids: "rigid bodies of one row of particles (fix rigid), vertical force only".into(),
        lid_particle_radius: LID_PARTICLE_RADIUS,
        lid_particle_spacing: LID_PARTICLE_SPACING,
        rest_rule: format!(
            "every point of every disc and lid slower than sleep_velocity in {} consecutive \
             windows of {} time steps, sampled every {} steps",
            lp.windows_needed, lp.window, SAMPLE_EVERY
        ),
        sleep_velocity: scene.solver.sleep_velocity,
        sleep_time: lp.windows_needed as f64 * lp.window as f64 * model.dt,
        max_step_time: lp.max_step_steps as f64 * model.dt,
        max_state0_time: lp.max_state0_steps as f64 * model.dt,
        state0: state0.origin.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rest_rule_covers_the_sleep_time_in_whole_windows() {
        let scene = Scene::default();
        let model = Model::of(&scene);
        let lp = Loop::of(&scene, &model);
        assert_eq!(lp.window % SAMPLE_EVERY, 0);
        let still = (lp.windows_needed * lp.window) as f64 * model.dt;
        assert!(still >= scene.solver.sleep_time, "{still}");
        assert!(still < scene.solver.sleep_time + lp.window as f64 * model.dt);
        let bound = scene.solver.max_substeps as f64 * scene.solver.dt;
        assert!(lp.max_step_steps as f64 * model.dt >= bound);
        assert_eq!(lp.max_step_steps % lp.window, 0);
        assert!((lp.move_steps as f64 * model.dt - MOVE_TIME).abs() <= model.dt);
    }

    #[test]
    fn a_lid_is_a_row_of_particles_from_end_to_end_on_its_bottom() {
        let scene = Scene::default();
        let bottoms = [40.0f32, 40.5, 41.0, 40.25, 39.75];
        let lids = lid_bodies(&scene, &bottoms, 5500);
        let specs = crate::sim::packing::lids(&scene, 0.0);
        let mut next_id = 5501;
        for ((lid, spec), &bottom) in lids.iter().zip(&specs).zip(&bottoms) {
            assert_eq!(lid.first_id, next_id);
            next_id += lid.count;
            let c: Vec<[f64; 2]> = lid.centres().collect();
            assert_eq!(c.len(), lid.count);
            let r = LID_PARTICLE_RADIUS;
            assert!((c[0][0] - r - spec.x_range[0] as f64).abs() < 1e-9);
            assert!((c[c.len() - 1][0] + r - spec.x_range[1] as f64).abs() < 1e-5);
            assert!(c.iter().all(|p| (p[1] - r - bottom as f64).abs() < 1e-9));
            assert!(
                lid.spacing <= LID_PARTICLE_SPACING && lid.spacing > 0.9 * LID_PARTICLE_SPACING
            );
            assert_eq!(lid.mass, spec.mass as f64);
        }
    }
}
