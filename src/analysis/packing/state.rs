//! The structure of one rest state of a packing: its packing fraction, the contacts each disc
//! has (the coordination number, the rattlers), and the fabric of the contact normals.
//!
//! Everything is measured in the *bulk region* ([`BulkRegion`]): the cell less a margin of
//! [`BULK_MARGIN`] `d_g` along the walls, the floor, the lowest lid and the intruder, where
//! neither a flat boundary's layering nor the intruder shapes the packing.
//!
//! - The **packing fraction** is the share of the region's area covered by discs, sampled on
//!   a square grid of [`SAMPLE_SPACING`] `d_g` (the sampling error is about the spacing
//!   times the discs' perimeter per area, a few 1e-4; `tests` check it on a crystal).
//! - A **contact** is a pair of discs that carries force in the recorded network
//!   (`output::contacts`), or, where no forces were recorded, a pair whose surfaces are less
//!   than [`CONTACT_GAP`] `d_g` apart (which counts within 0.1 of the forces' `Z`).
//! - The **coordination number** `Z` is the mean number of contacts of the discs whose
//!   centres lie in the region, counting their contacts with any body. A **rattler** has
//!   fewer than two contacts: it carries no load. `Z` without the rattlers is the mechanical
//!   coordination of the load-bearing network.
//! - The **fabric** of the contact normals `n` of the region's discs is the tensor `<n n>`;
//!   its anisotropy is `a = 2 (l_1 - l_2)` with `l_1 >= l_2` its eigenvalues, the `a` of the
//!   angular density of normals `P(theta) ~ 1 + a cos 2 (theta - theta_a)` (Rothenburg &
//!   Bathurst 1989): 0 when isotropic, 2 when every normal lies along one line. Its direction
//!   `theta_a` is the angle of the major axis from `x`.

use crate::analysis::neighbours::NeighbourGrid;
use crate::output::contacts::Contact;
use serde::{Deserialize, Serialize};

/// Margin of the bulk region along every boundary and the intruder, `d_g`: five small
/// diameters, past the layering a flat wall induces (two to three layers).
pub const BULK_MARGIN: f64 = 5.0;
/// Spacing of the sample points of the packing fraction, `d_g`.
pub const SAMPLE_SPACING: f64 = 0.05;
/// Two discs whose surfaces are closer than this (`d_g`) touch, when no forces were
/// recorded. The count has no plateau in the gap: on the small scene's last state the bulk
/// `Z` is 3.28, 3.44, 3.61, 3.78, 3.84 and 3.98 at gaps of 1e-5, 1e-4, 3e-4, 1e-3, 3e-3 and
/// 1e-2 `d_g`, against 3.68 from the force-carrying contacts; a thousandth of a diameter,
/// the size of the engine's resting overlaps, counts within 0.1 of the forces
/// (`tests/suite/forces.rs`, `contacts_from_gaps_agree_with_the_recorded_network`).
pub const CONTACT_GAP: f64 = 1e-3;

/// The cell and intruder of one rest state, `d_g`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// Half the inner width (walls at `x = +-half_width`).
    pub half_width: f64,
    /// Height of the floor.
    pub floor_y: f64,
    /// Height of the bottom of the lowest lid (the top of the pile).
    pub top_y: f64,
    /// Intruder width `D`.
    pub intruder_width: f64,
    /// Height of the top of the intruder's cap.
    pub tip_y: f64,
}

impl Cell {
    /// Whether `(x, y)` lies inside the intruder (bar and cap).
    pub fn in_intruder(&self, x: f64, y: f64) -> bool {
        let half = 0.5 * self.intruder_width;
        let cy = self.tip_y - half;
        if y <= cy {
            x.abs() <= half
        } else {
            x * x + (y - cy).powi(2) <= half * half
        }
    }

    /// Whether `(x, y)` lies in the cell's space for discs: between the walls, above the
    /// floor, below the lids and outside the intruder.
    pub fn in_space(&self, x: f64, y: f64) -> bool {
        x.abs() <= self.half_width
            && y >= self.floor_y
            && y <= self.top_y
            && !self.in_intruder(x, y)
    }
}

/// The bulk region of a rest state: the cell less [`BULK_MARGIN`] along the walls, the
/// floor, the lowest lid and the intruder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BulkRegion {
    /// The cell it lies in.
    pub cell: Cell,
    /// The margin, `d_g`.
    pub margin: f64,
}

impl BulkRegion {
    /// The bulk region of `cell` with the default margin.
    pub fn of(cell: Cell) -> BulkRegion {
        BulkRegion {
            cell,
            margin: BULK_MARGIN,
        }
    }

