//! The one neighbour grid: a uniform grid of cells over disc centres, so that the discs
//! near a point are found in O(1). Used for the contacts of a state (overlaps, the
//! packing's checks) and for the arch rule.

/// A uniform grid of cells over the disc centres, for finding neighbours in O(1) per disc.
pub struct NeighbourGrid {
    cell: f32,
    x0: f32,
    y0: f32,
    nx: usize,
    ny: usize,
    /// Start of each cell's slice in `items` (length nx*ny + 1).
    starts: Vec<u32>,
    items: Vec<u32>,
}

impl NeighbourGrid {
    /// Builds the grid; `reach` is the largest centre distance that will be queried.
    pub fn new(positions: &[[f32; 2]], reach: f32) -> NeighbourGrid {
        let cell = reach.max(1e-3);
        let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
        for p in positions
            .iter()
            .filter(|p| p[0].is_finite() && p[1].is_finite())
        {
            x0 = x0.min(p[0]);
            y0 = y0.min(p[1]);
            x1 = x1.max(p[0]);
            y1 = y1.max(p[1]);
        }
        if x0 > x1 {
            (x0, y0, x1, y1) = (0.0, 0.0, 0.0, 0.0);
        }
        // Far-flung discs (an escaped grain) must not blow the grid up: cap its size.
        let nx = (((x1 - x0) / cell) as usize + 1).min(4096);
        let ny = (((y1 - y0) / cell) as usize + 1).min(4096);
        let mut grid = NeighbourGrid {
            cell,
            x0,
            y0,
            nx,
            ny,
            starts: vec![0; nx * ny + 1],
            items: vec![0; positions.len()],
        };
        let keys: Vec<Option<usize>> = positions.iter().map(|p| grid.key(*p)).collect();
        for k in keys.iter().flatten() {
            grid.starts[k + 1] += 1;
        }
        for i in 0..nx * ny {
            grid.starts[i + 1] += grid.starts[i];
        }
        let mut fill = grid.starts.clone();
        for (i, k) in keys.iter().enumerate() {
            if let Some(k) = k {
                grid.items[fill[*k] as usize] = i as u32;
                fill[*k] += 1;
            }
        }
        grid.items.truncate(grid.starts[nx * ny] as usize);
        grid
    }

    fn coords(&self, p: [f32; 2]) -> Option<(usize, usize)> {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return None;
        }
        let cx = ((p[0] - self.x0) / self.cell).floor();
        let cy = ((p[1] - self.y0) / self.cell).floor();
        Some((
            cx.clamp(0.0, (self.nx - 1) as f32) as usize,
            cy.clamp(0.0, (self.ny - 1) as f32) as usize,
        ))
    }

    fn key(&self, p: [f32; 2]) -> Option<usize> {
        self.coords(p).map(|(x, y)| y * self.nx + x)
    }

    /// The indexed discs in the 3x3 block of cells around `p` (nothing for a non-finite
    /// `p`): with a cell at least as large as the largest queried distance, every disc
    /// within it is among them.
    pub fn near(&self, p: [f32; 2]) -> impl Iterator<Item = usize> + '_ {
        let blocks = self.coords(p).map(|(cx, cy)| {
            (cy.saturating_sub(1)..=(cy + 1).min(self.ny - 1)).map(move |y| {
                let row = y * self.nx;
                let (a, b) = (row + cx.saturating_sub(1), row + (cx + 1).min(self.nx - 1));
                self.starts[a] as usize..self.starts[b + 1] as usize
            })
        });
        blocks
            .into_iter()
            .flatten()
            .flat_map(move |range| self.items[range].iter().map(|&j| j as usize))
    }

    /// Calls `f(j)` for every indexed disc in the 3x3 block of cells around `p`.
    pub fn for_each_near(&self, p: [f32; 2], mut f: impl FnMut(usize)) {
        let Some((cx, cy)) = self.coords(p) else {
            return;
        };
        for y in cy.saturating_sub(1)..=(cy + 1).min(self.ny - 1) {
            let row = y * self.nx;
            let (a, b) = (row + cx.saturating_sub(1), row + (cx + 1).min(self.nx - 1));
            for &j in &self.items[self.starts[a] as usize..self.starts[b + 1] as usize] {
                f(j as usize);
            }
        }
    }
}
