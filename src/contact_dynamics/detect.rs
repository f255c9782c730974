//! Contact detection: which pairs of bodies may touch within the next time step, and the
//! geometry of each such contact — its gap (distance between the surfaces, negative when
//! they overlap), its unit normal, its point, and the lever arms of the discs' rotation.
//!
//! Candidates are the pairs whose gap is below an activation distance: disc–disc pairs
//! found through a uniform grid of cells as wide as the largest disc plus that distance
//! (each disc looks at its own and the eight neighbouring cells), and every disc against
//! every lid (box) and imposed body (box or capsule) whose bounding box it comes near.
//! Detection is redone every time step from the positions; its cost is linear in the discs.
//!
//! A contact is between slots `a < b` (a disc always comes first: discs have the lowest
//! slots); its normal points from `a` towards `b`, its tangent is the normal turned a
//! quarter turn anticlockwise, `t = (-n_y, n_x)`, and an impulse `r_n n + r_t t` acts on
//! `b` (its opposite on `a`). The candidates are sorted by `(a, b)`: a deterministic order,
//! bottom of the pile to top when the discs' slots are (as [`crate::contact_dynamics::cell`]
//! orders them), which the solver sweeps and the warm start matches.

use super::bodies::{Bodies, Shape};

/// The candidate contacts of one time step, as flat arrays.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Candidates {
    /// First body (the lower slot).
    pub a: Vec<u32>,
    /// Second body.
    pub b: Vec<u32>,
    /// `(a << 32) | b`: the pair, sorted ascending.
    pub key: Vec<u64>,
    /// Unit normal from `a` towards `b`.
    pub normal: Vec<[f64; 2]>,
    /// Gap between the surfaces along the normal, `d_g` (negative: overlap).
    pub gap: Vec<f64>,
    /// The contact point: midway between the two surfaces, `d_g`.
    pub point: Vec<[f64; 2]>,
    /// The lever arm of each body's rotation on the tangential velocity, `(rho_a x t, rho_b
    /// x t)`: `+r_a` for a disc `a`, `-r_b` for a disc `b`, 0 for a body that cannot rotate.
    pub lever: Vec<[f64; 2]>,
}

impl Candidates {
    /// Number of candidates.
    pub fn len(&self) -> usize {
        self.a.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.a.is_empty()
    }

    fn clear(&mut self) {
        self.a.clear();
        self.b.clear();
        self.key.clear();
        self.normal.clear();
        self.gap.clear();
        self.point.clear();
        self.lever.clear();
    }

    fn push(&mut self, e: &Entry) {
        self.a.push(e.a);
        self.b.push(e.b);
        self.key.push(e.key());
        self.normal.push(e.normal);
        self.gap.push(e.gap);
        self.point.push(e.point);
        self.lever.push(e.lever);
    }
}

/// One contact's geometry before it joins the sorted list.
#[derive(Debug, Clone, Copy)]
struct Entry {
    a: u32,
    b: u32,
    normal: [f64; 2],
    gap: f64,
    point: [f64; 2],
    lever: [f64; 2],
}

impl Entry {
    fn key(&self) -> u64 {
        ((self.a as u64) << 32) | self.b as u64
    }
}

/// The uniform grid of the disc–disc search and the buffers of the detection, kept from
/// one time step to the next so that detection allocates nothing once warm.
#[derive(Debug, Clone, Default)]
pub struct Detector {
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    disc_cell: Vec<u32>,
    fill: Vec<u32>,
    local: Vec<Entry>,
}

/// Most cells the grid may have per disc: a disc that has left the pile far behind makes
/// the cells wider rather than the grid huge.
const MAX_CELLS_PER_DISC: usize = 4;

impl Detector {
    /// A detector with empty buffers.
    pub fn new() -> Detector {
        Detector::default()
    }