    /// Whether `(x, y)` lies in the region.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        let c = &self.cell;
        let m = self.margin;
        if x.abs() > c.half_width - m || y < c.floor_y + m || y > c.top_y - m {
            return false;
        }
        // At least `m` from the intruder: outside the bar widened by `m` and the cap's
        // circle grown by `m`.
        let half = 0.5 * c.intruder_width;
        let cy = c.tip_y - half;
        if y <= cy {
            x.abs() > half + m
        } else {
            x * x + (y - cy).powi(2) > (half + m).powi(2)
        }
    }
}

/// The covered sample points of a state: a square grid of `spacing` over the cell, a point
/// covered when it lies inside a disc.
pub struct CoveredPoints {
    x0: f64,
    y0: f64,
    spacing: f64,
    nx: usize,
    ny: usize,
    covered: Vec<bool>,
}

impl CoveredPoints {
    /// Marks the sample points of `cell` covered by the discs (centres `positions`, radii
    /// `radii`; discs with a non-finite centre are left out).
    pub fn new(cell: &Cell, positions: &[[f32; 2]], radii: &[f32], spacing: f64) -> CoveredPoints {
        let x0 = -cell.half_width;
        let y0 = cell.floor_y;
        let nx = ((2.0 * cell.half_width / spacing).ceil() as usize).max(1);
        let ny = (((cell.top_y - cell.floor_y) / spacing).ceil().max(1.0) as usize).min(1 << 20);
        let mut covered = vec![false; nx * ny];
        for (p, &r) in positions.iter().zip(radii) {
            let (px, py, r) = (p[0] as f64, p[1] as f64, r as f64);
            if !(px.is_finite() && py.is_finite()) {
                continue;
            }
            let ix0 = (((px - r - x0) / spacing).floor().max(0.0)) as usize;
            let iy0 = (((py - r - y0) / spacing).floor().max(0.0)) as usize;
            let ix1 = (((px + r - x0) / spacing).ceil().max(0.0) as usize).min(nx);
            let iy1 = (((py + r - y0) / spacing).ceil().max(0.0) as usize).min(ny);
            for iy in iy0..iy1 {
                let y = y0 + (iy as f64 + 0.5) * spacing;
                for ix in ix0..ix1 {
                    let x = x0 + (ix as f64 + 0.5) * spacing;
                    if (x - px).powi(2) + (y - py).powi(2) <= r * r {
                        covered[iy * nx + ix] = true;
                    }
                }
            }
        }
        CoveredPoints {
            x0,
            y0,
            spacing,
            nx,
            ny,
            covered,
        }
    }

    /// Calls `f(x, y, covered)` for every sample point.
    pub fn for_each(&self, mut f: impl FnMut(f64, f64, bool)) {
        for iy in 0..self.ny {
            let y = self.y0 + (iy as f64 + 0.5) * self.spacing;
            for ix in 0..self.nx {
                let x = self.x0 + (ix as f64 + 0.5) * self.spacing;
                f(x, y, self.covered[iy * self.nx + ix]);
            }
        }
    }

    /// The share of the sample points in `inside` that are covered (NaN when none is
    /// inside).
    pub fn fraction(&self, inside: impl Fn(f64, f64) -> bool) -> f64 {
        let (mut n, mut k) = (0usize, 0usize);
        self.for_each(|x, y, c| {
            if inside(x, y) {
                n += 1;
                k += c as usize;
            }
        });
        if n == 0 {
            f64::NAN
        } else {
            k as f64 / n as f64
        }
    }
}

/// The contacts of every disc in a recorded network: for each of `discs` discs, the unit
/// normals of its force-carrying contacts, pointing away from it (a contact with zero
/// normal and tangential force is none).
pub fn contacts_from_network(contacts: &[Contact], discs: usize) -> Vec<Vec<[f64; 2]>> {
    let mut out = vec![Vec::new(); discs];
    for c in contacts {
        if c.normal_force <= 0.0 && c.tangential_force == 0.0 {
            continue;
        }
        let n = [c.normal[0] as f64, c.normal[1] as f64];
        // The normal points from a to b: away from a, towards b.
        if let Some(v) = usize::try_from(c.a).ok().and_then(|a| out.get_mut(a)) {
            v.push(n);
        }
        if let Some(v) = usize::try_from(c.b).ok().and_then(|b| out.get_mut(b)) {
            v.push([-n[0], -n[1]]);
        }
    }
    out
}

