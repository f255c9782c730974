//! The free space above the intruder's tip in one rest state: the region, connected to the
//! space just above the cap, where a probe disc fits without overlapping a disc, a wall or
//! the intruder.
//!
//! # Method: a fine grid
//!
//! The region is found on a square grid of spacing [`FreeSpaceParams::grid`] (0.02 `d_g`)
//! over a window around the tip. A grid point is *open* when a probe disc of radius
//! [`FreeSpaceParams::probe_radius`] centred there overlaps nothing: its distance to every
//! disc centre is at least `r_i + r_probe`, to the intruder's outline (the bar `|x| <= D/2`
//! capped by the half-disc of radius `D/2`) and to the walls and floor at least `r_probe`.
//! The *seeds* are the open points where the probe sits on the top of the cap (the probe's
//! centre between `r_probe` and `r_probe + 1.5 grid` from the half-circle, at 45 degrees or
//! more above its equator: the cap's flanks face the discs beside the intruder, not the
//! space above it). The region is a set of open points connected to a seed through open
//! points (4-neighbour steps); where the seeds fall into several such sets (of at least
//! the least area), the free space is the largest held-open one, else the largest.
//! The *free space* is the part of the plane that the probe covers from the points of the
//! region (the region dilated by `r_probe`): its area and height are reported.
//!
//! A grid rather than an exact pore network of the disc centres (a Delaunay or power
//! diagram): the intruder is not a disc, and the grid takes its bar and cap, the walls and
//! the probe exactly as they are, with no degenerate triangulations; its error is a
//! fraction of the spacing along the boundary (checked against a grid four times finer in
//! the tests), and the boundary it traces gives the discs lining the space in order.
//!
//! # Held open
//!
//! The window reaches [`FreeSpaceParams::reach`] beside the intruder and below the cap's
//! centre, and [`FreeSpaceParams::max_height`] above the tip. A region that reaches the
//! window's edge connects to the rest of the pore space (a probe can leave it): it is
//! *open*. A region that does not is *held open* by the discs around it. A region whose
//! free space is smaller than [`FreeSpaceParams::min_area`] is no free space at all.
//!
//! # Boundary
//!
//! The region's outer boundary is traced on the grid (the edges between region points and
//! the points around it, region on the left: counter-clockwise). Each edge belongs to the
//! body that closes the point outside it to the probe: a disc, the intruder, a wall, or
//! the window's edge. Read around the boundary, these owners are the discs lining the
//! space in order ([`FreeSpace::boundary`]).

use super::grid::{cover, disc_stencil, flood, GridMask};
use crate::analysis::neighbours::NeighbourGrid;

/// Settings of the free space above the tip, lengths in `d_g`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeSpaceParams {
    /// Radius of the probe disc that must fit in the space (0.12: it passes between two
    /// discs whose surfaces are 0.24 `d_g` apart, about a quarter of a small disc).
    pub probe_radius: f64,
    /// Smallest area of a free space, `d_g^2`; a smaller pore is no free space (0.2, a
    /// quarter of a small disc's area: the pores between the cap and the discs resting on
    /// it are smaller).
    pub min_area: f64,
    /// Spacing of the grid (0.02).
    pub grid: f64,
    /// How far the window reaches beside the intruder and below the cap's centre (4).
    pub reach: f64,
    /// How high above the tip the window reaches (10).
    pub max_height: f64,
}

impl Default for FreeSpaceParams {
    fn default() -> Self {
        Self {
            probe_radius: 0.12,
            min_area: 0.2,
            grid: 0.02,
            reach: 4.0,
            max_height: 10.0,
        }
    }
}

/// The walls and floor of the cell in the run's frame, `d_g`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Walls {
    /// Half the inner width of the cell (the walls at `x = +-half_width`).
    pub half_width: f64,
    /// Height of the floor.
    pub floor_y: f64,
}

/// The intruder of one rest state: width `D` and the height of the top of its cap, `d_g`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tip {
    /// Width `D`.
    pub width: f64,
    /// Height of the top of the cap.
    pub tip_y: f64,
}

impl Tip {
    /// Centre of the cap's half-disc.
    pub fn cap_centre(&self) -> [f64; 2] {
        [0.0, self.tip_y - 0.5 * self.width]
    }