    /// Every pair of `bodies` whose gap is below `alert` (`d_g`), into `out`, sorted.
    pub fn detect(&mut self, bodies: &Bodies, alert: f64, out: &mut Candidates) {
        out.clear();
        let n = bodies.discs;
        if n == 0 {
            return;
        }
        let r_max = bodies.radius.iter().copied().fold(0.0, f64::max);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in &bodies.pos[..n] {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let mut size = 2.0 * r_max + alert;
        let cells = |size: f64| {
            let nx = ((hi[0] - lo[0]) / size).floor() as usize + 1;
            let ny = ((hi[1] - lo[1]) / size).floor() as usize + 1;
            (nx, ny)
        };
        let (mut nx, mut ny) = cells(size);
        while nx.saturating_mul(ny) > MAX_CELLS_PER_DISC * n + 16 {
            size *= 2.0;
            (nx, ny) = cells(size);
        }
        let cell_of = |p: [f64; 2]| {
            let cx = (((p[0] - lo[0]) / size) as usize).min(nx - 1);
            let cy = (((p[1] - lo[1]) / size) as usize).min(ny - 1);
            (cx, cy)
        };
        // Counting sort of the discs into their cells.
        self.cell_start.clear();
        self.cell_start.resize(nx * ny + 1, 0);
        self.disc_cell.clear();
        for p in &bodies.pos[..n] {
            let (cx, cy) = cell_of(*p);
            let c = (cy * nx + cx) as u32;
            self.disc_cell.push(c);
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..nx * ny {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_items.clear();
        self.cell_items.resize(n, 0);
        // The next free place of each cell.
        self.fill.clear();
        self.fill.extend_from_slice(&self.cell_start[..nx * ny]);
        for (i, &c) in self.disc_cell.iter().enumerate() {
            let at = &mut self.fill[c as usize];
            self.cell_items[*at as usize] = i as u32;
            *at += 1;
        }
        for i in 0..n {
            self.local.clear();
            let c = self.disc_cell[i] as usize;
            let (cx, cy) = (c % nx, c / nx);
            let disc = Disc::of(bodies, i);
            for gy in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
                for gx in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                    let g = gy * nx + gx;
                    let (s, e) = (self.cell_start[g], self.cell_start[g + 1]);
                    for &j in &self.cell_items[s as usize..e as usize] {
                        let j = j as usize;
                        if j <= i {
                            continue;
                        }
                        if let Some(e) = disc_disc(disc, Disc::of(bodies, j), alert) {
                            self.local.push(e);
                        }
                    }
                }
            }
            for l in n..bodies.first_imposed() {
                let half = bodies.lid_half[l - n];
                if let Some(e) = disc_box(disc, l, bodies.pos[l], half, alert) {
                    self.local.push(e);
                }
            }
            for s in bodies.first_imposed()..bodies.len() {
                let e = match bodies.shape(s) {
                    Shape::Box { half } => disc_box(disc, s, bodies.pos[s], half, alert),
                    Shape::Capsule {
                        half_length,
                        radius,
                    } => disc_capsule(disc, s, bodies.pos[s], half_length, radius, alert),
                };
                if let Some(e) = e {
                    self.local.push(e);
                }
            }
            // A handful per disc: sorting them keeps the whole list sorted by pair.
            self.local.sort_unstable_by_key(|e| e.key());
            for e in &self.local {
                out.push(e);
            }
        }
    }
}

/// A disc as the detection sees it: its index, centre and radius.
#[derive(Debug, Clone, Copy)]
struct Disc {
    index: usize,
    centre: [f64; 2],
    radius: f64,
}

impl Disc {
    fn of(bodies: &Bodies, index: usize) -> Disc {
        Disc {
            index,
            centre: bodies.pos[index],
            radius: bodies.radius[index],
        }
    }
}

/// The contact of discs `a` and `b` (`a.index < b.index`), if their gap is below `alert`.
fn disc_disc(a: Disc, b: Disc, alert: f64) -> Option<Entry> {
    let (pi, ri, pj, rj) = (a.centre, a.radius, b.centre, b.radius);
    let offset = [pj[0] - pi[0], pj[1] - pi[1]];
    let (normal, d) = nearer_than(offset, ri + rj + alert, [0.0, 1.0])?;
    let gap = d - ri - rj;
    let s = ri + 0.5 * gap;
    Some(Entry {
        a: a.index as u32,
        b: b.index as u32,
        normal,
        gap,
        point: [pi[0] + s * normal[0], pi[1] + s * normal[1]],
        lever: [ri, -rj],
    })
}

/// The contact of `disc` with the box `slot` (centre `bc`, half-extents `half`), if their
/// gap is below `alert`.
fn disc_box(disc: Disc, slot: usize, bc: [f64; 2], half: [f64; 2], alert: f64) -> Option<Entry> {
    let (c, r) = (disc.centre, disc.radius);
    let (ox, oy) = (c[0] - bc[0], c[1] - bc[1]);
    if ox.abs() >= half[0] + r + alert || oy.abs() >= half[1] + r + alert {
        return None;
    }
    // The box's point nearest the centre.
    let qx = ox.clamp(-half[0], half[0]);
    let qy = oy.clamp(-half[1], half[1]);
    let (dx, dy) = (ox - qx, oy - qy);
    let d2 = dx * dx + dy * dy;
    let (normal, gap, q) = if d2 > 0.0 {
        let d = d2.sqrt();
        if d - r >= alert {
            return None;
        }
        // From the disc towards the box.
        ([-dx / d, -dy / d], d - r, [bc[0] + qx, bc[1] + qy])
    } else {
        // The centre is inside the box: out through the nearest face.
        let (px, py) = (half[0] - ox.abs(), half[1] - oy.abs());
        if px < py {
            let s = if ox >= 0.0 { 1.0 } else { -1.0 };
            ([-s, 0.0], -px - r, [bc[0] + s * half[0], c[1]])
        } else {
            let s = if oy >= 0.0 { 1.0 } else { -1.0 };
            ([0.0, -s], -py - r, [c[0], bc[1] + s * half[1]])
        }
    };
    Some(against_wall(disc, slot, normal, gap, q))
}

/// The contact of `disc` with the vertical capsule `slot` (centre `bc`, straight
/// half-length `half_length`, radius `radius`), if their gap is below `alert`.
fn disc_capsule(
    disc: Disc,
    slot: usize,
    bc: [f64; 2],
    half_length: f64,
    radius: f64,
    alert: f64,
) -> Option<Entry> {
    let (c, r) = (disc.centre, disc.radius);
    // The axis's point nearest the centre.
    let sy = (c[1] - bc[1]).clamp(-half_length, half_length);
    // From the disc towards the axis, as from disc i towards disc j.
    let towards = [-(c[0] - bc[0]), -(c[1] - bc[1] - sy)];
    let (normal, d) = nearer_than(towards, r + radius + alert, [1.0, 0.0])?;
    let gap = d - r - radius;
    let axis = [bc[0], bc[1] + sy];
    let q = [axis[0] - radius * normal[0], axis[1] - radius * normal[1]];
    Some(against_wall(disc, slot, normal, gap, q))
}

/// The contact of `disc` with the wall body `slot` along `normal` (from the disc towards
/// the wall), the wall's surface point being `q`: the contact point lies halfway between
/// the two surfaces.
fn against_wall(disc: Disc, slot: usize, normal: [f64; 2], gap: f64, q: [f64; 2]) -> Entry {
    let (c, r) = (disc.centre, disc.radius);
    let surface = [c[0] + r * normal[0], c[1] + r * normal[1]];
    Entry {
        a: disc.index as u32,
        b: slot as u32,
        normal,
        gap,
        point: [0.5 * (surface[0] + q[0]), 0.5 * (surface[1] + q[1])],
        lever: [r, 0.0],
    }
}

/// The unit vector along `offset` and its length, if that length is below `reach`
/// (`fallback` where the two centres coincide).
fn nearer_than(offset: [f64; 2], reach: f64, fallback: [f64; 2]) -> Option<([f64; 2], f64)> {
    let [dx, dy] = offset;
    if dx.abs() >= reach || dy.abs() >= reach {
        return None;
    }
    let d2 = dx * dx + dy * dy;
    if d2 >= reach * reach {
        return None;
    }
    let d = d2.sqrt();
    let normal = if d > 0.0 { [dx / d, dy / d] } else { fallback };
    Some((normal, d))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bodies_with(discs: &[([f64; 2], f64)]) -> Bodies {
        let mut b = Bodies::new();
        for (k, &(p, r)) in discs.iter().enumerate() {
            b.add_disc(p, r, 1.0, true, 0.0, k as i32);
        }
        b
    }

    #[test]
    fn the_grid_finds_every_pair_a_brute_force_search_finds() {
        // A deterministic scatter of 300 discs of two sizes.
        let mut discs = Vec::new();
        let mut s = 12345u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..300 {
            let r = if next() < 0.5 { 0.5 } else { 0.625 };
            discs.push(([20.0 * next(), 15.0 * next()], r));
        }
        let b = bodies_with(&discs);
        let alert = 0.05;
        let mut out = Candidates::default();
        Detector::new().detect(&b, alert, &mut out);
        let mut brute = Vec::new();
        for i in 0..discs.len() {
            for j in i + 1..discs.len() {
                let (p, q) = (discs[i].0, discs[j].0);
                let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
                if d - discs[i].1 - discs[j].1 < alert {
                    brute.push(((i as u64) << 32) | j as u64);
                }
            }
        }
        assert!(brute.len() > 50, "{}", brute.len());
        assert_eq!(out.key, brute);
    }

    #[test]
    fn a_disc_against_a_box_a_corner_and_a_capsule() {
        let mut b = bodies_with(&[([0.0, 0.45], 0.5), ([5.0, 5.0], 0.5), ([10.0, 2.0], 0.5)]);
        // A floor whose top is y = 0; a box whose corner is at (4.5, 4.5); a capsule
        // whose upper end's centre is at (10, 1).
        b.add_imposed([0.0, -1.0], Shape::Box { half: [10.0, 1.0] }, 0.0, -1);
        b.add_imposed([4.0, 4.0], Shape::Box { half: [0.5, 0.5] }, 0.0, -2);
        b.add_imposed(
            [10.0, -1.0],
            Shape::Capsule {
                half_length: 2.0,
                radius: 0.5,
            },
            0.0,
            -4,
        );
        let mut out = Candidates::default();
        Detector::new().detect(&b, 0.5, &mut out);
        assert_eq!(out.len(), 3);
        // The floor: overlap 0.05, normal down (from the disc into the floor).
        assert_eq!((out.a[0], out.b[0]), (0, 3));
        assert!((out.gap[0] + 0.05).abs() < 1e-12);
        assert_eq!(out.normal[0], [0.0, -1.0]);
        assert!((out.point[0][1] + 0.025).abs() < 1e-12);
        // The corner: along the diagonal.
        let g = (0.5f64 * 0.5 * 2.0).sqrt() - 0.5;
        assert!((out.gap[1] - g).abs() < 1e-12);
        let h = -(0.5f64).sqrt();
        assert!((out.normal[1][0] - h).abs() < 1e-12 && (out.normal[1][1] - h).abs() < 1e-12);
        // The capsule's round end: centres 1 apart, so the gap is 0.
        assert!(out.gap[2].abs() < 1e-12);
        assert_eq!(out.normal[2], [0.0, -1.0]);
        assert_eq!(out.lever[2], [0.5, 0.0]);
    }
}
