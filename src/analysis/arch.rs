//! Arches above a narrow intruder.
//!
//! When a narrow intruder is withdrawn, the discs above its tip may stop following it: a
//! chain of discs in mutual contact spans the intruder's column, carries the weight of the
//! packing above it to the discs beside the column, and leaves a gap between itself and
//! the tip. This module finds such an arch in one rest state, from the disc positions
//! alone (contacts are inferred from geometry, not read from the engine).
//!
//! # Geometry
//!
//! The intruder of width `D` is a bar `|x| <= D/2` capped by a half-disc of radius `D/2`
//! whose centre is at `(0, y_tip - D/2)`; `y_tip` is the top of the cap. The *column* is
//! the vertical strip `|x| < D/2` above the cap. Two discs are *in contact* when their
//! surface gap `|p_i - p_j| - r_i - r_j` is at most `contact_tolerance`; a disc touches
//! the cap when its surface gap to the cap (the half-circle) is at most the same
//! tolerance.
//!
//! # Detection rule
//!
//! 1. **Discs resting on the tip (the tip pile).** A disc whose centre lies in the column
//!    and that touches the cap rests on the tip; so does, recursively, a disc with its
//!    centre in the column that touches a resting disc and lies higher than it. These
//!    discs are carried by the intruder: they are never part of an arch, and the rays of
//!    step 2 pass through them. (After a collapse, a few discs often lie on the tip under
//!    a new, higher arch; this step lets that arch be seen.)
//! 2. **Ceiling.** Vertical rays are cast upward from points of the cap, every
//!    [`RAY_SPACING`] `d_g` across `-D/2 + tol < x < D/2 - tol` (at least 16 rays; the
//!    margin keeps discs leaning on the intruder's sides out of the ceiling), against the discs
//!    swollen by half the contact tolerance (so that no ray slips through the slit
//!    between two discs in contact). Each ray meets a first disc that is not resting on
//!    the tip, no higher than `y_tip + max_height`. If
//!    any ray meets none, the column is open ([`NoArch::OpenColumn`]), or, when the ray
//!    crossed discs resting on the tip, the packing above is carried by the tip
//!    ([`NoArch::RestsOnTip`]). The distinct discs met, in the order of the rays from left
//!    to right, form the ceiling of the gap above the tip.
//! 3. **Chain.** Consecutive ceiling discs must be in contact; otherwise the ceiling is
//!    not one load-bearing chain ([`NoArch::BrokenChain`]).
//! 4. **Gap below.** No ceiling disc whose centre lies in the column may touch the cap or
//!    a disc resting on the tip ([`NoArch::RestsOnTip`]): the chain must hold the packing
//!    over a gap. Ceiling discs whose centres lie outside the column (the ends, beside the
//!    intruder) may touch anything: they stand on the packing beside the intruder.
//! 5. **Bases.** While an end disc of the chain has its centre inside the column, the
//!    chain is extended outward by the disc that supports that end: among the discs in
//!    contact with it, further out (smaller `x` on the left, larger on the right) and
//!    lower, the one that continues the chain most straightly (largest cosine between the
//!    new link and the last link; a one-disc chain uses the outward 45° downward
//!    direction). An end inside the column without such a support is not an arch
//!    ([`NoArch::UnsupportedEnd`]). The two final end discs are the *base discs*.
//!
//! The arch's size is its number of discs (bases included); its base separation is the
//! horizontal distance between the centres of the two base discs. Each state is analysed
//! independently. Neighbours are found with a uniform cell grid (cell `2 r_max + tol`,
//! about 1.3 `d_g`) over the discs near the column only, so a 5500-disc state costs well
//! under a millisecond.

/// Spacing, in `d_g`, of the vertical rays that find the ceiling of the gap above the tip.
/// Much finer than a disc, so that no ceiling disc is missed between two rays.
pub const RAY_SPACING: f64 = 0.02;

