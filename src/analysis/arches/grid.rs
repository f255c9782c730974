//! The square grid of probe positions over a window around the tip, on which the free
//! space is found ([`super::free_space`]): a set of its points, the points connected to
//! one, and the points a probe disc covers from a set.

/// A set of points of a square grid over a window.
#[derive(Debug, Clone, PartialEq)]
pub struct GridMask {
    /// Left edge of the window, `d_g`.
    pub x0: f64,
    /// Bottom edge of the window, `d_g`.
    pub y0: f64,
    /// Grid spacing, `d_g`.
    pub h: f64,
    /// Points across.
    pub nx: usize,
    /// Points up.
    pub ny: usize,
    /// Whether each point (row-major from the bottom left) is in the set.
    pub inside: Vec<bool>,
}

impl GridMask {
    pub(super) fn empty(x0: f64, y0: f64, h: f64, nx: usize, ny: usize) -> Self {
        Self {
            x0,
            y0,
            h,
            nx,
            ny,
            inside: vec![false; nx * ny],
        }
    }

    /// The centre of point `(i, j)`, `d_g`.
    pub fn centre(&self, i: usize, j: usize) -> [f64; 2] {
        [
            self.x0 + (i as f64 + 0.5) * self.h,
            self.y0 + (j as f64 + 0.5) * self.h,
        ]
    }

    /// Whether point `(i, j)` is in the set (false outside the grid).
    pub fn get(&self, i: i64, j: i64) -> bool {
        i >= 0
            && j >= 0
            && (i as usize) < self.nx
            && (j as usize) < self.ny
            && self.inside[j as usize * self.nx + i as usize]
    }

    /// Whether the point of the plane `p` lies in a grid cell of the set.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        let i = ((p[0] - self.x0) / self.h).floor();
        let j = ((p[1] - self.y0) / self.h).floor();
        i.is_finite() && j.is_finite() && self.get(i as i64, j as i64)
    }

    /// Points in the set.
    pub fn count(&self) -> usize {
        self.inside.iter().filter(|&&b| b).count()
    }

    /// Area of the set's cells, `d_g^2`.
    pub fn area(&self) -> f64 {
        self.count() as f64 * self.h * self.h
    }

    /// The centres of the set's points.
    pub fn points(&self) -> impl Iterator<Item = [f64; 2]> + '_ {
        (0..self.ny).flat_map(move |j| {
            (0..self.nx)
                .filter(move |&i| self.inside[j * self.nx + i])
                .map(move |i| self.centre(i, j))
        })
    }
}

/// The open points connected to `start` (4-neighbour steps), labelled `id`.
pub(super) fn flood(g: &GridMask, label: &mut [u32], start: usize, id: u32) -> Vec<usize> {
    let (nx, ny) = (g.nx, g.ny);
    let mut cells = vec![start];
    label[start] = id;
    let mut next = 0;
    while next < cells.len() {
        let at = cells[next];
        next += 1;
        let (i, j) = (at % nx, at / nx);
        let mut visit = |n: usize| {
            if g.inside[n] && label[n] == 0 {
                label[n] = id;
                cells.push(n);
            }
        };
        if i > 0 {
            visit(at - 1);
        }
        if i + 1 < nx {
            visit(at + 1);
        }
        if j > 0 {
            visit(at - nx);
        }
        if j + 1 < ny {
            visit(at + nx);
        }
    }
    cells
}

/// Grid offsets within `r` of a point.
pub(super) fn disc_stencil(r: f64, h: f64) -> Vec<(i64, i64)> {
    let n = (r / h).ceil() as i64;
    let mut s = Vec::new();
    for dj in -n..=n {
        for di in -n..=n {
            let (x, y) = (di as f64 * h, dj as f64 * h);
            if x * x + y * y <= r * r {
                s.push((di, dj));
            }
        }
    }
    s
}

/// The points covered by the probe from the region's points `cells`: the region dilated by
/// the stencil (only its edge points can reach beyond it).
pub(super) fn cover(g: &GridMask, cells: &[usize], stencil: &[(i64, i64)]) -> GridMask {
    let (nx, ny) = (g.nx, g.ny);
    let mut mask = GridMask::empty(g.x0, g.y0, g.h, nx, ny);
    let mut region = vec![false; nx * ny];
    for &at in cells {
        region[at] = true;
        mask.inside[at] = true;
    }
    let inside = |i: i64, j: i64| {
        i >= 0
            && j >= 0
            && (i as usize) < nx
            && (j as usize) < ny
            && region[j as usize * nx + i as usize]
    };
    for &at in cells {
        let (i, j) = ((at % nx) as i64, (at / nx) as i64);
        if inside(i - 1, j) && inside(i + 1, j) && inside(i, j - 1) && inside(i, j + 1) {
            continue;
        }
        for &(di, dj) in stencil {
            let (a, b) = (i + di, j + dj);
            if a >= 0 && b >= 0 && (a as usize) < nx && (b as usize) < ny {
                mask.inside[b as usize * nx + a as usize] = true;
            }
        }
    }
    mask
}