/// The disc–disc contacts of every disc from positions alone: pairs whose surfaces are
/// closer than `gap` (`d_g`). Contacts with walls, the floor, lids and the intruder are not
/// counted, so use it for the discs of the bulk region only.
pub fn contacts_from_gaps(positions: &[[f32; 2]], radii: &[f32], gap: f64) -> Vec<Vec<[f64; 2]>> {
    let largest = radii.iter().copied().fold(0.0f32, f32::max) as f64;
    let grid = NeighbourGrid::new(positions, (2.0 * largest + gap) as f32);
    let mut out = vec![Vec::new(); positions.len()];
    for (i, p) in positions.iter().enumerate() {
        if !(p[0].is_finite() && p[1].is_finite()) {
            continue;
        }
        grid.for_each_near(*p, |j| {
            if j <= i {
                return;
            }
            let q = positions[j];
            let (dx, dy) = ((q[0] - p[0]) as f64, (q[1] - p[1]) as f64);
            let d = (dx * dx + dy * dy).sqrt();
            if d > 0.0 && d - (radii[i] + radii[j]) as f64 <= gap {
                out[i].push([dx / d, dy / d]);
                out[j].push([-dx / d, -dy / d]);
            }
        });
    }
    out
}

/// The structure of one rest state in its bulk region.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Structure {
    /// Discs whose centres lie in the region.
    pub discs: usize,
    /// Packing fraction of the region.
    pub packing_fraction: f64,
    /// Mean contacts per disc, `Z`.
    pub coordination: f64,
    /// Mean contacts per disc without the rattlers.
    pub coordination_without_rattlers: f64,
    /// Share of the discs with fewer than two contacts.
    pub rattlers: f64,
    /// Anisotropy `2 (l_1 - l_2)` of the fabric tensor of the contact normals.
    pub fabric_anisotropy: f64,
    /// Angle of the fabric's major axis from `x`, degrees in `[0, 180)` (90: vertical).
    pub fabric_angle: f64,
}

/// The structure of a state in `region`: discs `positions` and `radii`, `contacts` each
/// disc's normals ([`contacts_from_network`] or [`contacts_from_gaps`]), `coverage` its
/// sampled discs.
pub fn structure(
    region: &BulkRegion,
    positions: &[[f32; 2]],
    contacts: &[Vec<[f64; 2]>],
    coverage: &CoveredPoints,
) -> Structure {
    let inside: Vec<usize> = positions
        .iter()
        .enumerate()
        .filter(|(_, p)| region.contains(p[0] as f64, p[1] as f64))
        .map(|(i, _)| i)
        .collect();
    let n = inside.len();
    let counts: Vec<usize> = inside
        .iter()
        .map(|&i| contacts.get(i).map_or(0, |c| c.len()))
        .collect();
    let total: usize = counts.iter().sum();
    let rattlers = counts.iter().filter(|&&c| c < 2).count();
    let bearing: usize = counts.iter().filter(|&&c| c >= 2).sum();
    let mut f = [0.0f64; 3];
    let mut normals = 0usize;
    for &i in &inside {
        for v in contacts.get(i).into_iter().flatten() {
            f[0] += v[0] * v[0];
            f[1] += v[0] * v[1];
            f[2] += v[1] * v[1];
            normals += 1;
        }
    }
    let (anisotropy, angle) = if normals == 0 {
        (f64::NAN, f64::NAN)
    } else {
        let [a, b, c] = f.map(|v| v / normals as f64);
        fabric_eigen(a, b, c)
    };
    let ratio = |num: usize, den: usize| {
        if den == 0 {
            f64::NAN
        } else {
            num as f64 / den as f64
        }
    };
    Structure {
        discs: n,
        packing_fraction: coverage.fraction(|x, y| region.contains(x, y)),
        coordination: ratio(total, n),
        coordination_without_rattlers: ratio(bearing, n - rattlers),
        rattlers: ratio(rattlers, n),
        fabric_anisotropy: anisotropy,
        fabric_angle: angle,
    }
}

/// Anisotropy `2 (l_1 - l_2)` and major-axis angle (degrees in `[0, 180)`) of the symmetric
/// tensor `[[a, b], [b, c]]` of trace 1.
fn fabric_eigen(a: f64, b: f64, c: f64) -> (f64, f64) {
    let half_diff = 0.5 * (a - c);
    let r = (half_diff * half_diff + b * b).sqrt();
    let angle = 0.5 * b.atan2(half_diff).to_degrees();
    (4.0 * r / (a + c), angle.rem_euclid(180.0))
}