/// Upper bound on the number of discs appended at each end in step 5 of the rule; an arch
/// end never needs more than a few, this only guards against pathological input.
const MAX_BASE_STEPS: usize = 64;

/// Settings of the arch detection, in units of the small disc diameter `d_g`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArchParams {
    /// Largest surface gap between two discs (or a disc and the intruder's cap) that still
    /// counts as a contact; discs at rest never touch exactly in floating point.
    pub contact_tolerance: f64,
    /// How far above the tip the ceiling of the gap is looked for; a column empty up to
    /// this height is open (no arch).
    pub max_height: f64,
}

impl Default for ArchParams {
    /// `contact_tolerance` = 0.05 `d_g`, `max_height` = 15 `d_g`.
    fn default() -> Self {
        Self {
            contact_tolerance: 0.05,
            max_height: 15.0,
        }
    }
}

/// An arch found in one rest state.
#[derive(Debug, Clone, PartialEq)]
pub struct Arch {
    /// Number of discs in the arch, base discs included (`members.len()`).
    pub size: usize,
    /// Indices of the member discs (into the state's position slice), ordered along the
    /// chain from the left base disc to the right base disc.
    pub members: Vec<usize>,
    /// Horizontal distance between the centres of the two base discs, in `d_g`.
    pub base_separation: f64,
}

/// Why no arch was found in a state (the step of the rule that failed; see the module
/// documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoArch {
    /// Empty state, mismatched slice lengths, or a non-finite or non-positive width or
    /// setting.
    InvalidInput,
    /// A ray from the cap meets no disc up to `max_height` (step 2).
    OpenColumn,
    /// The packing above the tip is carried by the tip, through discs resting on it
    /// (steps 2 and 4).
    RestsOnTip,
    /// Two consecutive discs of the ceiling are not in contact (step 3).
    BrokenChain,
    /// An end disc of the chain lies inside the column and no disc supports it from
    /// further out and below (step 5).
    UnsupportedEnd,
}

/// The arch above the intruder's tip in one rest state, or `None` when the state has none
/// (see the module documentation for the rule). `positions` and `radii` are per disc;
/// `width` is the intruder width `D` and `tip_y` the height of the top of its cap, both
/// in `d_g`. Invalid input (empty, mismatched lengths, non-finite width) gives `None`.
pub fn detect_arch(
    positions: &[[f32; 2]],
    radii: &[f32],
    width: f64,
    tip_y: f64,
    params: &ArchParams,
) -> Option<Arch> {
    classify_arch(positions, radii, width, tip_y, params).ok()
}

