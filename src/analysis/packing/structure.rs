//! The structure of a run's first and last rest states, reduced for its ensemble: the
//! packing fraction, coordination and fabric of the bulk and of the cells around the
//! intruder ([`super::state`]).

use crate::analysis::packing::state::{
    contacts_from_gaps, contacts_from_network, structure, BulkRegion, Cell, CoveredPoints,
    Structure, StructureMaps, CONTACT_GAP, SAMPLE_SPACING,
};
use crate::output::run_folder::RecordedRun;

/// Side of the bins of the packing-fraction and coordination maps, `d_g`.
pub const STRUCTURE_BIN: f64 = 2.5;

/// The structure of the first and last rest state of one run.
#[derive(Debug, Clone)]
pub struct RunStructure {
    /// State 0 and the last state.
    pub states: [Structure; 2],
    /// Their maps.
    pub maps: [StructureMaps; 2],
    /// Whether contacts are those of the recorded network (else from gaps).
    pub from_forces: bool,
    /// The height of the tip in the two states, `d_g`.
    pub tips: [f64; 2],
}

/// The cell of rest state `k` of a run: walls, floor, the bottom of the lowest lid (or the
/// top of the highest disc without lids), the intruder.
pub fn cell_of(run: &RecordedRun, k: usize) -> Cell {
    let empty: &[[f32; 2]] = &[];
    state_cell(
        &run.info.scene,
        run.lids.get(k).map_or(&[][..], |l| &l[..]),
        run.positions.get(k).map_or(empty, |p| &p[..]),
        &run.radii,
        run.steps.get(k).map_or(0.0, |r| r.tip_y),
    )
}

/// The cell of a rest state of `scene` whose lids' bottoms are `lid_bottoms` (the pile's
/// top is the lowest, or the top of the highest disc without lids) and whose tip is at
/// `tip_y`.
pub fn state_cell(
    scene: &crate::input::scene::Scene,
    lid_bottoms: &[f32],
    positions: &[[f32; 2]],
    radii: &[f32],
    tip_y: f64,
) -> Cell {
    let s = scene;
    let top = lid_bottoms
        .iter()
        .copied()
        .map(f64::from)
        .reduce(f64::min)
        .or_else(|| {
            positions
                .iter()
                .zip(radii)
                .map(|(p, &r)| (p[1] + r) as f64)
                .filter(|v| v.is_finite())
                .reduce(f64::max)
        })
        .unwrap_or(s.cell.height - s.intruder.tip_height);
    Cell {
        half_width: 0.5 * s.cell.width,
        floor_y: -s.intruder.tip_height,
        top_y: top,
        intruder_width: s.intruder.width,
        tip_y,
    }
}

/// The structure of one rest state in its bulk region, with the coverage it was sampled on.
pub fn bulk_structure(
    cell: Cell,
    positions: &[[f32; 2]],
    radii: &[f32],
    normals: &[Vec<[f64; 2]>],
) -> (Structure, CoveredPoints) {
    let coverage = CoveredPoints::new(&cell, positions, radii, SAMPLE_SPACING);
    let s = structure(&BulkRegion::of(cell), positions, normals, &coverage);
    (s, coverage)
}

/// The structure of state 0 and of the last state of `run`, from its recorded networks
/// where kept, else from gaps ([`CONTACT_GAP`]). `None` when a state has a disc not seen
/// (an experiment's tracks) or the run has no states.
pub fn run_structure(run: &RecordedRun) -> Option<RunStructure> {
    let last = run.positions.len().checked_sub(1)?;
    let mut states = [Structure::default(); 2];
    let s = &run.info.scene;
    let y1 = s.cell.height - s.intruder.tip_height;
    let mut maps = [0, 1].map(|_| {
        StructureMaps::new(
            0.5 * s.cell.width,
            -s.intruder.tip_height,
            y1,
            STRUCTURE_BIN,
        )
    });
    let mut from_forces = true;
    for (slot, k) in [0, last].into_iter().enumerate() {
        let p = &run.positions[k];
        if p.iter().any(|q| !(q[0].is_finite() && q[1].is_finite())) {
            return None;
        }
        let cell = cell_of(run, k);
        let network = run
            .forces
            .as_ref()
            .map(|f| f.networks.state(k))
            .filter(|n| !n.is_empty());
        let contacts = match network {
            Some(n) => contacts_from_network(n, p.len()),
            None => {
                from_forces = false;
                contacts_from_gaps(p, &run.radii, CONTACT_GAP)
            }
        };
        let (st, coverage) = bulk_structure(cell, p, &run.radii, &contacts);
        states[slot] = st;
        maps[slot].add(&cell, &coverage, p, &contacts);
    }
    Some(RunStructure {
        states,
        maps,
        from_forces,
        tips: [0, last].map(|k| run.steps.get(k).map_or(0.0, |r| r.tip_y)),
    })
}
