//! The packing: the seeded disc population, laid into the cell around the intruder (already
//! in place, tip at `y = 0`) and made dense under the lids by the scene's protocol
//! ([`crate::sim::protocol`]). Its rest is state 0.
//!
//! The deposit starts from a loose, disordered arrangement: the shuffled discs are laid in
//! rows from the floor upward with random gaps between neighbours and a random vertical
//! jitter, never overlapping and never inside the intruder; the lids are laid flat just
//! above them. The protocol then packs everything into a random packing (by gravity, or
//! by the lids' push in a flat cell). The bidisperse mix (1 and 1.25 `d_g`) keeps it from
//! crystallising. Same scene and seed, same packing.

use crate::input::scene::Scene;
use crate::sim::world::{areal_density, CellGeometry, DiscSpec, LidSpec, Settling, World};
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};

/// Largest random gap left between two neighbours of a row in the loose deposit, `d_g`.
const ROW_GAP: f32 = 0.12;
/// Largest vertical jitter of a disc inside its row, `d_g`.
const ROW_JITTER: f32 = 0.05;
/// Clearance kept between the loose deposit and the walls, the intruder and other rows.
const CLEARANCE: f32 = 0.01;

/// The seeded disc radii, small and large mixed at random, in the order of the population.
pub fn radii(scene: &Scene, rng: &mut StdRng) -> Vec<f32> {
    let (small, large) = scene.disc_numbers();
    let mut r: Vec<f32> = std::iter::repeat_n((scene.discs.small_diameter / 2.0) as f32, small)
        .chain(std::iter::repeat_n(
            (scene.discs.large_diameter / 2.0) as f32,
            large,
        ))
        .collect();
    r.shuffle(rng);
    r
}

/// Lays the discs loosely in rows from the floor up, around the intruder. Returns the specs
/// and the height of the top of the deposit.
pub fn loose_deposit(scene: &Scene, radii: &[f32], rng: &mut StdRng) -> (Vec<DiscSpec>, f32) {
    let cell = CellGeometry::of(scene);
    let hw = cell.half_width as f32;
    let half_d = (scene.intruder.width / 2.0) as f32;
    let r_max = radii.iter().copied().fold(0.0, f32::max);
    let row_height = 2.0 * r_max + 2.0 * ROW_JITTER + CLEARANCE;
    let mut row_y = cell.floor_y as f32 + r_max + ROW_JITTER + CLEARANCE;
    let mut cursor = -hw;
    let mut specs = Vec::with_capacity(radii.len());
    let mut top = row_y;
    for &r in radii {
        loop {
            let reach = intruder_reach(row_y, r, half_d);
            let mut x = cursor + CLEARANCE + r + rng.random_range(0.0..ROW_GAP);
            if x.abs() < reach {
                // Jump past the intruder, staying in the same row.
                x = reach + rng.random_range(0.0..ROW_GAP);
            }
            if x + r + CLEARANCE <= hw {
                let y = row_y + rng.random_range(-ROW_JITTER..ROW_JITTER);
                specs.push(DiscSpec {
                    radius: r,
                    position: [x, y],
                });
                top = top.max(y + r);
                cursor = x + r;
                break;
            }
            // The row is full: start the next one.
            row_y += row_height;
            cursor = -hw;
        }
    }
    (specs, top)
}

/// Half-width of the band of centre positions `|x| < reach` that a disc of radius `r` in the
/// row at height `row_y` must avoid to stay clear of the intruder (bar below the centre of the
/// tip, half-disc of radius `half_d` above it), jitter and clearance included.
fn intruder_reach(row_y: f32, r: f32, half_d: f32) -> f32 {
    let cap_centre = -half_d;
    let rr = half_d + r + ROW_JITTER + CLEARANCE;
    if row_y <= cap_centre {
        rr
    } else {
        // Lowest point of the disc's jitter band is the one that comes nearest the cap.
        let dy = (row_y - ROW_JITTER - cap_centre).max(0.0);
        if dy >= rr {
            0.0
        } else {
            (rr * rr - dy * dy).sqrt()
        }
    }
}

/// The lids laid flat side by side across the cell, their bottoms at `bottom_y`.
pub fn lids(scene: &Scene, bottom_y: f32) -> Vec<LidSpec> {
    let l = &scene.lids;
    if l.count == 0 {
        return Vec::new();
    }
    let w = scene.cell.width as f32;
    // A small gap between blocks and to the walls, so that blocks never rub on each other.
    let gap = 0.02f32;
    let lid_w = (w - gap * (l.count as f32 + 1.0)) / l.count as f32;
    let (small, large) = scene.disc_numbers();
    let disc_area = std::f64::consts::FRAC_PI_4
        * (small as f64 * scene.discs.small_diameter.powi(2)
            + large as f64 * scene.discs.large_diameter.powi(2));
    let disc_mass = disc_area * areal_density(scene) as f64;
    let lid_mass = (l.weight * disc_mass / l.count as f64) as f32;
    (0..l.count)
        .map(|k| {
            let x0 = -w / 2.0 + gap + k as f32 * (lid_w + gap);
            LidSpec {
                x_range: [x0, x0 + lid_w],
                bottom_y,
                thickness: l.thickness as f32,
                // A weightless lid would have no mass; keep a tiny one so the engine is happy.
                mass: lid_mass.max(1e-6),
            }
        })
        .collect()
}