/// Like [`detect_arch`], but says which step of the rule rejected the state when there is
/// no arch; useful to understand a run's statistics.
pub fn classify_arch(
    positions: &[[f32; 2]],
    radii: &[f32],
    width: f64,
    tip_y: f64,
    params: &ArchParams,
) -> Result<Arch, NoArch> {
    let tol = params.contact_tolerance;
    let valid = !positions.is_empty()
        && positions.len() == radii.len()
        && width.is_finite()
        && width > 0.0
        && tip_y.is_finite()
        && tol.is_finite()
        && tol >= 0.0
        && params.max_height.is_finite()
        && params.max_height > 0.0;
    if !valid {
        return Err(NoArch::InvalidInput);
    }
    let half = 0.5 * width;
    let cap = [0.0, tip_y - half];
    let y_top = tip_y + params.max_height;

    let usable = |i: usize| {
        let [x, y] = positions[i];
        let r = radii[i];
        x.is_finite() && y.is_finite() && r.is_finite() && r > 0.0
    };
    let r_max = (0..positions.len())
        .filter(|&i| usable(i))
        .map(|i| radii[i] as f64)
        .fold(0.0_f64, f64::max);
    if r_max <= 0.0 {
        return Err(NoArch::OpenColumn);
    }

    // Only discs near the column can be arch members or their contact neighbours.
    let x_reach = half + 4.0 * r_max + tol;
    let y_lo = cap[1] - 4.0 * r_max - tol;
    let y_hi = y_top + 3.0 * r_max + tol;
    let mut local = Local::default();
    for i in 0..positions.len() {
        if !usable(i) {
            continue;
        }
        let x = positions[i][0] as f64;
        let y = positions[i][1] as f64;
        if x.abs() <= x_reach && y >= y_lo && y <= y_hi {
            local.index.push(i);
            local.p.push([x, y]);
            local.r.push(radii[i] as f64);
        }
    }
    if local.index.is_empty() {
        return Err(NoArch::OpenColumn);
    }
    let n = local.index.len();
    let grid = Grid::new(&local.p, 2.0 * r_max + tol);
    let in_column = |k: usize| local.p[k][0].abs() < half;
    let contact = |a: usize, b: usize| local.gap(a, b) <= tol;
    let cap_gap = |k: usize| {
        let [x, y] = local.p[k];
        let d = if y >= cap[1] {
            (x * x + (y - cap[1]).powi(2)).sqrt() - half
        } else {
            // Below the cap's centre the nearest point of the half-circle is an end.
            ((x.abs() - half).powi(2) + (y - cap[1]).powi(2)).sqrt()
        };
        d - local.r[k]
    };

    // Step 1: discs resting on the tip.
    let mut pile = vec![false; n];
    let mut queue: Vec<usize> = (0..n)
        .filter(|&k| in_column(k) && cap_gap(k) <= tol)
        .collect();
    for &k in &queue {
        pile[k] = true;
    }
    while let Some(k) = queue.pop() {
        for j in grid.neighbours(&local.p[k]) {
            if !pile[j] && in_column(j) && local.p[j][1] > local.p[k][1] && contact(k, j) {
                pile[j] = true;
                queue.push(j);
            }
        }
    }

    // Step 2: the ceiling met by vertical rays from the cap.
    let candidates: Vec<usize> = (0..n)
        .filter(|&k| local.p[k][0].abs() < half + local.r[k] + 0.5 * tol)
        .collect();
    let n_rays = ((width / RAY_SPACING).ceil() as usize).clamp(16, 4096);
    let mut ceiling: Vec<usize> = Vec::new();
    let mut seen = vec![false; n];
    // Rays stop a tolerance short of the column's edges: discs leaning on the intruder's
    // sides reach |x| = D/2 (swollen, D/2 - tol/2), and as the tip passes below them the
    // edge rays would meet them instead of the arch above.
    let inner = (half - tol).max(0.5 * half);
    for ray in 0..n_rays {
        let x = -inner + (ray as f64 + 0.5) * 2.0 * inner / n_rays as f64;
        let y_start = cap[1] + (half * half - x * x).max(0.0).sqrt();
        let mut first: Option<(f64, usize)> = None;
        let mut crossed_pile = false;
        for &k in &candidates {
            let dx = x - local.p[k][0];
            // Discs swollen by half the tolerance: no ray slips through a contact.
            let r = local.r[k] + 0.5 * tol;
            if dx.abs() >= r {
                continue;
            }
            let h = (r * r - dx * dx).sqrt();
            let (lower, upper) = (local.p[k][1] - h, local.p[k][1] + h);
            if upper <= y_start {
                continue;
            }
            let hit = lower.max(y_start);
            if hit > y_top {
                continue;
            }
            if pile[k] {
                crossed_pile = true;
                continue;
            }
            if first.is_none_or(|(best, _)| hit < best) {
                first = Some((hit, k));
            }
        }
        match first {
            Some((_, k)) => {
                if !seen[k] {
                    seen[k] = true;
                    ceiling.push(k);
                }
            }
            None if crossed_pile => return Err(NoArch::RestsOnTip),
            None => return Err(NoArch::OpenColumn),
        }
    }

    // Step 3: the ceiling must be one chain of contacts.
    if ceiling.windows(2).any(|w| !contact(w[0], w[1])) {
        return Err(NoArch::BrokenChain);
    }

    // Step 4: a gap below the chain's discs inside the column.
    for &k in &ceiling {
        if !in_column(k) {
            continue;
        }
        if cap_gap(k) <= tol
            || grid
                .neighbours(&local.p[k])
                .any(|j| pile[j] && contact(k, j))
        {
            return Err(NoArch::RestsOnTip);
        }
    }

    // Step 5: extend both ends to their base discs.
    let mut member = seen;
    let mut chain = ceiling;
    for side in [-1.0_f64, 1.0] {
        for _ in 0..MAX_BASE_STEPS {
            let (end, prev) = if side < 0.0 {
                (chain[0], chain.get(1).copied())
            } else {
                (
                    chain[chain.len() - 1],
                    chain.len().checked_sub(2).map(|i| chain[i]),
                )
            };
            if !in_column(end) {
                break;
            }
            let pe = local.p[end];
            let direction = match prev {
                Some(q) => unit([pe[0] - local.p[q][0], pe[1] - local.p[q][1]]),
                None => unit([side, -1.0]),
            };
            let support = grid
                .neighbours(&pe)
                .filter(|&j| {
                    !member[j]
                        && (local.p[j][0] - pe[0]) * side > 0.0
                        && local.p[j][1] < pe[1]
                        && contact(end, j)
                })
                .map(|j| {
                    let link = unit([local.p[j][0] - pe[0], local.p[j][1] - pe[1]]);
                    (link[0] * direction[0] + link[1] * direction[1], j)
                })
                .max_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)));
            let Some((_, j)) = support else {
                return Err(NoArch::UnsupportedEnd);
            };
            member[j] = true;
            if side < 0.0 {
                chain.insert(0, j);
            } else {
                chain.push(j);
            }
        }
        let end = if side < 0.0 {
            chain[0]
        } else {
            chain[chain.len() - 1]
        };
        if in_column(end) {
            return Err(NoArch::UnsupportedEnd);
        }
    }

    let left = local.p[chain[0]][0];
    let right = local.p[chain[chain.len() - 1]][0];
    Ok(Arch {
        size: chain.len(),
        members: chain.iter().map(|&k| local.index[k]).collect(),
        base_separation: (right - left).abs(),
    })
}