    /// Distance from `(x, y)` to the intruder's outline, negative inside it.
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        let half = 0.5 * self.width;
        let cy = self.tip_y - half;
        if y >= cy {
            (x * x + (y - cy) * (y - cy)).sqrt() - half
        } else {
            x.abs() - half
        }
    }

    /// Surface gap between the intruder and a disc at `p` of radius `r`.
    pub fn gap(&self, p: [f64; 2], r: f64) -> f64 {
        self.distance(p[0], p[1]) - r
    }
}

/// What closes a point of the plane to the probe: the owner of a stretch of boundary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Body {
    /// A disc, by its index in the state.
    Disc(usize),
    /// The intruder (cap or bar).
    Intruder,
    /// A wall or the floor.
    Wall,
    /// The edge of the search window: the region goes on beyond it.
    Window,
}

/// The free space above the tip in one rest state.
#[derive(Debug, Clone, PartialEq)]
pub struct FreeSpace {
    /// Whether no probe can leave it (it does not reach the window's edge).
    pub held_open: bool,
    /// Area the probe covers, `d_g^2`.
    pub area: f64,
    /// Height of its highest point above the tip, `d_g`.
    pub height: f64,
    /// Its widest horizontal extent, `d_g`.
    pub span: f64,
    /// The owners of its outer boundary in order, counter-clockwise, each stretch once
    /// (consecutive edges of one owner merged; the first and last entries differ).
    pub boundary: Vec<Body>,
    /// The body closing its top: the owner of the boundary edge over its highest point.
    pub top: Body,
    /// The region as grid points (where the probe's centre fits).
    pub region: GridMask,
    /// The free space as grid points (what the probe covers).
    pub covered: GridMask,
}

impl FreeSpace {
    /// The distinct discs lining the space (every disc on its outer boundary), in order.
    pub fn lining(&self) -> Vec<usize> {
        let mut seen = Vec::new();
        for b in &self.boundary {
            if let Body::Disc(i) = b {
                if !seen.contains(i) {
                    seen.push(*i);
                }
            }
        }
        seen
    }
}

/// Why a state has no free space above the tip.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoFreeSpace {
    /// Empty state, mismatched lengths, a non-finite or non-positive width or setting.
    InvalidInput,
    /// The probe fits nowhere on the cap, or only in pores smaller than the least area.
    Closed,
}

/// The discs of a state near the tip, with their grid.
pub(crate) struct Near {
    /// Index in the state of each near disc.
    pub index: Vec<usize>,
    pub p: Vec<[f64; 2]>,
    pub r: Vec<f64>,
    grid: NeighbourGrid,
    p32: Vec<[f32; 2]>,
}

impl Near {
    /// The usable discs (finite centre, finite positive radius) whose centres lie within
    /// `margin` of the window `[x0, x1] x [y0, y1]`.
    pub(crate) fn new(
        positions: &[[f32; 2]],
        radii: &[f32],
        window: [f64; 4],
        margin: f64,
    ) -> Near {
        let [x0, x1, y0, y1] = window;
        let mut near = Near {
            index: Vec::new(),
            p: Vec::new(),
            r: Vec::new(),
            grid: NeighbourGrid::new(&[], 1.0),
            p32: Vec::new(),
        };
        let mut r_max = 0.0_f64;
        for (i, (q, &r)) in positions.iter().zip(radii).enumerate() {
            let (x, y, r) = (f64::from(q[0]), f64::from(q[1]), f64::from(r));
            if !(x.is_finite() && y.is_finite() && r.is_finite() && r > 0.0) {
                continue;
            }
            if x >= x0 - margin && x <= x1 + margin && y >= y0 - margin && y <= y1 + margin {
                near.index.push(i);
                near.p.push([x, y]);
                near.r.push(r);
                near.p32.push(*q);
                r_max = r_max.max(r);
            }
        }
        near.grid = NeighbourGrid::new(&near.p32, (2.0 * r_max + 0.5).max(0.5) as f32);
        near
    }