/// A settled packing: the world at rest in state 0, and how the deposit went.
pub struct Packing {
    /// The world at rest, ready for the withdrawal.
    pub world: World,
    /// Radii of the discs, in the order of the population, `d_g`.
    pub radii: Vec<f32>,
    /// How the deposit settled.
    pub settling: Settling,
}

/// Builds the packing of a scene from its seed: population, loose deposit, lids, and the
/// scene's protocol of preparation ([`crate::sim::protocol`]) down to rest.
/// `on_substep(substeps, awake)` reports progress.
pub fn build(scene: &Scene, on_substep: impl FnMut(usize, usize)) -> Packing {
    let mut rng = StdRng::seed_from_u64(scene.seed);
    let radii = radii(scene, &mut rng);
    let (discs, top) = loose_deposit(scene, &radii, &mut rng);
    let lids = lids(scene, top + CLEARANCE);
    let mut world = World::new(scene, &discs, &lids);
    let settling = crate::sim::protocol::prepare(scene, &mut world, on_substep);
    Packing {
        world,
        radii,
        settling,
    }
}

/// The discs whose centre has left the cell: beside the side walls, below the floor or
/// above the walls' top (which rise to twice the cell's height, [`crate::sim::world`]). A
/// disc shot out of the pile where no gravity brings it back (the flat cell of `Tilt`)
/// falls for ever outside, and its packing never comes to rest.
pub fn discs_outside_the_cell(scene: &Scene, positions: &[[f32; 2]]) -> Vec<usize> {
    let cell = CellGeometry::of(scene);
    let wall_top = cell.top_y + scene.cell.height;
    positions
        .iter()
        .enumerate()
        .filter(|(_, p)| {
            let (x, y) = (p[0] as f64, p[1] as f64);
            !(x.abs() <= cell.half_width && y >= cell.floor_y && y <= wall_top)
        })
        .map(|(k, _)| k)
        .collect()
}

/// The discs of state 0 outside the cell, said in words ("N discs of state 0 have left the
/// cell, the first of them disc K"), or `None` when every disc is inside.
pub fn lost_discs_in_words(escaped: &[usize]) -> Option<String> {
    let first = escaped.first()?;
    Some(format!(
        "{} discs of state 0 have left the cell, the first of them disc {first}",
        escaped.len()
    ))
}

/// The structure of the bulk of a world at rest (packing fraction, coordination, rattlers,
/// fabric), measured as `figures` measures a recorded state: the same cell and bulk region,
/// with the contacts of the engine's network.
pub fn bulk_structure_of(
    scene: &Scene,
    world: &World,
    radii: &[f32],
) -> crate::analysis::packing::state::Structure {
    use crate::analysis::packing::state::contacts_from_network;
    use crate::analysis::packing::structure::{bulk_structure, state_cell};
    let positions = world.disc_positions();
    let network = world.contacts(World::weight_unit(scene));
    let lid_bottoms: Vec<f32> = world.lid_boxes().iter().map(|b| b[2]).collect();
    let cell = state_cell(scene, &lid_bottoms, &positions, radii, world.tip_y());
    let normals = contacts_from_network(&network, positions.len());
    bulk_structure(cell, &positions, radii, &normals).0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::contacts::{for_each_disc_pair, Boundaries};

    #[test]
    fn discs_beside_below_or_above_the_cell_have_left_it() {
        let scene = Scene::default();
        let cell = CellGeometry::of(&scene);
        let (hw, floor) = (cell.half_width as f32, cell.floor_y as f32);
        let top = (cell.top_y + scene.cell.height) as f32;
        let positions = [
            [0.0, floor + 1.0],
            [hw - 0.5, 0.0],
            [hw + 0.5, 0.0],
            [-hw - 0.5, 0.0],
            [0.0, floor - 0.5],
            [0.0, top + 0.5],
            [132.1, -5926.9],
            [0.0, top - 0.5],
        ];
        assert_eq!(discs_outside_the_cell(&scene, &positions), [2, 3, 4, 5, 6]);
    }

    #[test]
    fn loose_deposit_never_overlaps_and_avoids_the_intruder() {
        let scene = Scene {
            discs: crate::input::scene::Discs {
                count: 800,
                ..Default::default()
            },
            cell: crate::input::scene::Cell {
                width: 30.0,
                height: 40.0,
            },
            intruder: crate::input::scene::Intruder {
                width: 5.0,
                tip_height: 8.0,
                ..Default::default()
            },
            ..Scene::default()
        };
        let mut rng = StdRng::seed_from_u64(3);
        let r = radii(&scene, &mut rng);
        let (specs, _) = loose_deposit(&scene, &r, &mut rng);
        assert_eq!(specs.len(), 800);
        let pos: Vec<_> = specs.iter().map(|s| s.position).collect();
        let mut worst = 0.0f32;
        for_each_disc_pair(&pos, &r, 0.0, |_, _, gap| worst = worst.min(gap));
        assert!(worst >= 0.0, "loose discs overlap by {worst}");
        let b = Boundaries {
            half_width: 15.0,
            floor_y: -8.0,
            intruder_width: 5.0,
            tip_y: 0.0,
            lids: vec![],
        };
        for s in &specs {
            assert_eq!(b.overlap(s.position, s.radius), 0.0, "{s:?}");
        }
    }
}