/// Local packing fraction and coordination number on square bins, summed over states and
/// runs: the maps of state 0 and of the last state.
#[derive(Debug, Clone, PartialEq)]
pub struct StructureMaps {
    /// Left and bottom edges of the bins, `d_g`.
    pub origin: [f64; 2],
    /// Side of a bin, `d_g`.
    pub bin: f64,
    /// Bins along `x` and `y`.
    pub nx: usize,
    /// See `nx`.
    pub ny: usize,
    /// Covered and all sample points in the cell's space, per bin.
    covered: Vec<u64>,
    samples: Vec<u64>,
    /// Contacts and discs (by centre), per bin.
    contacts: Vec<u64>,
    discs: Vec<u64>,
}

impl StructureMaps {
    /// Empty maps over `x in [-half_width, half_width]`, `y in [y0, y1]`.
    pub fn new(half_width: f64, y0: f64, y1: f64, bin: f64) -> StructureMaps {
        let nx = ((2.0 * half_width / bin).ceil() as usize).max(1);
        let ny = (((y1 - y0) / bin).ceil().max(1.0) as usize).min(4096);
        StructureMaps {
            origin: [-half_width, y0],
            bin,
            nx,
            ny,
            covered: vec![0; nx * ny],
            samples: vec![0; nx * ny],
            contacts: vec![0; nx * ny],
            discs: vec![0; nx * ny],
        }
    }

    fn index(&self, x: f64, y: f64) -> Option<usize> {
        let ix = ((x - self.origin[0]) / self.bin).floor();
        let iy = ((y - self.origin[1]) / self.bin).floor();
        (ix >= 0.0 && iy >= 0.0 && (ix as usize) < self.nx && (iy as usize) < self.ny)
            .then(|| iy as usize * self.nx + ix as usize)
    }

    /// Adds one state: its sampled coverage within `cell`'s space, its discs and their
    /// contacts.
    pub fn add(
        &mut self,
        cell: &Cell,
        coverage: &CoveredPoints,
        positions: &[[f32; 2]],
        contacts: &[Vec<[f64; 2]>],
    ) {
        coverage.for_each(|x, y, c| {
            if cell.in_space(x, y) {
                if let Some(i) = self.index(x, y) {
                    self.samples[i] += 1;
                    self.covered[i] += c as u64;
                }
            }
        });
        for (k, p) in positions.iter().enumerate() {
            if let Some(i) = self.index(p[0] as f64, p[1] as f64) {
                self.discs[i] += 1;
                self.contacts[i] += contacts.get(k).map_or(0, |c| c.len()) as u64;
            }
        }
    }

    /// Adds another set of maps of the same bins.
    pub fn merge(&mut self, other: &StructureMaps) {
        if (self.nx, self.ny) != (other.nx, other.ny) {
            return;
        }
        for (a, b) in [
            (&mut self.covered, &other.covered),
            (&mut self.samples, &other.samples),
            (&mut self.contacts, &other.contacts),
            (&mut self.discs, &other.discs),
        ] {
            for (x, y) in a.iter_mut().zip(b) {
                *x += y;
            }
        }
    }

    /// The packing fraction of each bin, row-major from the bottom (`None`: no sample point
    /// of the cell's space, or fewer than half the bin's, as along the intruder).
    pub fn packing_fraction(&self, states: usize) -> Vec<Option<f64>> {
        let full = (self.bin / SAMPLE_SPACING).powi(2) * states.max(1) as f64;
        self.covered
            .iter()
            .zip(&self.samples)
            .map(|(&c, &n)| (n as f64 >= 0.5 * full).then(|| c as f64 / n as f64))
            .collect()
    }