    /// The near discs whose centres lie within the grid's reach of `p`.
    pub(crate) fn around(&self, p: [f64; 2]) -> impl Iterator<Item = usize> + '_ {
        self.grid.near([p[0] as f32, p[1] as f32])
    }

    /// Surface gap between near discs `a` and `b`.
    pub(crate) fn gap(&self, a: usize, b: usize) -> f64 {
        let dx = self.p[a][0] - self.p[b][0];
        let dy = self.p[a][1] - self.p[b][1];
        (dx * dx + dy * dy).sqrt() - self.r[a] - self.r[b]
    }

    /// The near disc of state index `i`.
    pub(crate) fn local(&self, i: usize) -> Option<usize> {
        self.index.iter().position(|&j| j == i)
    }
}

/// A narrow throat: the narrowest point of its corridor, the direction across it, and the
/// near discs on either side (the second absent when it is the intruder).
type Throat = ([f64; 2], [f64; 2], usize, Option<usize>);

/// The grid of one state: which points are open to the probe, and what closes the others.
struct Field<'a> {
    near: &'a Near,
    tip: Tip,
    walls: Option<Walls>,
    probe: f64,
    open: GridMask,
}

impl<'a> Field<'a> {
    fn new(near: &'a Near, tip: Tip, walls: Option<Walls>, params: &FreeSpaceParams) -> Self {
        let half = 0.5 * tip.width;
        let h = params.grid;
        let x0 = -(half + params.reach);
        let y0 = tip.cap_centre()[1] - params.reach;
        let nx = ((2.0 * (half + params.reach)) / h).ceil() as usize;
        let ny = ((tip.tip_y + params.max_height - y0) / h).ceil() as usize;
        let mut open = GridMask::empty(x0, y0, h, nx, ny);
        let rp = params.probe_radius;
        for j in 0..ny {
            for i in 0..nx {
                let [x, y] = open.centre(i, j);
                let clear = tip.distance(x, y) >= rp
                    && walls.is_none_or(|w| x.abs() <= w.half_width - rp && y >= w.floor_y + rp);
                open.inside[j * nx + i] = clear;
            }
        }
        // Each disc closes the points within r + r_probe of its centre.
        for (&c, &r) in near.p.iter().zip(&near.r) {
            let reach = r + rp;
            let i0 = (((c[0] - reach - x0) / h).floor().max(0.0)) as usize;
            let i1 = (((c[0] + reach - x0) / h).ceil().max(0.0) as usize).min(nx);
            let j0 = (((c[1] - reach - y0) / h).floor().max(0.0)) as usize;
            let j1 = (((c[1] + reach - y0) / h).ceil().max(0.0) as usize).min(ny);
            for j in j0..j1 {
                let dy = y0 + (j as f64 + 0.5) * h - c[1];
                for i in i0..i1 {
                    let dx = x0 + (i as f64 + 0.5) * h - c[0];
                    if dx * dx + dy * dy < reach * reach {
                        open.inside[j * nx + i] = false;
                    }
                }
            }
        }
        let mut field = Field {
            near,
            tip,
            walls,
            probe: rp,
            open,
        };
        field.open_throats();
        field
    }