/// The arch (or `None`) of every state of a run, with the tip height of each state
/// (`tip_heights[k]` for `states[k]`). The result has one entry per state that has a tip
/// height (the shorter of the two lengths).
pub fn arch_series(
    states: &[Vec<[f32; 2]>],
    radii: &[f32],
    width: f64,
    tip_heights: &[f64],
    params: &ArchParams,
) -> Vec<Option<Arch>> {
    states
        .iter()
        .zip(tip_heights)
        .map(|(state, &tip_y)| detect_arch(state, radii, width, tip_y, params))
        .collect()
}

/// How many large avalanches coincide with an arch collapse, from arch sizes only.
///
/// `arch_sizes[k]` is the arch size of state `k` (0 when none); `avalanche_sizes[i]` is
/// `N_A` of the transition from state `i` to state `i + 1` (step `k = i + 1`), so it has
/// one entry fewer than `arch_sizes` (extra entries are ignored). An avalanche is large
/// when `N_A > large`. A large avalanche at step `k` *coincides with a collapse* when state
/// `k - 1` had an arch and state `k` has none or an arch of another size. Returns
/// `(number of large avalanches, number of them coinciding with a collapse)`; `(0, 0)` for
/// empty input. Use [`collapse_coincidence_arches`] when the member sets are at hand: a
/// new arch of the same size is then also seen as a collapse.
pub fn collapse_coincidence(
    arch_sizes: &[usize],
    avalanche_sizes: &[u32],
    large: u32,
) -> (usize, usize) {
    count_coincidences(arch_sizes.len(), avalanche_sizes, large, |k| {
        arch_sizes[k - 1] > 0 && arch_sizes[k] != arch_sizes[k - 1]
    })
}

