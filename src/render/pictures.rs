//! A run as pictures of the packing: one rest state as a PNG ([`snapshot`]) and the
//! withdrawal as an animated GIF ([`animate`]), every disc to scale and coloured by its
//! vertical displacement, with the cell, the lids, the intruder, the free space and its
//! arch, and the contact forces as chains if asked.

use super::{arch_of, check_state, lid_rects, members, vertical_displacement, SeeingError};
use crate::analysis::arches::arch::{NoArch, StateArch};
use crate::analysis::arches::grid::GridMask;
use crate::output::contacts::Contact;
use crate::output::progress::{bar, Progress};
use crate::output::run_folder::RecordedRun;
use crate::plot::colour::DivergingScale;
use crate::plot::packing::{
    packing_frames_gif_with_progress, packing_snapshot, CellOutline, Marks, PackingFrame,
    PackingLayout, Rect,
};
use crate::sim::world::CellGeometry;
use std::path::PathBuf;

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
pub(super) fn chains_note(mean: f64) -> String {
    format!("; force lines {CHAIN_WIDTH_PER_MEAN} d_g per <f> = {mean:.2} m_g g")
}

/// The free space of a state to shade: only when held open.
pub(super) fn shade(state: &StateArch) -> Option<&GridMask> {
    state
        .free_space
        .as_ref()
        .ok()
        .filter(|f| f.held_open)
        .map(|f| &f.covered)
}

/// The cell outline of a run, shown up to a little above the highest lid (or disc) of any
/// state: the air above the packing up to the top of the walls is left out.
pub(super) fn cell_outline(run: &RecordedRun) -> CellOutline {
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

pub(super) fn full_view(walls: &CellOutline) -> Rect {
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
pub(super) fn caption(run: &RecordedRun, k: usize, state: &StateArch) -> String {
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
pub(super) fn no_arch_words(e: NoArch) -> &'static str {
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
        if options.view.zoom { "-zoom" } else { "" },
        if options.view.forces { "-forces" } else { "" }
    )
}

/// How a picture of the packing is framed and what it draws over the discs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct View {
    /// Show the region around the intruder only.
    pub zoom: bool,
    /// Pixels per `d_g` (default: the picture's own width across the whole cell,
    /// [`SNAPSHOT_PIXELS`] or [`ANIMATION_PIXELS`], and [`ZOOM_PIXELS`] across a zoom).
    pub pixels_per_dg: Option<f64>,
    /// Draw the contact forces as chains over the discs ([`force_chains`]).
    pub forces: bool,
}

impl View {
    /// The layout of `run` in this view, `whole_cell` pixels across the cell unless a scale
    /// is given.
    fn layout(&self, run: &RecordedRun, whole_cell: f64) -> Result<PackingLayout, SeeingError> {
        let default = if self.zoom { ZOOM_PIXELS } else { whole_cell };
        layout(run, self.zoom, self.pixels_per_dg, default)
    }
}

/// What [`snapshot`] draws.
#[derive(Debug, Clone, Default)]
pub struct SnapshotOptions {
    /// The rest state (default: the last).
    pub state: Option<usize>,
    /// The PNG file (default: `RUN/snapshot-<state>.png`, `-zoom` and `-forces` added to the
    /// name for what it shows).
    pub out: Option<PathBuf>,
    /// The framing and the forces.
    pub view: View,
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
    let layout = options.view.layout(run, SNAPSHOT_PIXELS)?;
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
    let (chains, note) = if options.view.forces {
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
    /// The framing, and the forces over the discs of every frame.
    pub view: View,
    /// A progress bar, or none.
    pub progress: Progress,
}

impl Default for AnimateOptions {
    fn default() -> Self {
        Self {
            out: None,
            every: 1,
            view: View::default(),
            progress: Progress::Quiet,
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
    let layout = options.view.layout(run, ANIMATION_PIXELS)?;
    let path = options.out.clone().unwrap_or_else(|| {
        run.folder.dir.join(if options.view.zoom {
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
    let chains: Vec<(Vec<crate::plot::packing::ForceLine>, String)> = if options.view.forces {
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
