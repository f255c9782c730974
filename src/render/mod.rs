//! Seeing a run: a recorded run turned into pictures of the packing and into files that
//! ParaView opens.
//!
//! - [`snapshot`]: one rest state as a PNG, every disc to scale and coloured by its
//!   vertical displacement since state 0, with the walls, the lids, the intruder at its
//!   tip height, the free space held open above the tip shaded and the discs of its arch
//!   (if any) ringed. The colour scale is the
//!   same for every picture of a run ([`colour_range`]).
//! - [`animate`]: the withdrawal as an animated GIF, one frame per rest state or every
//!   n-th, the step and `N_A` written on each frame; the whole cell or a zoom on the
//!   region around the intruder.
//! - [`export_vtk`]: one VTK XML PolyData file (`.vtp`) per rest state and a `.pvd`
//!   collection over them, so ParaView opens the run as a time series.
//!
//! Everything is computed from the run folder alone ([`RecordedRun`]): the lids' extents
//! from the scene's lid layout ([`crate::sim::packing::lids`]) and the bottoms in `lids.npy`, the
//! free space and arch of a state with [`analyse_state`] at that state's tip height. The drawing itself is
//! done by [`crate::plot::packing`].

use crate::analysis::arches::arch::{analyse_state, ArchParams, NoArch, StateArch};
use crate::analysis::arches::free_space::Walls;
use crate::analysis::arches::grid::GridMask;
use crate::output::atomic::write_atomic;
use crate::output::contacts::Contact;
use crate::output::progress::{bar, Progress};
use crate::output::record_error::RecordError;
use crate::output::run_folder::RecordedRun;
use crate::plot::colour::DivergingScale;
use crate::plot::packing::{
    packing_frames_gif_with_progress, packing_snapshot, CellOutline, Marks, PackingFrame,
    PackingLayout, Rect,
};
use crate::plot::PlotError;
use crate::sim::world::CellGeometry;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Default width in pixels of the plotting area of a snapshot (8 pixels per `d_g` for a
/// full-size cell of 125 `d_g`, a small disc 8 pixels across).
pub const SNAPSHOT_PIXELS: f64 = 1000.0;
/// Default width in pixels of the plotting area of an animation of the whole cell:
/// coarser than a snapshot, so that a full-size run of 161 frames encodes in seconds (5
/// pixels per `d_g` for a full-size cell).
pub const ANIMATION_PIXELS: f64 = 625.0;
/// Default width in pixels of the plotting area of a zoomed picture.
pub const ZOOM_PIXELS: f64 = 640.0;
/// Time each frame of an animation is shown, ms.
pub const FRAME_DELAY_MS: u32 = 100;

/// Why a run could not be seen.
#[derive(Debug, thiserror::Error)]
pub enum SeeingError {
    /// The run folder could not be read, or an export could not be written.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// A file could not be written whole.
    #[error(transparent)]
    Write(#[from] crate::output::atomic::WriteError),
    /// A picture could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A rest state that the run does not have.
    #[error("{}: no state {state}: this run has states 0 to {last}", dir.display())]
    StateOutOfRange {
        /// The run folder.
        dir: PathBuf,
        /// The state asked for.
        state: usize,
        /// Its last state.
        last: usize,
    },
    /// A setting out of its range.
    #[error("{0}")]
    Invalid(String),
    /// Force chains asked of a run, or a state, without its contact network.
    #[error("{}: {reason}", dir.display())]
    NoForces {
        /// The run folder.
        dir: PathBuf,
        /// Why there is none, and what would give one.
        reason: String,
    },
}

/// Width of a force chain per mean force of its state, `d_g`: a contact carrying the mean
/// normal force is drawn [`CHAIN_WIDTH_PER_MEAN`] wide, the strongest chains (a few times
/// the mean) most of a disc wide.
pub const CHAIN_WIDTH_PER_MEAN: f64 = 0.12;
/// The widest chain drawn, `d_g`.
pub const CHAIN_WIDTH_MAX: f64 = 0.8;

/// The contact network of state `k` as force chains: one line a contact that pushes (normal
/// force above 0), from centre to centre between two discs and from a disc's centre to the
/// contact point on a boundary, [`CHAIN_WIDTH_PER_MEAN`] `d_g` wide per mean normal force of
/// the state's disc–disc contacts (up to [`CHAIN_WIDTH_MAX`]). Returns the lines and that
/// mean force (`m_g g`); an error naming the run when it recorded no forces, or not for this
/// state.
pub fn force_chains(
    run: &RecordedRun,
    k: usize,
) -> Result<(Vec<crate::plot::packing::ForceLine>, f64), SeeingError> {
    let Some(forces) = run.forces.as_ref() else {
        return Err(SeeingError::NoForces {
            dir: run.folder.dir.clone(),
            reason: "this run has no contact forces (recorded before forces were, an imported experiment, a DEM run, or made with --contacts none); run the scene again with --contacts all to draw them".into(),
        });
    };
    let network = forces.networks.state(k);
    if network.is_empty() {
        return Err(SeeingError::NoForces {
            dir: run.folder.dir.clone(),
            reason: format!(
                "state {k} kept no contact network (the run was made with --contacts {}); draw state 0 or the last, or run again with --contacts all",
                forces.kept.map_or("ends", |c| c.name())
            ),
        });
    }
    let pos = &run.positions[k];
    let centre = |id: i32| {
        usize::try_from(id)
            .ok()
            .and_then(|i| pos.get(i))
            .map(|p| [p[0] as f64, p[1] as f64])
    };
    let pushing = || network.iter().filter(|c| c.normal_force > 0.0);
    let between: Vec<f64> = pushing()
        .filter(|c| c.a >= 0 && c.b >= 0)
        .map(|c| c.normal_force as f64)
        .collect();
    let mean = if between.is_empty() {
        pushing().map(|c| c.normal_force as f64).sum::<f64>() / network.len() as f64
    } else {
        between.iter().sum::<f64>() / between.len() as f64
    };
    let point = |c: &Contact| [c.point[0] as f64, c.point[1] as f64];
    let lines = pushing()
        .filter_map(|c| {
            let (from, to) = match (centre(c.a), centre(c.b)) {
                (Some(a), Some(b)) => (a, b),
                (Some(a), None) => (a, point(c)),
                (None, Some(b)) => (point(c), b),
                (None, None) => return None,
            };
            Some(crate::plot::packing::ForceLine {
                from,
                to,
                width: (CHAIN_WIDTH_PER_MEAN * c.normal_force as f64 / mean).min(CHAIN_WIDTH_MAX),
            })
        })
        .collect();
    Ok((lines, mean))
}

/// The caption's note on the force chains of a state whose mean disc–disc force is `mean`.
fn chains_note(mean: f64) -> String {
    format!("; force lines {CHAIN_WIDTH_PER_MEAN} d_g per <f> = {mean:.2} m_g g")
}

/// The last rest state of a run, or the error naming the allowed range when `state` is
/// beyond it.
pub fn check_state(run: &RecordedRun, state: Option<usize>) -> Result<usize, SeeingError> {
    let last = run.positions.len().saturating_sub(1);
    match state {
        None => Ok(last),
        Some(k) if k <= last && !run.positions.is_empty() => Ok(k),
        Some(k) => Err(SeeingError::StateOutOfRange {
            dir: run.folder.dir.clone(),
            state: k,
            last,
        }),
    }
}

/// Vertical displacement of every disc between state 0 and state `k`, `d_g`.
pub fn vertical_displacement(run: &RecordedRun, k: usize) -> Vec<f64> {
    run.positions[k]
        .iter()
        .zip(&run.positions[0])
        .map(|(p, p0)| p[1] as f64 - p0[1] as f64)
        .collect()
}

/// The lids of state `k` as rectangles `(x_min, x_max, y_min, y_max)`: the scene's lid
/// layout, each block's bottom at its recorded height.
pub fn lid_rects(run: &RecordedRun, k: usize) -> Vec<Rect> {
    let scene = &run.info.scene;
    let specs = crate::sim::packing::lids(scene, 0.0);
    specs
        .iter()
        .zip(&run.lids[k])
        .map(|(spec, &bottom)| {
            (
                spec.x_range[0] as f64,
                spec.x_range[1] as f64,
                bottom as f64,
                bottom as f64 + spec.thickness as f64,
            )
        })
        .collect()
}

/// The free space above the tip of state `k` and its arch ([`analyse_state`] with the
/// scene's intruder width and walls, the state's tip height and the default settings).
pub fn arch_of(run: &RecordedRun, k: usize) -> StateArch {
    let scene = &run.info.scene;
    analyse_state(
        &run.positions[k],
        &run.radii,
        scene.intruder.width,
        run.steps[k].tip_y,
        Some(Walls {
            half_width: 0.5 * scene.cell.width,
            floor_y: -scene.intruder.tip_height,
        }),
        &ArchParams::default(),
    )
}

/// The discs of a state's arch (none without one).
fn members(state: &StateArch) -> &[usize] {
    state.arch.as_ref().map_or(&[][..], |a| &a.members[..])
}

/// The free space of a state to shade: only when held open.
fn shade(state: &StateArch) -> Option<&GridMask> {
    state
        .free_space
        .as_ref()
        .ok()
        .filter(|f| f.held_open)
        .map(|f| &f.covered)
}

/// The cell outline of a run, shown up to a little above the highest lid (or disc) of any
/// state: the air above the packing up to the top of the walls is left out.
fn cell_outline(run: &RecordedRun) -> CellOutline {
    let scene = &run.info.scene;
    let cell = CellGeometry::of(scene);
    let lid_top = (0..run.lids.len())
        .flat_map(|k| lid_rects(run, k))
        .map(|r| r.3)
        .filter(|v| v.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    let disc_top = run
        .positions
        .iter()
        .flat_map(|s| s.iter().zip(&run.radii))
        .map(|(p, &r)| p[1] as f64 + r as f64)
        .filter(|v| v.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    let content = lid_top.max(disc_top);
    let top_y = if content.is_finite() {
        content + 1.0
    } else {
        cell.top_y
    };
    CellOutline {
        width: 2.0 * cell.half_width,
        floor_y: cell.floor_y,
        top_y,
        slot_width: cell.intruder_width,
    }
}

/// The region around the intruder shown by a zoom: `2.5 D` (at least 10 `d_g`) on each
/// side of its axis, from a little below the lowest tip to above the highest, 4 : 3 wide
/// to high when the cell allows; never beyond the whole cell's view.
pub fn zoom_region(run: &RecordedRun) -> Rect {
    let walls = cell_outline(run);
    let full = full_view(&walls);
    let d = run.info.scene.intruder.width;
    let tips = run.steps.iter().map(|r| r.tip_y).filter(|v| v.is_finite());
    let low = tips.clone().fold(f64::INFINITY, f64::min);
    let high = tips.fold(f64::NEG_INFINITY, f64::max);
    let (low, high) = if low <= high { (low, high) } else { (0.0, 0.0) };
    let half = (2.5 * d).max(10.0).min(0.5 * (full.1 - full.0));
    let mut y0 = (low - 0.5 * d - 2.0).max(full.2);
    if y0 - full.2 < 0.5 * d + 3.0 {
        // The floor is close: show it.
        y0 = full.2;
    }
    let y1 = (y0 + 1.5 * half).max(high + 5.0).min(full.3);
    (-half, half, y0, y1)
}

fn full_view(walls: &CellOutline) -> Rect {
    PackingLayout {
        walls: *walls,
        intruder_width: 1.0,
        colour_range: f64::NAN,
        pixels_per_dg: 1.0,
        zoom: None,
    }
    .view()
}

/// The layout of the pictures of a run: the whole cell or the [`zoom_region`], at
/// `pixels_per_dg`; `None` makes the plotting area `default_pixels` wide.
pub fn layout(
    run: &RecordedRun,
    zoom: bool,
    pixels_per_dg: Option<f64>,
    default_pixels: f64,
) -> Result<PackingLayout, SeeingError> {
    let walls = cell_outline(run);
    let zoom = zoom.then(|| zoom_region(run));
    let view = zoom.unwrap_or_else(|| full_view(&walls));
    let scale = pixels_per_dg.unwrap_or(default_pixels / (view.1 - view.0));
    if !(scale.is_finite() && scale > 0.0 && scale <= 200.0) {
        return Err(SeeingError::Invalid(format!(
            "scale {scale} pixels per d_g: allowed above 0 and up to 200"
        )));
    }
    Ok(PackingLayout {
        walls,
        intruder_width: run.info.scene.intruder.width,
        colour_range: colour_range(run),
        pixels_per_dg: scale,
        zoom,
    })
}

/// Half range of the colour scale of every picture of a run, `d_g`: the 99th percentile
/// of `|Δy|` in the last state, rounded up to a nice value ([`DivergingScale::at_99th_percentile`]). The
/// same for all states of a run, so that pictures of different states compare; the few
/// discs that moved farther (those that followed the tip all the way) take the end
/// colours of the scale. 1 when nothing moved.
pub fn colour_range(run: &RecordedRun) -> f64 {
    let Some(last) = run.positions.len().checked_sub(1) else {
        return 1.0;
    };
    DivergingScale::at_99th_percentile(vertical_displacement(run, last).into_iter()).half_range
}

/// Text above a picture of state `k`.
fn caption(run: &RecordedRun, k: usize, state: &StateArch) -> String {
    let row = &run.steps[k];
    let mut text = format!(
        "{} seed {}: step {k}, N_A = {}",
        run.info.scene.name, run.info.scene.seed, row.avalanche_size
    );
    // The free space's words take the place of the tip's height (drawn in the picture),
    // so that the caption fits over a zoom.
    if let Ok(f) = &state.free_space {
        text.push_str(&format!(
            "; space {:.2} d_g² {}{}",
            f.area,
            if f.held_open { "held open" } else { "open" },
            match &state.arch {
                Ok(a) => format!(", arch of {}", a.size),
                Err(NoArch::Open) => String::new(),
                Err(e) => format!(", no arch: {}", no_arch_words(*e)),
            }
        ));
    } else {
        text.push_str(&format!(", tip y = {:.2} d_g", row.tip_y));
    }
    text
}

/// Why a state has no arch, in words for a caption.
fn no_arch_words(e: NoArch) -> &'static str {
    match e {
        NoArch::InvalidInput => "the state could not be read",
        NoArch::Closed => "no free space",
        NoArch::Open => "the space is open to the pores around it",
        NoArch::RestsOnTip => "the discs over the space rest on the tip",
        NoArch::OneSided => "the ceiling's bases lie on one side of the axis",
        NoArch::UnsupportedEnd => "an end of the ceiling has no disc under it",
    }
}

/// The default file name of a snapshot: the state, then what the picture shows beyond the
/// plain packing, so a zoom or a force picture never replaces another.
pub fn snapshot_file_name(state: usize, options: &SnapshotOptions) -> String {
    format!(
        "snapshot-{state}{}{}.png",
        if options.zoom { "-zoom" } else { "" },
        if options.forces { "-forces" } else { "" }
    )
}

/// What [`snapshot`] draws.
#[derive(Debug, Clone, Default)]
pub struct SnapshotOptions {
    /// The rest state (default: the last).
    pub state: Option<usize>,
    /// The PNG file (default: `RUN/snapshot-<state>.png`, `-zoom` and `-forces` added to the
    /// name for what it shows).
    pub out: Option<PathBuf>,
    /// Show the region around the intruder only.
    pub zoom: bool,
    /// Pixels per `d_g` (default: [`SNAPSHOT_PIXELS`] across the whole cell,
    /// [`ZOOM_PIXELS`] across a zoom).
    pub pixels_per_dg: Option<f64>,
    /// Draw the contact forces as chains over the discs ([`force_chains`]).
    pub forces: bool,
}

/// What a snapshot or an animation wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Picture {
    /// The file.
    pub path: PathBuf,
    /// Its size in pixels.
    pub size: (u32, u32),
    /// The states drawn, in order.
    pub states: Vec<usize>,
}

/// Draws rest state `options.state` of `run` as a PNG (see the module documentation).
pub fn snapshot(run: &RecordedRun, options: &SnapshotOptions) -> Result<Picture, SeeingError> {
    let k = check_state(run, options.state)?;
    let default = if options.zoom {
        ZOOM_PIXELS
    } else {
        SNAPSHOT_PIXELS
    };
    let layout = layout(run, options.zoom, options.pixels_per_dg, default)?;
    let path = options
        .out
        .clone()
        .unwrap_or_else(|| run.folder.dir.join(snapshot_file_name(k, options)));
    let values = vertical_displacement(run, k);
    let discs: Vec<([f32; 2], f32, f64)> = run.positions[k]
        .iter()
        .zip(&run.radii)
        .zip(&values)
        .map(|((&p, &r), &v)| (p, r, v))
        .collect();
    let state = arch_of(run, k);
    let (chains, note) = if options.forces {
        let (lines, mean) = force_chains(run, k)?;
        (lines, chains_note(mean))
    } else {
        (Vec::new(), String::new())
    };
    packing_snapshot(
        &path,
        &layout,
        &discs,
        run.steps[k].tip_y,
        &lid_rects(run, k),
        Marks {
            highlight: members(&state),
            shade: shade(&state),
            chains: &chains,
        },
        &(caption(run, k, &state) + &note),
    )?;
    Ok(Picture {
        path,
        size: layout.figure_size(),
        states: vec![k],
    })
}

/// The states of an animation showing every `every`-th state: 0, `every`, `2 every`, ...,
/// and the last state, so that it always ends at the end of the withdrawal.
pub fn animation_states(states: usize, every: usize) -> Vec<usize> {
    if states == 0 {
        return Vec::new();
    }
    let mut ks: Vec<usize> = (0..states).step_by(every.max(1)).collect();
    if ks.last() != Some(&(states - 1)) {
        ks.push(states - 1);
    }
    ks
}

/// What [`animate`] draws.
#[derive(Debug, Clone)]
pub struct AnimateOptions {
    /// The GIF file (default: `RUN/animation.gif`, or `RUN/animation-zoom.gif`).
    pub out: Option<PathBuf>,
    /// Draw every `every`-th state (and the last); 1 draws every rest state.
    pub every: usize,
    /// Show the region around the intruder only.
    pub zoom: bool,
    /// Pixels per `d_g` (default: [`ANIMATION_PIXELS`] across the whole cell,
    /// [`ZOOM_PIXELS`] across a zoom).
    pub pixels_per_dg: Option<f64>,
    /// A progress bar, or none.
    pub progress: Progress,
    /// Draw the contact forces as chains over the discs of every frame ([`force_chains`]).
    pub forces: bool,
}

impl Default for AnimateOptions {
    fn default() -> Self {
        Self {
            out: None,
            every: 1,
            zoom: false,
            pixels_per_dg: None,
            progress: Progress::Quiet,
            forces: false,
        }
    }
}

/// Draws the withdrawal of `run` as an animated GIF (see the module documentation); the
/// colour scale is common to all frames.
pub fn animate(run: &RecordedRun, options: &AnimateOptions) -> Result<Picture, SeeingError> {
    if options.every == 0 {
        return Err(SeeingError::Invalid(
            "--every 0: draw every n-th state, n at least 1".into(),
        ));
    }
    let default = if options.zoom {
        ZOOM_PIXELS
    } else {
        ANIMATION_PIXELS
    };
    let layout = layout(run, options.zoom, options.pixels_per_dg, default)?;
    let path = options.out.clone().unwrap_or_else(|| {
        run.folder.dir.join(if options.zoom {
            "animation-zoom.gif"
        } else {
            "animation.gif"
        })
    });
    let states = animation_states(run.positions.len(), options.every);
    let values: Vec<Vec<f64>> = states
        .iter()
        .map(|&k| vertical_displacement(run, k))
        .collect();
    let lids: Vec<Vec<Rect>> = states.iter().map(|&k| lid_rects(run, k)).collect();
    let arches: Vec<StateArch> = states.iter().map(|&k| arch_of(run, k)).collect();
    let chains: Vec<(Vec<crate::plot::packing::ForceLine>, String)> = if options.forces {
        states
            .iter()
            .map(|&k| force_chains(run, k).map(|(l, mean)| (l, chains_note(mean))))
            .collect::<Result<_, _>>()?
    } else {
        states.iter().map(|_| (Vec::new(), String::new())).collect()
    };
    let frames: Vec<PackingFrame> = states
        .iter()
        .enumerate()
        .map(|(i, &k)| PackingFrame {
            positions: &run.positions[k],
            values: &values[i],
            tip_y: run.steps[k].tip_y,
            lids: &lids[i],
            highlight: members(&arches[i]),
            shade: shade(&arches[i]),
            chains: &chains[i].0,
            caption: caption(run, k, &arches[i]) + &chains[i].1,
        })
        .collect();
    let progress = bar(
        options.progress,
        frames.len() as u64,
        "frames    [{bar:40}] {pos}/{len}  {elapsed_precise} (eta {eta})",
    );
    packing_frames_gif_with_progress(&path, &layout, &run.radii, &frames, FRAME_DELAY_MS, |_| {
        progress.inc(1)
    })?;
    progress.finish_and_clear();
    Ok(Picture {
        path,
        size: layout.figure_size(),
        states,
    })
}

/// Name of the `.vtp` file of state `k` in an export.
pub fn vtk_state_file(k: usize) -> String {
    format!("state-{k:04}.vtp")
}

/// Name of the `.pvd` collection of an export.
pub const VTK_COLLECTION: &str = "run.pvd";

/// Name of the `.vtp` file of the contact network of state `k` in an export.
pub fn vtk_contacts_file(k: usize) -> String {
    format!("contacts-{k:04}.vtp")
}

/// Name of the `.pvd` collection of the contact networks of an export.
pub const VTK_CONTACTS_COLLECTION: &str = "contacts.pvd";

/// What [`export_vtk`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct VtkExport {
    /// The folder.
    pub dir: PathBuf,
    /// The `.pvd` collection.
    pub collection: PathBuf,
    /// Number of state files.
    pub states: usize,
    /// The collection of the contact networks (`None`: the run has no forces).
    pub contacts: Option<PathBuf>,
}

/// Writes one VTK XML PolyData file per rest state into `out` (default `RUN/vtk/`), and
/// the collection [`VTK_COLLECTION`] listing them with `timestep` = the state index.
///
/// Each state file holds one point per disc at its centre (`z = 0`), a vertex cell per
/// point, and the point data `radius` (`d_g`), `displacement` (since state 0, a 3-vector
/// with `z = 0`, `d_g`), `step_displacement` (since the previous state; zero in state 0)
/// `arch` (1 for the discs of the state's arch, else 0) and `free_space` (1 for the discs
/// lining the free space above the tip when it is held open, else 0); its field data hold
/// the `step`, the tip height `tip_y`, `N_A`, and the free space's area `free_area`
/// (`d_g^2`, 0 when none) and height `free_height` (`d_g`). The plain ASCII XML format, so that any
/// reader opens it; every file is written atomically, the collection last.
///
/// A run with forces gets, for every state whose network was kept, a second file
/// ([`vtk_contacts_file`]) and collection ([`VTK_CONTACTS_COLLECTION`]): one line cell per
/// contact, from a disc's centre to the other disc's centre, or to the contact point on a
/// boundary, with the cell data `normal_force` and `tangential_force` (`m_g g`), `force` (the
/// force on body `b`, a 3-vector) and the two bodies `body_a`, `body_b` (as in
/// `contact_bodies.npy`). ParaView draws the force chains by `Tube` filtering the lines with
/// their radius by `normal_force`.
///
/// Written by hand: the subset needed (points, vertices, point and field data) is a few
/// dozen lines, while the VTK crate on crates.io (`vtkio`: stable 0.6.3, 0.7 only as a
/// release candidate) brings compression libraries by default and writes no `.pvd`
/// collection.
pub fn export_vtk(
    run: &RecordedRun,
    out: Option<&Path>,
    progress: Progress,
) -> Result<VtkExport, SeeingError> {
    let dir = out.map_or_else(|| run.folder.dir.join("vtk"), Path::to_path_buf);
    std::fs::create_dir_all(&dir).map_err(|source| RecordError::Io {
        path: dir.clone(),
        source,
    })?;
    let states = run.positions.len();
    let progress = bar(
        progress,
        states as u64,
        "vtk       [{bar:40}] {pos}/{len} states  {elapsed_precise}",
    );
    for k in 0..states {
        let state = arch_of(run, k);
        let path = dir.join(vtk_state_file(k));
        write_atomic(&path, |w| write_vtp(w, run, k, &state))?;
        progress.inc(1);
    }
    let mut with_contacts = Vec::new();
    if let Some(forces) = &run.forces {
        for k in 0..states {
            let network = forces.networks.state(k);
            if network.is_empty() {
                continue;
            }
            let path = dir.join(vtk_contacts_file(k));
            write_atomic(&path, |w| write_contacts_vtp(w, run, k, network))?;
            with_contacts.push(k);
        }
    }
    progress.finish_and_clear();
    let contacts = if with_contacts.is_empty() {
        None
    } else {
        let path = dir.join(VTK_CONTACTS_COLLECTION);
        write_collection(&path, &with_contacts, vtk_contacts_file)?;
        Some(path)
    };
    let collection = dir.join(VTK_COLLECTION);
    write_collection(
        &collection,
        &(0..states).collect::<Vec<_>>(),
        vtk_state_file,
    )?;
    Ok(VtkExport {
        dir,
        collection,
        states,
        contacts,
    })
}

/// A `.pvd` collection of the files `file(k)` of states `states`, `timestep` = `k`.
fn write_collection(
    path: &Path,
    states: &[usize],
    file: fn(usize) -> String,
) -> Result<(), crate::output::atomic::WriteError> {
    write_atomic(path, |w| {
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(
            w,
            r#"<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">"#
        )?;
        writeln!(w, "  <Collection>")?;
        for &k in states {
            writeln!(
                w,
                r#"    <DataSet timestep="{k}" group="" part="0" file="{}"/>"#,
                file(k)
            )?;
        }
        writeln!(w, "  </Collection>")?;
        writeln!(w, "</VTKFile>")
    })
}

/// The contact network of one state as VTK XML PolyData lines (ASCII).
fn write_contacts_vtp(
    w: &mut impl Write,
    run: &RecordedRun,
    k: usize,
    network: &[Contact],
) -> std::io::Result<()> {
    // One VTK file, written section by section in the order the format lays them out.
    let pos = &run.positions[k];
    let end = |id: i32, c: &Contact| {
        usize::try_from(id)
            .ok()
            .and_then(|i| pos.get(i))
            .map_or([c.point[0] as f64, c.point[1] as f64], |p| {
                [p[0] as f64, p[1] as f64]
            })
    };
    let n = network.len();
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        w,
        r#"<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">"#
    )?;
    writeln!(w, "  <PolyData>")?;
    writeln!(
        w,
        r#"    <Piece NumberOfPoints="{}" NumberOfVerts="0" NumberOfLines="{n}" NumberOfStrips="0" NumberOfPolys="0">"#,
        2 * n
    )?;
    writeln!(
        w,
        r#"      <CellData Scalars="normal_force" Vectors="force">"#
    )?;
    for (name, value) in [
        (
            "normal_force",
            (|c: &Contact| c.normal_force) as fn(&Contact) -> f32,
        ),
        ("tangential_force", |c: &Contact| c.tangential_force),
    ] {
        writeln!(
            w,
            r#"        <DataArray type="Float32" Name="{name}" format="ascii">"#
        )?;
        for c in network {
            writeln!(w, "{}", finite(value(c) as f64))?;
        }
        writeln!(w, "        </DataArray>")?;
    }
    writeln!(
        w,
        r#"        <DataArray type="Float32" Name="force" NumberOfComponents="3" format="ascii">"#
    )?;
    for c in network {
        let f = c.force_on_b();
        writeln!(w, "{} {} 0", finite(f[0]), finite(f[1]))?;
    }
    writeln!(w, "        </DataArray>")?;
    for (name, body) in [
        ("body_a", (|c: &Contact| c.a) as fn(&Contact) -> i32),
        ("body_b", |c: &Contact| c.b),
    ] {
        writeln!(
            w,
            r#"        <DataArray type="Int32" Name="{name}" format="ascii">"#
        )?;
        for chunk in network.chunks(32) {
            let text: Vec<String> = chunk.iter().map(|c| body(c).to_string()).collect();
            writeln!(w, "{}", text.join(" "))?;
        }
        writeln!(w, "        </DataArray>")?;
    }
    writeln!(w, "      </CellData>")?;
    writeln!(w, "      <Points>")?;
    writeln!(
        w,
        r#"        <DataArray type="Float32" Name="position" NumberOfComponents="3" format="ascii">"#
    )?;
    for c in network {
        for p in [end(c.a, c), end(c.b, c)] {
            writeln!(w, "{} {} 0", finite(p[0]), finite(p[1]))?;
        }
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(w, "      </Points>")?;
    writeln!(w, "      <Lines>")?;
    writeln!(
        w,
        r#"        <DataArray type="Int32" Name="connectivity" format="ascii">"#
    )?;
    write_counting(w, 0, 2 * n)?;
    writeln!(w, "        </DataArray>")?;
    writeln!(
        w,
        r#"        <DataArray type="Int32" Name="offsets" format="ascii">"#
    )?;
    for chunk_start in (0..n).step_by(32) {
        let text: Vec<String> = (chunk_start..(chunk_start + 32).min(n))
            .map(|i| (2 * (i + 1)).to_string())
            .collect();
        writeln!(w, "{}", text.join(" "))?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(w, "      </Lines>")?;
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </PolyData>")?;
    writeln!(w, "</VTKFile>")
}

/// One state as VTK XML PolyData (ASCII).
fn write_vtp(
    w: &mut impl Write,
    run: &RecordedRun,
    k: usize,
    state: &StateArch,
) -> std::io::Result<()> {
    // One VTK file, written section by section in the order the format lays them out.
    let now = &run.positions[k];
    let first = &run.positions[0];
    let before = &run.positions[k.saturating_sub(1)];
    let n = now.len();
    let mut member = vec![0u8; n];
    for &i in members(state) {
        if let Some(m) = member.get_mut(i) {
            *m = 1;
        }
    }
    let mut lining = vec![0u8; n];
    if let Some(f) = state.free_space.as_ref().ok().filter(|f| f.held_open) {
        for i in f.lining() {
            if let Some(m) = lining.get_mut(i) {
                *m = 1;
            }
        }
    }
    let row = &run.steps[k];
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        w,
        r#"<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">"#
    )?;
    writeln!(w, "  <PolyData>")?;
    writeln!(w, "    <FieldData>")?;
    writeln!(
        w,
        r#"      <DataArray type="Int32" Name="step" NumberOfTuples="1" format="ascii">{k}</DataArray>"#
    )?;
    writeln!(
        w,
        r#"      <DataArray type="Float64" Name="tip_y" NumberOfTuples="1" format="ascii">{}</DataArray>"#,
        finite(row.tip_y)
    )?;
    writeln!(
        w,
        r#"      <DataArray type="Int32" Name="N_A" NumberOfTuples="1" format="ascii">{}</DataArray>"#,
        row.avalanche_size
    )?;
    for (name, value) in [("free_area", state.area()), ("free_height", state.height())] {
        writeln!(
            w,
            r#"      <DataArray type="Float64" Name="{name}" NumberOfTuples="1" format="ascii">{}</DataArray>"#,
            finite(value)
        )?;
    }
    writeln!(w, "    </FieldData>")?;
    writeln!(
        w,
        r#"    <Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="0">"#
    )?;
    writeln!(
        w,
        r#"      <PointData Scalars="radius" Vectors="displacement">"#
    )?;
    writeln!(
        w,
        r#"        <DataArray type="Float32" Name="radius" format="ascii">"#
    )?;
    for r in &run.radii {
        writeln!(w, "{}", finite(*r as f64))?;
    }
    writeln!(w, "        </DataArray>")?;
    for (name, reference) in [("displacement", first), ("step_displacement", before)] {
        writeln!(
            w,
            r#"        <DataArray type="Float32" Name="{name}" NumberOfComponents="3" format="ascii">"#
        )?;
        for (p, q) in now.iter().zip(reference) {
            writeln!(
                w,
                "{} {} 0",
                finite((p[0] - q[0]) as f64),
                finite((p[1] - q[1]) as f64)
            )?;
        }
        writeln!(w, "        </DataArray>")?;
    }
    for (name, flags) in [("arch", &member), ("free_space", &lining)] {
        writeln!(
            w,
            r#"        <DataArray type="UInt8" Name="{name}" format="ascii">"#
        )?;
        for line in flags.chunks(32) {
            let text: Vec<String> = line.iter().map(u8::to_string).collect();
            writeln!(w, "{}", text.join(" "))?;
        }
        writeln!(w, "        </DataArray>")?;
    }
    writeln!(w, "      </PointData>")?;
    writeln!(w, "      <Points>")?;
    writeln!(
        w,
        r#"        <DataArray type="Float32" Name="position" NumberOfComponents="3" format="ascii">"#
    )?;
    for p in now {
        writeln!(w, "{} {} 0", finite(p[0] as f64), finite(p[1] as f64))?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(w, "      </Points>")?;
    writeln!(w, "      <Verts>")?;
    writeln!(
        w,
        r#"        <DataArray type="Int32" Name="connectivity" format="ascii">"#
    )?;
    write_counting(w, 0, n)?;
    writeln!(w, "        </DataArray>")?;
    writeln!(
        w,
        r#"        <DataArray type="Int32" Name="offsets" format="ascii">"#
    )?;
    write_counting(w, 1, n)?;
    writeln!(w, "        </DataArray>")?;
    writeln!(w, "      </Verts>")?;
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </PolyData>")?;
    writeln!(w, "</VTKFile>")
}

/// `start, start + 1, ...` (`n` integers), 32 to a line.
fn write_counting(w: &mut impl Write, start: usize, n: usize) -> std::io::Result<()> {
    for chunk_start in (0..n).step_by(32) {
        let text: Vec<String> = (chunk_start..(chunk_start + 32).min(n))
            .map(|i| (start + i).to_string())
            .collect();
        writeln!(w, "{}", text.join(" "))?;
    }
    Ok(())
}

/// A number as VTK's ASCII reader takes it: non-finite values (never in a sound run) are
/// written as `nan`, which it reads.
fn finite(v: f64) -> String {
    if v.is_finite() {
        format!("{}", v as f32)
    } else {
        "nan".to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn animation_states_end_with_the_last() {
        assert_eq!(animation_states(5, 1), vec![0, 1, 2, 3, 4]);
        assert_eq!(animation_states(49, 5).len(), 11);
        assert_eq!(animation_states(49, 5).last(), Some(&48));
        assert_eq!(animation_states(49, 48), vec![0, 48]);
        assert_eq!(animation_states(49, 100), vec![0, 48]);
        assert_eq!(animation_states(1, 3), vec![0]);
        assert!(animation_states(0, 3).is_empty());
    }
}