/// As [`collapse_coincidence`], with the arches themselves: a large avalanche at step `k`
/// coincides with a collapse when state `k - 1` had an arch and state `k` has none or an
/// arch with a different member set.
pub fn collapse_coincidence_arches(
    arches: &[Option<Arch>],
    avalanche_sizes: &[u32],
    large: u32,
) -> (usize, usize) {
    count_coincidences(arches.len(), avalanche_sizes, large, |k| {
        match (&arches[k - 1], &arches[k]) {
            (Some(before), Some(after)) => {
                let mut a = before.members.clone();
                let mut b = after.members.clone();
                a.sort_unstable();
                b.sort_unstable();
                a != b
            }
            (Some(_), None) => true,
            (None, _) => false,
        }
    })
}

/// Shared counting loop: `collapsed(k)` tells whether the arch of state `k - 1` collapsed
/// at step `k`.
fn count_coincidences(
    n_states: usize,
    avalanche_sizes: &[u32],
    large: u32,
    collapsed: impl Fn(usize) -> bool,
) -> (usize, usize) {
    let steps = n_states.saturating_sub(1).min(avalanche_sizes.len());
    let mut n_large = 0;
    let mut n_collapse = 0;
    for (i, &size) in avalanche_sizes.iter().take(steps).enumerate() {
        if size > large {
            n_large += 1;
            if collapsed(i + 1) {
                n_collapse += 1;
            }
        }
    }
    (n_large, n_collapse)
}

fn unit(v: [f64; 2]) -> [f64; 2] {
    let norm = (v[0] * v[0] + v[1] * v[1]).sqrt();
    if norm > 0.0 {
        [v[0] / norm, v[1] / norm]
    } else {
        [0.0, 0.0]
    }
}

/// The discs near the column, in f64, with their index in the state.
#[derive(Default)]
struct Local {
    index: Vec<usize>,
    p: Vec<[f64; 2]>,
    r: Vec<f64>,
}

impl Local {
    /// Surface gap between local discs `a` and `b` (negative when they overlap).
    fn gap(&self, a: usize, b: usize) -> f64 {
        let dx = self.p[a][0] - self.p[b][0];
        let dy = self.p[a][1] - self.p[b][1];
        (dx * dx + dy * dy).sqrt() - self.r[a] - self.r[b]
    }
}

/// Uniform cell grid (counting sort of the discs by cell); with a cell at least as large as
/// the largest contact distance, all contacts of a disc lie in the 3 x 3 cells around it.
struct Grid {
    origin: [f64; 2],
    cell: f64,
    nx: usize,
    ny: usize,
    start: Vec<usize>,
    items: Vec<usize>,
}

impl Grid {
    fn new(points: &[[f64; 2]], cell: f64) -> Self {
        let cell = if cell.is_finite() && cell > 0.0 {
            cell
        } else {
            1.0
        };
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for p in points {
            x0 = x0.min(p[0]);
            y0 = y0.min(p[1]);
            x1 = x1.max(p[0]);
            y1 = y1.max(p[1]);
        }
        let nx = (((x1 - x0) / cell).floor() as usize + 1).min(1 << 16);
        let ny = (((y1 - y0) / cell).floor() as usize + 1).min(1 << 16);
        let mut grid = Self {
            origin: [x0, y0],
            cell,
            nx,
            ny,
            start: vec![0; nx * ny + 1],
            items: vec![0; points.len()],
        };
        let cells: Vec<usize> = points.iter().map(|p| grid.cell_of(p)).collect();
        for &c in &cells {
            grid.start[c + 1] += 1;
        }
        for c in 0..nx * ny {
            grid.start[c + 1] += grid.start[c];
        }
        let mut fill = grid.start.clone();
        for (k, &c) in cells.iter().enumerate() {
            grid.items[fill[c]] = k;
            fill[c] += 1;
        }
        grid
    }