    /// The mean coordination number of the discs centred in each bin (`None`: no disc).
    pub fn coordination(&self) -> Vec<Option<f64>> {
        self.contacts
            .iter()
            .zip(&self.discs)
            .map(|(&c, &n)| (n > 0).then(|| c as f64 / n as f64))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn open_cell(half_width: f64, top: f64) -> Cell {
        Cell {
            half_width,
            floor_y: 0.0,
            top_y: top,
            intruder_width: 1.0,
            // Far below the floor: no intruder in the cell.
            tip_y: -100.0,
        }
    }

    /// A triangular crystal of unit discs in contact: packing fraction pi / (2 sqrt 3),
    /// six contacts each, isotropic fabric.
    fn crystal(half_width: f64, top: f64) -> (Vec<[f32; 2]>, Vec<f32>) {
        let mut p = Vec::new();
        let h = 3f64.sqrt() / 2.0;
        let mut row = 0;
        loop {
            let y = 0.5 + row as f64 * h;
            if y > top - 0.5 {
                break;
            }
            let shift = if row % 2 == 0 { 0.0 } else { 0.5 };
            let mut x = -half_width + 0.5 + shift;
            while x <= half_width - 0.5 {
                p.push([x as f32, y as f32]);
                x += 1.0;
            }
            row += 1;
        }
        let r = vec![0.5; p.len()];
        (p, r)
    }

    #[test]
    fn a_triangular_crystal_has_its_packing_fraction_six_contacts_and_no_fabric() {
        let cell = open_cell(20.0, 40.0);
        let (p, r) = crystal(20.0, 40.0);
        let region = BulkRegion::of(cell);
        let cov = CoveredPoints::new(&cell, &p, &r, SAMPLE_SPACING);
        let contacts = contacts_from_gaps(&p, &r, CONTACT_GAP);
        let s = structure(&region, &p, &contacts, &cov);
        let exact = std::f64::consts::PI / (2.0 * 3f64.sqrt());
        assert!((s.packing_fraction - exact).abs() < 3e-3, "{s:?}");
        assert_eq!(s.coordination, 6.0);
        assert_eq!(s.rattlers, 0.0);
        assert!(s.fabric_anisotropy.abs() < 1e-6, "{s:?}");
    }

    #[test]
    fn a_square_column_has_vertical_fabric_and_its_ends_are_rattlers() {
        // Two discs stacked, apart from anything else: each has one contact, along y.
        let p = vec![[0.0f32, 10.0], [0.0, 11.0]];
        let r = vec![0.5f32; 2];
        let cell = open_cell(20.0, 40.0);
        let cov = CoveredPoints::new(&cell, &p, &r, SAMPLE_SPACING);
        let contacts = contacts_from_gaps(&p, &r, CONTACT_GAP);
        let s = structure(&BulkRegion::of(cell), &p, &contacts, &cov);
        assert_eq!(s.discs, 2);
        assert_eq!(s.coordination, 1.0);
        assert_eq!(s.rattlers, 1.0);
        assert!((s.fabric_anisotropy - 2.0).abs() < 1e-9, "{s:?}");
        assert!((s.fabric_angle - 90.0).abs() < 1e-9, "{s:?}");
    }

    #[test]
    fn the_bulk_region_keeps_its_margin_from_every_boundary_and_the_intruder() {
        let cell = Cell {
            half_width: 20.0,
            floor_y: -10.0,
            top_y: 30.0,
            intruder_width: 4.0,
            tip_y: 0.0,
        };
        let r = BulkRegion::of(cell);
        // Above the cap (centre at y = -2, radius 2): the margin from its top at y = 0.
        assert!(r.contains(0.0, 5.1) && !r.contains(0.0, 4.9));
        assert!(r.contains(7.1, -2.0) && !r.contains(6.9, -2.0));
        assert!(!r.contains(15.1, 10.0) && r.contains(14.9, 10.0));
        assert!(!r.contains(10.0, -5.1) && !r.contains(10.0, 25.1));
        assert!(cell.in_intruder(0.0, -1.0) && !cell.in_intruder(1.9, -0.1));
    }

    #[test]
    fn network_contacts_point_away_from_each_disc() {
        let c = Contact {
            a: 0,
            b: crate::output::contacts::body::FLOOR,
            point: [0.0, 0.0],
            normal: [0.0, -1.0],
            normal_force: 1.0,
            tangential_force: 0.0,
        };
        let zero = Contact {
            a: 0,
            b: 1,
            normal_force: 0.0,
            ..c
        };
        let n = contacts_from_network(&[c, zero], 2);
        assert_eq!(n[0], vec![[0.0, -1.0]]);
        assert!(n[1].is_empty());
    }

    #[test]
    fn the_maps_give_the_crystal_fraction_in_full_bins() {
        let cell = open_cell(10.0, 20.0);
        let (p, r) = crystal(10.0, 20.0);
        let cov = CoveredPoints::new(&cell, &p, &r, SAMPLE_SPACING);
        let contacts = contacts_from_gaps(&p, &r, CONTACT_GAP);
        let mut maps = StructureMaps::new(10.0, 0.0, 20.0, 4.0);
        maps.add(&cell, &cov, &p, &contacts);
        let phi = maps.packing_fraction(1);
        let centre = phi[2 * maps.nx + 2].unwrap();
        assert!((centre - 0.9069).abs() < 0.03, "{centre}");
        assert_eq!(maps.coordination()[2 * maps.nx + 2], Some(6.0));
    }
}