    /// Opens the grid cells that the centre line of a narrow throat crosses. Between two
    /// bodies whose surfaces are `2 r_probe + c` apart the probe's centre passes through a
    /// corridor `c` wide at its narrowest, which grid points `h` apart can miss when `c` is
    /// under about `h`: the cells along the corridor's centre line, for `4 h` either side of
    /// the narrowest point (where it is still narrower than a cell), are opened when no
    /// third body closes them. Throats between two discs and between a disc and the
    /// intruder.
    fn open_throats(&mut self) {
        let near = self.near;
        let (rp, h) = (self.probe, self.open.h);
        let mut throats: Vec<Throat> = Vec::new();
        for i in 0..near.p.len() {
            for j in near.around(near.p[i]).filter(|&j| j > i) {
                let gap = near.gap(i, j);
                if gap > 2.0 * rp && gap < 2.0 * rp + 2.0 * h {
                    let d = [near.p[j][0] - near.p[i][0], near.p[j][1] - near.p[i][1]];
                    let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
                    let e = [d[0] / len, d[1] / len];
                    let at = near.r[i] + 0.5 * gap;
                    throats.push((
                        [near.p[i][0] + at * e[0], near.p[i][1] + at * e[1]],
                        e,
                        i,
                        Some(j),
                    ));
                }
            }
            let gap = self.tip.gap(near.p[i], near.r[i]);
            if gap > 2.0 * rp && gap < 2.0 * rp + 2.0 * h {
                let (x, y) = (near.p[i][0], near.p[i][1]);
                let cap = self.tip.cap_centre();
                // The direction from the disc to the nearest point of the intruder.
                let e = if y >= cap[1] {
                    let d = [cap[0] - x, cap[1] - y];
                    let len = (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-12);
                    [d[0] / len, d[1] / len]
                } else {
                    [-x.signum(), 0.0]
                };
                let at = near.r[i] + 0.5 * gap;
                throats.push(([x + at * e[0], y + at * e[1]], e, i, None));
            }
        }
        let g = &self.open;
        let mut opened = Vec::new();
        for (t, e, i, j) in throats {
            let u = [-e[1], e[0]];
            let steps = 32;
            for s in -steps..=steps {
                let s = 4.0 * h * s as f64 / steps as f64;
                let q = [t[0] + s * u[0], t[1] + s * u[1]];
                let (ci, cj) = (((q[0] - g.x0) / h).floor(), ((q[1] - g.y0) / h).floor());
                if ci < 0.0 || cj < 0.0 || ci >= g.nx as f64 || cj >= g.ny as f64 {
                    continue;
                }
                let (ci, cj) = (ci as usize, cj as usize);
                let c = g.centre(ci, cj);
                let clear = self.tip.distance(c[0], c[1]) >= rp
                    && self
                        .walls
                        .is_none_or(|w| c[0].abs() <= w.half_width - rp && c[1] >= w.floor_y + rp)
                    && near.around(c).all(|k| {
                        k == i
                            || Some(k) == j
                            || (c[0] - near.p[k][0]).powi(2) + (c[1] - near.p[k][1]).powi(2)
                                >= (near.r[k] + rp).powi(2)
                    });
                if clear {
                    opened.push(cj * g.nx + ci);
                }
            }
        }
        for at in opened {
            self.open.inside[at] = true;
        }
    }

    /// What closes grid point `(i, j)` to the probe (the body it overlaps most), or the
    /// window when it lies outside the grid.
    fn owner(&self, i: i64, j: i64) -> Body {
        let g = &self.open;
        if i < 0 || j < 0 || i as usize >= g.nx || j as usize >= g.ny {
            return Body::Window;
        }
        let p = g.centre(i as usize, j as usize);
        let mut best = (self.tip.distance(p[0], p[1]) - self.probe, Body::Intruder);
        if let Some(w) = self.walls {
            let d = (w.half_width - p[0].abs()).min(p[1] - w.floor_y) - self.probe;
            if d < best.0 {
                best = (d, Body::Wall);
            }
        }
        for k in self.near.around(p) {
            let dx = p[0] - self.near.p[k][0];
            let dy = p[1] - self.near.p[k][1];
            let d = (dx * dx + dy * dy).sqrt() - self.near.r[k] - self.probe;
            if d < best.0 {
                best = (d, Body::Disc(self.near.index[k]));
            }
        }
        best.1
    }
}

/// The free space above the tip of one state (see the module documentation), or why there
/// is none. `positions` and `radii` are per disc; `walls` the cell's, when known.
pub fn free_space(
    positions: &[[f32; 2]],
    radii: &[f32],
    tip: Tip,
    walls: Option<Walls>,
    params: &FreeSpaceParams,
) -> Result<FreeSpace, NoFreeSpace> {
    let valid = !positions.is_empty()
        && positions.len() == radii.len()
        && tip.width.is_finite()
        && tip.width > 0.0
        && tip.width < 1e3
        && tip.tip_y.is_finite()
        && tip.tip_y.abs() < 1e6
        && params.probe_radius.is_finite()
        && params.probe_radius > 0.0
        && params.min_area.is_finite()
        && params.min_area >= 0.0
        && params.grid.is_finite()
        && params.grid >= 1e-3
        && params.reach.is_finite()
        && params.reach > 0.0
        && params.max_height.is_finite()
        && params.max_height > 0.0
        // A bound on the grid's size: a finer grid than this over a wider window is not
        // what the measurement needs.
        && (tip.width + 2.0 * params.reach) * (params.max_height + tip.width + params.reach)
            / (params.grid * params.grid)
            < 5e7;
    if !valid {
        return Err(NoFreeSpace::InvalidInput);
    }
    let half = 0.5 * tip.width;
    let window = [
        -(half + params.reach),
        half + params.reach,
        tip.cap_centre()[1] - params.reach,
        tip.tip_y + params.max_height,
    ];
    let near = Near::new(positions, radii, window, 2.0);
    free_space_near(&near, tip, walls, params)
}