    fn coords(&self, p: &[f64; 2]) -> (i64, i64) {
        (
            ((p[0] - self.origin[0]) / self.cell).floor() as i64,
            ((p[1] - self.origin[1]) / self.cell).floor() as i64,
        )
    }

    fn cell_of(&self, p: &[f64; 2]) -> usize {
        let (cx, cy) = self.coords(p);
        let cx = cx.clamp(0, self.nx as i64 - 1) as usize;
        let cy = cy.clamp(0, self.ny as i64 - 1) as usize;
        cy * self.nx + cx
    }

    /// Discs in the 3 x 3 cells around `p` (the disc at `p` itself included).
    fn neighbours<'a>(&'a self, p: &[f64; 2]) -> impl Iterator<Item = usize> + 'a {
        let (cx, cy) = self.coords(p);
        (cy - 1..=cy + 1)
            .filter(move |&y| y >= 0 && y < self.ny as i64)
            .flat_map(move |y| {
                (cx - 1..=cx + 1)
                    .filter(move |&x| x >= 0 && x < self.nx as i64)
                    .map(move |x| y as usize * self.nx + x as usize)
            })
            .flat_map(move |c| self.items[self.start[c]..self.start[c + 1]].iter().copied())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Discs as (x, y, r).
    fn state(discs: &[(f64, f64, f64)]) -> (Vec<[f32; 2]>, Vec<f32>) {
        (
            discs.iter().map(|d| [d.0 as f32, d.1 as f32]).collect(),
            discs.iter().map(|d| d.2 as f32).collect(),
        )
    }

    /// Seven discs of diameter 1 on a circular arc of radius 3 around (0, 0), with surface
    /// gaps of 0.01, over a D = 5 tip at y = 0; each end stands on a vertical column of
    /// five discs beside the intruder (at x = +-3.1, clear of the bar and the cap). Returns
    /// the discs (arch first, left to right) and the expected base separation.
    fn arch_over_d5() -> (Vec<(f64, f64, f64)>, f64) {
        let rho: f64 = 3.0;
        let step = 2.0 * (1.01 / (2.0 * rho)).asin();
        let mut discs: Vec<(f64, f64, f64)> = (0..7)
            .map(|k| {
                let a = (k as f64 - 3.0) * step;
                (rho * a.sin(), rho * a.cos(), 0.5)
            })
            .collect();
        let (bx, by) = (discs[6].0, discs[6].1);
        let sx = 3.1;
        let sy = by - (1.0_f64 - (sx - bx).powi(2)).sqrt();
        for side in [-1.0, 1.0] {
            for j in 0..5 {
                discs.push((side * sx, sy - j as f64 * 1.0, 0.5));
            }
        }
        (discs, 2.0 * bx)
    }

    /// A roof of touching discs resting on top of the arch: the packing it holds.
    fn roof(top: f64) -> Vec<(f64, f64, f64)> {
        (-3..=3).map(|i| (i as f64, top + 1.01, 0.5)).collect()
    }

    #[test]
    fn seven_disc_arch_over_gap_is_found() {
        let (mut discs, separation) = arch_over_d5();
        discs.extend(roof(3.0));
        let (p, r) = state(&discs);
        let arch = classify_arch(&p, &r, 5.0, 0.0, &ArchParams::default()).unwrap();
        assert_eq!(arch.size, 7);
        assert_eq!(arch.members, vec![0, 1, 2, 3, 4, 5, 6]);
        assert!((arch.base_separation - separation).abs() < 1e-5);
        assert!(
            separation > 5.0 && separation < 5.2,
            "bases just outside the column"
        );
    }

    #[test]
    fn arch_over_a_small_pile_on_the_tip_is_found() {
        let (mut discs, _) = arch_over_d5();
        // One disc lying on the tip, far below the arch (gap of 1.5 d_g).
        discs.push((0.0, 0.51, 0.5));
        let (p, r) = state(&discs);
        let arch = detect_arch(&p, &r, 5.0, 0.0, &ArchParams::default()).unwrap();
        assert_eq!(arch.size, 7);
        assert!(!arch.members.contains(&(discs.len() - 1)));
    }

    #[test]
    fn arch_propped_on_the_tip_is_not_an_arch() {
        let (mut discs, _) = arch_over_d5();
        // Lower everything by 0.5 and prop the crown with two discs standing on the tip.
        for d in &mut discs {
            d.1 -= 0.5;
        }
        discs.push((0.0, 0.5, 0.5));
        discs.push((0.0, 1.5, 0.5));
        let (p, r) = state(&discs);
        assert_eq!(
            classify_arch(&p, &r, 5.0, 0.0, &ArchParams::default()),
            Err(NoArch::RestsOnTip)
        );
    }

    #[test]
    fn ends_inside_the_column_are_extended_to_their_supports() {
        // D = 2.5: a three-disc ceiling whose ends (x = +-1) lie inside the column stand on
        // two discs further out and lower (x = +-1.9), which stand on further discs.
        let h = 2.0;
        let bx = 1.0 + 0.9;
        let by = h - (1.0_f64 - 0.81).sqrt() - 0.001;
        let discs = vec![
            (-bx, by, 0.5),
            (-1.0, h, 0.5),
            (0.0, h + 0.2, 0.5),
            (1.0, h, 0.5),
            (bx, by, 0.5),
            (-bx, by - 1.0, 0.5),
            (bx, by - 1.0, 0.5),
        ];
        let (p, r) = state(&discs);
        let arch = classify_arch(&p, &r, 2.5, 0.0, &ArchParams::default()).unwrap();
        assert_eq!(arch.members, vec![0, 1, 2, 3, 4]);
        assert_eq!(arch.size, 5);
        assert!((arch.base_separation - 2.0 * bx).abs() < 1e-5);
    }

    #[test]
    fn end_inside_column_without_support_is_rejected() {
        let h = 2.0;
        let discs = vec![(-1.0, h, 0.5), (0.0, h + 0.2, 0.5), (1.0, h, 0.5)];
        let (p, r) = state(&discs);
        assert_eq!(
            classify_arch(&p, &r, 2.5, 0.0, &ArchParams::default()),
            Err(NoArch::UnsupportedEnd)
        );
    }

    #[test]
    fn full_column_resting_on_the_tip_has_no_arch() {
        // Triangular lattice of touching unit discs with one disc on the tip (D = 2.5),
        // discs overlapping the intruder removed.
        let (d, tip) = (2.5, 0.0);
        let cap_y = tip - d / 2.0;
        let mut discs = Vec::new();
        for row in -6..14 {
            let y = 0.51 + row as f64 * 3f64.sqrt() / 2.0;
            for i in -6..=6 {
                let x = i as f64 + if row % 2 == 0 { 0.0 } else { 0.5 };
                let overlaps_cap =
                    y >= cap_y && (x * x + (y - cap_y).powi(2)).sqrt() < d / 2.0 + 0.5;
                let overlaps_bar = y < cap_y && x.abs() < d / 2.0 + 0.5;
                if !overlaps_cap && !overlaps_bar {
                    discs.push((x, y, 0.5));
                }
            }
        }
        assert!(discs.contains(&(0.0, 0.51, 0.5)), "a disc rests on the tip");
        let (p, r) = state(&discs);
        assert_eq!(
            classify_arch(&p, &r, d, tip, &ArchParams::default()),
            Err(NoArch::RestsOnTip)
        );
    }

    #[test]
    fn arch_with_a_missing_disc_is_a_broken_chain() {
        let (mut discs, _) = arch_over_d5();
        discs.extend(roof(3.0));
        discs.remove(4);
        let (p, r) = state(&discs);
        assert_eq!(
            classify_arch(&p, &r, 5.0, 0.0, &ArchParams::default()),
            Err(NoArch::BrokenChain)
        );
    }

    #[test]
    fn empty_column_is_open() {
        let (discs, _) = arch_over_d5();
        let side: Vec<_> = discs[7..].to_vec();
        let (p, r) = state(&side);
        assert_eq!(
            classify_arch(&p, &r, 5.0, 0.0, &ArchParams::default()),
            Err(NoArch::OpenColumn)
        );
        // A ceiling higher than max_height is not looked at either.
        let (arch, _) = arch_over_d5();
        let (p, r) = state(&arch);
        let low = ArchParams {
            max_height: 1.0,
            ..ArchParams::default()
        };
        assert_eq!(
            classify_arch(&p, &r, 5.0, 0.0, &low),
            Err(NoArch::OpenColumn)
        );
    }

    #[test]
    fn invalid_input_gives_none() {
        let p = [[0.0f32, 1.0]];
        assert_eq!(
            classify_arch(&[], &[], 5.0, 0.0, &ArchParams::default()),
            Err(NoArch::InvalidInput)
        );
        assert_eq!(
            classify_arch(&p, &[0.5, 0.5], 5.0, 0.0, &ArchParams::default()),
            Err(NoArch::InvalidInput)
        );
        assert!(detect_arch(&p, &[0.5], f64::NAN, 0.0, &ArchParams::default()).is_none());
        assert!(detect_arch(&p, &[0.5], -1.0, 0.0, &ArchParams::default()).is_none());
    }

    #[test]
    fn arch_series_follows_the_tip() {
        let (discs, _) = arch_over_d5();
        let (p, r) = state(&discs);
        // Tip at 0 and at -0.5: a gap below the arch in both. The third state has no tip
        // height and is left out.
        let states = vec![p.clone(), p.clone(), p];
        let series = arch_series(&states, &r, 5.0, &[0.0, -0.5], &ArchParams::default());
        assert_eq!(series.len(), 2);
        assert_eq!(series[0].as_ref().map(|a| a.size), Some(7));
        assert_eq!(series[1].as_ref().map(|a| a.size), Some(7));
        // Tip raised to 2.5: the cap (radius 2.5 around the origin) touches every arch disc,
        // so the arch rests on the tip.
        let touching = arch_series(&states[..1], &r, 5.0, &[2.5], &ArchParams::default());
        assert_eq!(touching, vec![None]);
    }

    #[test]
    fn collapses_are_matched_with_large_avalanches() {
        // States: arch 7, arch 7, none, arch 5, arch 4, none.
        let sizes = [7, 7, 0, 5, 4, 0];
        // N_A of steps 1..=5.
        let avalanches = [10, 80, 3, 60, 70];
        // Large (> 50): steps 2 (7 -> 0, collapse), 4 (5 -> 4, collapse), 5 (4 -> 0,
        // collapse).
        assert_eq!(collapse_coincidence(&sizes, &avalanches, 50), (3, 3));
        // Step 3 (0 -> 5) is not a collapse, even when large.
        assert_eq!(
            collapse_coincidence(&sizes, &[10, 10, 99, 0, 0], 50),
            (1, 0)
        );
        assert_eq!(collapse_coincidence(&[], &[], 50), (0, 0));
        assert_eq!(collapse_coincidence(&[3], &[100], 50), (0, 0));
    }

    #[test]
    fn collapse_by_members_sees_a_same_size_replacement() {
        let a = |m: Vec<usize>| {
            Some(Arch {
                size: m.len(),
                members: m,
                base_separation: 3.0,
            })
        };
        let arches = vec![a(vec![1, 2, 3]), a(vec![3, 2, 1]), a(vec![4, 5, 6]), None];
        // Step 1: same members in another order (no collapse); step 2: same size, other
        // discs (collapse); step 3: arch gone (collapse).
        assert_eq!(
            collapse_coincidence_arches(&arches, &[60, 60, 60], 50),
            (3, 2)
        );
        assert_eq!(
            collapse_coincidence(&[3, 3, 3, 0], &[60, 60, 60], 50),
            (3, 1)
        );
    }
}