/// [`free_space`] over discs already gathered near the tip.
pub(crate) fn free_space_near(
    near: &Near,
    tip: Tip,
    walls: Option<Walls>,
    params: &FreeSpaceParams,
) -> Result<FreeSpace, NoFreeSpace> {
    let field = Field::new(near, tip, walls, params);
    let g = &field.open;
    let (nx, ny, h) = (g.nx, g.ny, g.h);
    let rp = params.probe_radius;
    // Seeds: the probe sitting on the cap.
    let mut label = vec![0u32; nx * ny];
    let mut components: Vec<Vec<usize>> = Vec::new();
    let cap_y = tip.cap_centre()[1];
    for j in 0..ny {
        for i in 0..nx {
            let at = j * nx + i;
            if !g.inside[at] || label[at] != 0 {
                continue;
            }
            let [x, y] = g.centre(i, j);
            let d = tip.distance(x, y);
            if y < cap_y || d < rp || d > rp + 1.5 * h || x.abs() > (y - cap_y) {
                continue;
            }
            components.push(flood(g, &mut label, at, components.len() as u32 + 1));
        }
    }
    let stencil = disc_stencil(rp, h);
    let touches_edge = |cells: &[usize]| {
        cells.iter().any(|&at| {
            let (i, j) = (at % nx, at / nx);
            i == 0 || j == 0 || i == nx - 1 || j == ny - 1
        })
    };
    let best = components
        .iter()
        .map(|c| {
            let covered = cover(g, c, &stencil);
            let area = covered.area();
            (c, covered, area, !touches_edge(c))
        })
        .filter(|c| c.2 >= params.min_area)
        .max_by(|a, b| {
            (a.3, a.2)
                .partial_cmp(&(b.3, b.2))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
    let Some((cells, covered, area, held_open)) = best else {
        return Err(NoFreeSpace::Closed);
    };
    if area < params.min_area {
        return Err(NoFreeSpace::Closed);
    }
    let mut region = GridMask::empty(g.x0, g.y0, h, nx, ny);
    for &at in cells {
        region.inside[at] = true;
    }
    let (mut x_lo, mut x_hi, mut y_hi) = (f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for p in covered.points() {
        x_lo = x_lo.min(p[0]);
        x_hi = x_hi.max(p[0]);
        y_hi = y_hi.max(p[1]);
    }
    let (boundary, top) = trace(&field, &region);
    Ok(FreeSpace {
        held_open,
        area,
        height: y_hi + 0.5 * h - tip.tip_y,
        span: x_hi - x_lo + h,
        boundary,
        top,
        region,
        covered,
    })
}

/// The outer boundary of `region`, counter-clockwise, as the owners of its edges (each
/// stretch once), and the owner of the edge over its highest point.
fn trace(field: &Field, region: &GridMask) -> (Vec<Body>, Body) {
    let (nx, ny) = (region.nx as i64, region.ny as i64);
    let inside = |i: i64, j: i64| region.get(i, j);
    // The lowest point of the leftmost column: its left edge lies on the outer boundary.
    let Some(start) = (0..nx)
        .flat_map(|i| (0..ny).map(move |j| (i, j)))
        .find(|&(i, j)| inside(i, j))
    else {
        return (Vec::new(), Body::Window);
    };
    // Directions: 0 = +x, 1 = +y, 2 = -x, 3 = -y. A boundary edge runs along a region
    // point's side with the region on its left; the vertex (i, j) is the lower left corner
    // of point (i, j). The left edge of `start` runs down from (i, j + 1) to (i, j).
    const STEP: [(i64, i64); 4] = [(1, 0), (0, 1), (-1, 0), (0, -1)];
    // The region point on the left of an edge leaving vertex v in direction d, and the
    // point on its right.
    let left_of = |v: (i64, i64), d: usize| match d {
        0 => (v.0, v.1),
        1 => (v.0 - 1, v.1),
        2 => (v.0 - 1, v.1 - 1),
        _ => (v.0, v.1 - 1),
    };
    let right_of = |v: (i64, i64), d: usize| match d {
        0 => (v.0, v.1 - 1),
        1 => (v.0, v.1),
        2 => (v.0 - 1, v.1),
        _ => (v.0 - 1, v.1 - 1),
    };
    let is_edge = |v: (i64, i64), d: usize| {
        let l = left_of(v, d);
        let r = right_of(v, d);
        inside(l.0, l.1) && !inside(r.0, r.1)
    };
    let v0 = (start.0, start.1 + 1);
    let d0 = 3usize;
    let (mut v, mut d) = (v0, d0);
    let mut owners: Vec<Body> = Vec::new();
    let mut top = (i64::MIN, Body::Window);
    let limit = 4 * (nx * ny) as usize + 8;
    for _ in 0..limit {
        let out = right_of(v, d);
        let body = field.owner(out.0, out.1);
        if d == 2 && out.1 > top.0 {
            // A top edge, run in -x: the point above closes the region there.
            top = (out.1, body);
        }
        if owners.last() != Some(&body) {
            owners.push(body);
        }
        v = (v.0 + STEP[d].0, v.1 + STEP[d].1);
        // At each vertex turn left if possible (it keeps diagonal points apart, as the
        // 4-neighbour region is), else go straight, else right.
        let next = [(d + 1) % 4, d, (d + 3) % 4]
            .into_iter()
            .find(|&n| is_edge(v, n));
        match next {
            Some(n) => d = n,
            None => break,
        }
        if v == v0 && d == d0 {
            break;
        }
    }
    if owners.len() > 1 && owners.first() == owners.last() {
        owners.pop();
    }
    (owners, top.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(discs: &[(f64, f64, f64)]) -> (Vec<[f32; 2]>, Vec<f32>) {
        (
            discs.iter().map(|d| [d.0 as f32, d.1 as f32]).collect(),
            discs.iter().map(|d| d.2 as f32).collect(),
        )
    }

    #[test]
    fn an_empty_box_of_walls_is_measured_exactly() {
        // No disc, a D = 2 cap at the floor of a cell 3 wide: the free space is the cell's
        // width times the window's height, minus the intruder, walls and floor as the
        // probe feels them; with the probe's cover the bodies' own outlines are exact.
        let params = FreeSpaceParams {
            reach: 4.0,
            max_height: 3.0,
            ..FreeSpaceParams::default()
        };
        let tip = Tip {
            width: 2.0,
            tip_y: 0.0,
        };
        let walls = Walls {
            half_width: 1.5,
            floor_y: -1.0,
        };
        let far = state(&[(50.0, 50.0, 0.5)]);
        let fs = free_space(&far.0, &far.1, tip, Some(walls), &params).unwrap();
        // Between the walls, above the floor at -1 and below the window's top at 3:
        // 3 x 4, less the bar (2 wide, from -1 to the cap's centre at -1: nothing) and
        // the half-disc of radius 1 (pi/2). The window's top cuts the space: open.
        let exact = 3.0 * 4.0 - std::f64::consts::FRAC_PI_2;
        assert!(!fs.held_open);
        // The probe's cover misses the corners of the walls with the floor
        // ((1 - pi/4) r^2 each), well under the tolerance.
        assert!(
            (fs.area - exact).abs() < 0.02 * exact,
            "{} {exact}",
            fs.area
        );
        assert!(fs.boundary.contains(&Body::Window));
        assert!(fs.boundary.contains(&Body::Wall));
        assert!(fs.boundary.contains(&Body::Intruder));
    }

    #[test]
    fn invalid_input_is_refused() {
        let tip = Tip {
            width: 2.5,
            tip_y: 0.0,
        };
        let p = FreeSpaceParams::default();
        assert_eq!(
            free_space(&[], &[], tip, None, &p),
            Err(NoFreeSpace::InvalidInput)
        );
        let bad = Tip {
            width: f64::NAN,
            tip_y: 0.0,
        };
        assert_eq!(
            free_space(&[[0.0, 1.0]], &[0.5], bad, None, &p),
            Err(NoFreeSpace::InvalidInput)
        );
        let fine = FreeSpaceParams { grid: 1e-4, ..p };
        assert_eq!(
            free_space(&[[0.0, 1.0]], &[0.5], tip, None, &fine),
            Err(NoFreeSpace::InvalidInput)
        );
    }
}
