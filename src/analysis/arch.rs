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
//! independently. Neighbours are found with the neighbour grid ([`crate::analysis::neighbours`], cell
//! `2 r_max + tol`, about 1.3 `d_g`) over the discs near the column only, so a 5500-disc state costs well
//! under a millisecond.

use crate::analysis::neighbours::NeighbourGrid;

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
    // Step 1 is made with the column: the discs resting on the tip.
    let column = Column::new(positions, radii, width, tip_y, params)?;
    let (ceiling, mut member) = column.ceiling()?;
    let chain = column.chain(&ceiling, &mut member)?;
    column.gap_below(&chain)?;
    let chain = column.extend_to_bases(chain, &mut member)?;
    let local = &column.local;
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

/// Height of the free space above the intruder's tip in one rest state, `d_g`, from the
/// disc positions alone (independent of the chain test of the arch rule).
///
/// The rays of step 2 of the arch rule are cast upward from the cap, every [`RAY_SPACING`]
/// `d_g` across `-D/2 + tol < x < D/2 - tol`, against the discs swollen by half the contact
/// tolerance (so that no ray slips between two discs in contact). Along each ray the free
/// space is the empty stretch from the top of what rests on the tip (the discs of step 1,
/// carried by the intruder; the cap itself where the ray crosses none) to the first disc
/// that does not rest on the tip, at most `max_height`. Where the ray meets only discs
/// resting on the tip (the column is carried by the tip) it is the stretch from the cap to
/// the first of them; where it meets nothing, `max_height`. The free-space height of the
/// state is the **median** over the rays: the typical height of the void over the tip,
/// which a slit between two discs that do not quite touch does not change. NaN for invalid
/// input.
pub fn free_space_height(
    positions: &[[f32; 2]],
    radii: &[f32],
    width: f64,
    tip_y: f64,
    params: &ArchParams,
) -> f64 {
    let column = match Column::new(positions, radii, width, tip_y, params) {
        Ok(c) => c,
        Err(NoArch::InvalidInput) => return f64::NAN,
        Err(_) => return params.max_height,
    };
    let n = column.local.index.len();
    let clear: Vec<f64> = column
        .rays()
        .map(|(x, y_start)| {
            let crossings: Vec<(f64, f64, bool)> = (0..n)
                .filter_map(|k| {
                    column
                        .crossing(k, x, y_start)
                        .map(|(lo, hi)| (lo, hi, column.pile[k]))
                })
                .collect();
            let ceiling = crossings
                .iter()
                .filter(|c| !c.2)
                .map(|c| c.0)
                .fold(f64::INFINITY, f64::min);
            let gap = if ceiling.is_finite() {
                let carried_top = crossings
                    .iter()
                    .filter(|c| c.2 && c.0 < ceiling)
                    .map(|c| c.1.min(ceiling))
                    .fold(y_start, f64::max);
                ceiling - carried_top
            } else {
                crossings.iter().map(|c| c.0).fold(f64::INFINITY, f64::min) - y_start
            };
            gap.min(params.max_height)
        })
        .collect();
    crate::analysis::median(clear).unwrap_or(f64::NAN)
}

/// Whether the arch with these members (indices into the state, in chain order from one
/// base to the other) still stands in this state: every member is near the column, each
/// two consecutive members are in contact (within the contact tolerance), and none whose
/// centre lies in the column touches the cap or rests on the tip (step 1 of the rule):
/// it is still one chain of contacts over a gap. This judges a known chain; it does not
/// look for one.
pub fn still_standing(
    members: &[usize],
    positions: &[[f32; 2]],
    radii: &[f32],
    width: f64,
    tip_y: f64,
    params: &ArchParams,
) -> bool {
    let Ok(column) = Column::new(positions, radii, width, tip_y, params) else {
        return false;
    };
    let local: Option<Vec<usize>> = members
        .iter()
        .map(|&i| column.local.index.iter().position(|&j| j == i))
        .collect();
    let Some(local) = local.filter(|l| !l.is_empty()) else {
        return false;
    };
    local.windows(2).all(|w| column.contact(w[0], w[1]))
        && local
            .iter()
            .all(|&k| !column.in_column(k) || (!column.pile[k] && column.cap_gap(k) > column.tol))
}

/// The discs near the intruder's column in one state, with their neighbour grid and the
/// discs resting on the tip (step 1 of the rule).
struct Column {
    local: Local,
    grid: NeighbourGrid,
    pile: Vec<bool>,
    half: f64,
    cap: [f64; 2],
    y_top: f64,
    tol: f64,
}

impl Column {
    /// The column of a state: the discs near it (the only ones that can be arch members or
    /// their contact neighbours), their grid, and the discs resting on the tip (step 1).
    fn new(
        positions: &[[f32; 2]],
        radii: &[f32],
        width: f64,
        tip_y: f64,
        params: &ArchParams,
    ) -> Result<Column, NoArch> {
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
        let (local, r_max) = Local::near_column(positions, radii, half, cap[1], y_top, tol)?;
        let grid = NeighbourGrid::new(&local.p32, (2.0 * r_max + tol) as f32);
        let mut column = Column {
            local,
            grid,
            pile: Vec::new(),
            half,
            cap,
            y_top,
            tol,
        };
        column.pile = column.tip_pile();
        Ok(column)
    }

    /// Step 1: the discs resting on the tip, those in the column that touch the cap and,
    /// recursively, those in the column that touch a resting disc and lie higher than it.
    fn tip_pile(&self) -> Vec<bool> {
        let local = &self.local;
        let mut pile = vec![false; local.index.len()];
        let mut queue: Vec<usize> = (0..local.index.len())
            .filter(|&k| self.in_column(k) && self.cap_gap(k) <= self.tol)
            .collect();
        for &k in &queue {
            pile[k] = true;
        }
        while let Some(k) = queue.pop() {
            for j in self.grid.near(local.p32[k]) {
                if !pile[j]
                    && self.in_column(j)
                    && local.p[j][1] > local.p[k][1]
                    && self.contact(k, j)
                {
                    pile[j] = true;
                    queue.push(j);
                }
            }
        }
        pile
    }

    /// Step 2: the ceiling, the distinct discs first met by the rays from the cap, from left
    /// to right, and which local discs they are.
    fn ceiling(&self) -> Result<(Vec<usize>, Vec<bool>), NoArch> {
        let local = &self.local;
        let n = local.index.len();
        let candidates: Vec<usize> = (0..n)
            .filter(|&k| local.p[k][0].abs() < self.half + local.r[k] + 0.5 * self.tol)
            .collect();
        let mut ceiling: Vec<usize> = Vec::new();
        let mut seen = vec![false; n];
        for (x, y_start) in self.rays() {
            let mut first: Option<(f64, usize)> = None;
            let mut crossed_pile = false;
            for &k in &candidates {
                let Some((hit, _)) = self.crossing(k, x, y_start) else {
                    continue;
                };
                if hit > self.y_top {
                    continue;
                }
                if self.pile[k] {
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
        Ok((ceiling, seen))
    }

    /// Step 3: the ceiling as one chain of contacts; two consecutive discs that do not touch
    /// are joined through one disc that touches both (the lowest), which joins `member`.
    /// The ceiling discs beyond the first one outside the column on each side hang below
    /// the arch's end, beside the intruder: they do not span the column and leave the chain
    /// (and `member`).
    fn chain(&self, ceiling: &[usize], member: &mut [bool]) -> Result<Vec<usize>, NoArch> {
        let local = &self.local;
        let mut chain = vec![ceiling[0]];
        for &next in &ceiling[1..] {
            let last = chain[chain.len() - 1];
            if !self.contact(last, next) {
                let bridge = self
                    .grid
                    .near(local.p32[last])
                    .filter(|&j| {
                        !member[j]
                            && !self.pile[j]
                            && self.contact(last, j)
                            && self.contact(j, next)
                    })
                    .min_by(|&a, &b| {
                        let height = |j: usize| local.p[j][1];
                        height(a).total_cmp(&height(b)).then(a.cmp(&b))
                    });
                let Some(j) = bridge else {
                    return Err(NoArch::BrokenChain);
                };
                member[j] = true;
                chain.push(j);
            }
            chain.push(next);
        }
        let outside = |k: usize, side: f64| local.p[k][0] * side >= self.half;
        while chain.len() > 1 && outside(chain[0], -1.0) && outside(chain[1], -1.0) {
            member[chain[0]] = false;
            chain.remove(0);
        }
        while chain.len() > 1
            && outside(chain[chain.len() - 1], 1.0)
            && outside(chain[chain.len() - 2], 1.0)
        {
            member[chain[chain.len() - 1]] = false;
            chain.pop();
        }
        Ok(chain)
    }

    /// Step 4: a gap below the chain's discs inside the column: none touches the cap or a
    /// disc resting on the tip.
    fn gap_below(&self, chain: &[usize]) -> Result<(), NoArch> {
        for &k in chain {
            if !self.in_column(k) {
                continue;
            }
            if self.cap_gap(k) <= self.tol
                || self
                    .grid
                    .near(self.local.p32[k])
                    .any(|j| self.pile[j] && self.contact(k, j))
            {
                return Err(NoArch::RestsOnTip);
            }
        }
        Ok(())
    }

    /// Step 5: both ends of the chain extended, left then right, by the discs that support
    /// them until each end lies outside the column; the supports join `member`.
    fn extend_to_bases(
        &self,
        mut chain: Vec<usize>,
        member: &mut [bool],
    ) -> Result<Vec<usize>, NoArch> {
        for side in [-1.0_f64, 1.0] {
            let end = |chain: &[usize]| {
                if side < 0.0 {
                    chain[0]
                } else {
                    chain[chain.len() - 1]
                }
            };
            for _ in 0..MAX_BASE_STEPS {
                if !self.in_column(end(&chain)) {
                    break;
                }
                let j = self
                    .support(&chain, side, member)
                    .ok_or(NoArch::UnsupportedEnd)?;
                member[j] = true;
                if side < 0.0 {
                    chain.insert(0, j);
                } else {
                    chain.push(j);
                }
            }
            if self.in_column(end(&chain)) {
                return Err(NoArch::UnsupportedEnd);
            }
        }
        Ok(chain)
    }

    /// The disc that supports the end of the chain on `side` (-1: left, 1: right): among
    /// the discs not yet members in contact with the end, further out and lower, the one
    /// whose link from the end continues the chain's last link most straightly (a one-disc
    /// chain continues the outward 45° downward direction).
    fn support(&self, chain: &[usize], side: f64, member: &[bool]) -> Option<usize> {
        let local = &self.local;
        let (end, prev) = if side < 0.0 {
            (chain[0], chain.get(1).copied())
        } else {
            (
                chain[chain.len() - 1],
                chain.len().checked_sub(2).map(|i| chain[i]),
            )
        };
        let pe = local.p[end];
        let direction = match prev {
            Some(q) => unit([pe[0] - local.p[q][0], pe[1] - local.p[q][1]]),
            None => unit([side, -1.0]),
        };
        self.grid
            .near(local.p32[end])
            .filter(|&j| {
                !member[j]
                    && (local.p[j][0] - pe[0]) * side > 0.0
                    && local.p[j][1] < pe[1]
                    && self.contact(end, j)
            })
            .map(|j| {
                let link = unit([local.p[j][0] - pe[0], local.p[j][1] - pe[1]]);
                (link[0] * direction[0] + link[1] * direction[1], j)
            })
            .max_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)))
            .map(|(_, j)| j)
    }

    fn in_column(&self, k: usize) -> bool {
        self.local.p[k][0].abs() < self.half
    }

    fn contact(&self, a: usize, b: usize) -> bool {
        self.local.gap(a, b) <= self.tol
    }

    /// Surface gap between local disc `k` and the intruder's cap.
    fn cap_gap(&self, k: usize) -> f64 {
        let [x, y] = self.local.p[k];
        let (half, cap) = (self.half, self.cap);
        let d = if y >= cap[1] {
            (x * x + (y - cap[1]).powi(2)).sqrt() - half
        } else {
            // Below the cap's centre the nearest point of the half-circle is an end.
            ((x.abs() - half).powi(2) + (y - cap[1]).powi(2)).sqrt()
        };
        d - self.local.r[k]
    }

    /// The vertical rays from the cap: `(x, height of the cap there)`, every
    /// [`RAY_SPACING`] across `|x| < D/2 - tol` (at least 16). Rays stop a tolerance short
    /// of the column's edges: discs leaning on the intruder's sides reach `|x| = D/2`
    /// (swollen, `D/2 - tol/2`), and as the tip passes below them the edge rays would meet
    /// them instead of what lies above the tip.
    fn rays(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        let half = self.half;
        let n_rays = ((2.0 * half / RAY_SPACING).ceil() as usize).clamp(16, 4096);
        let inner = (half - self.tol).max(0.5 * half);
        (0..n_rays).map(move |ray| {
            let x = -inner + (ray as f64 + 0.5) * 2.0 * inner / n_rays as f64;
            (x, self.cap[1] + (half * half - x * x).max(0.0).sqrt())
        })
    }

    /// Where the ray at `x` from `y_start` crosses local disc `k` (swollen by half the
    /// tolerance, so that no ray slips through a contact): `(entry, exit)` heights, the
    /// entry no lower than `y_start`; `None` when it misses the disc or passes below it.
    fn crossing(&self, k: usize, x: f64, y_start: f64) -> Option<(f64, f64)> {
        let dx = x - self.local.p[k][0];
        let r = self.local.r[k] + 0.5 * self.tol;
        if dx.abs() >= r {
            return None;
        }
        let h = (r * r - dx * dx).sqrt();
        let (lower, upper) = (self.local.p[k][1] - h, self.local.p[k][1] + h);
        (upper > y_start).then_some((lower.max(y_start), upper))
    }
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
    /// The same positions as recorded, for the neighbour grid.
    p32: Vec<[f32; 2]>,
    r: Vec<f64>,
}

impl Local {
    /// The usable discs (finite centre, finite positive radius) whose centres lie near the
    /// column: within `half + 4 r_max + tol` of the axis, from `4 r_max + tol` below the cap's
    /// centre `cap_y` to `3 r_max + tol` above `y_top`; and `r_max`, the largest usable
    /// radius. No usable disc, or none near the column: [`NoArch::OpenColumn`].
    fn near_column(
        positions: &[[f32; 2]],
        radii: &[f32],
        half: f64,
        cap_y: f64,
        y_top: f64,
        tol: f64,
    ) -> Result<(Local, f64), NoArch> {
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
        let x_reach = half + 4.0 * r_max + tol;
        let y_lo = cap_y - 4.0 * r_max - tol;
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
                local.p32.push(positions[i]);
                local.r.push(radii[i] as f64);
            }
        }
        if local.index.is_empty() {
            return Err(NoArch::OpenColumn);
        }
        Ok((local, r_max))
    }

    /// Surface gap between local discs `a` and `b` (negative when they overlap).
    fn gap(&self, a: usize, b: usize) -> f64 {
        let dx = self.p[a][0] - self.p[b][0];
        let dy = self.p[a][1] - self.p[b][1];
        (dx * dx + dy * dy).sqrt() - self.r[a] - self.r[b]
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

    /// A triangular lattice of touching unit discs over a tip of width `d` at `tip`, one disc
    /// resting on the tip, the discs overlapping the intruder removed.
    fn lattice_around_the_tip(d: f64, tip: f64) -> Vec<(f64, f64, f64)> {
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
        discs
    }

    #[test]
    fn full_column_resting_on_the_tip_has_no_arch() {
        // Triangular lattice of touching unit discs with one disc on the tip (D = 2.5),
        // discs overlapping the intruder removed.
        let (d, tip) = (2.5, 0.0);
        let discs = lattice_around_the_tip(d, tip);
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
    fn free_space_under_a_hand_built_arch_is_its_clear_height() {
        // The arc of discs of radius 0.5 centred on a circle of radius 3 about the origin,
        // over a D = 5 cap of radius 2.5 centred at y = -2.5 (top at y = 0): a ray under a
        // disc centre clears 3 - 0.525 - 2.5 + 2.5 = 2.475 (discs swollen by 0.025), a ray
        // under the junction of two discs 2.805; the median lies between.
        let (discs, _) = arch_over_d5();
        let (p, r) = state(&discs);
        let params = ArchParams::default();
        let h = free_space_height(&p, &r, 5.0, 0.0, &params);
        assert!(h > 2.475 && h < 2.805, "{h}");
        // The tip 0.75 lower: the gap grows by as much.
        let lower = free_space_height(&p, &r, 5.0, -0.75, &params);
        assert!((lower - h - 0.75).abs() < 1e-9, "{lower} {h}");
        // One disc resting on the middle of the cap covers a fifth of the rays: the median
        // does not move.
        let mut with_disc = discs.clone();
        with_disc.push((0.0, 0.51, 0.5));
        let (p, r) = state(&with_disc);
        assert!((free_space_height(&p, &r, 5.0, 0.0, &params) - h).abs() < 0.05);
    }

    #[test]
    fn free_space_of_a_packed_column_is_small_and_of_an_empty_one_is_the_search_height() {
        let (d, tip) = (2.5, 0.0);
        let discs = lattice_around_the_tip(d, tip);
        let (p, r) = state(&discs);
        let params = ArchParams::default();
        let packed = free_space_height(&p, &r, d, tip, &params);
        // Only the voids between the lattice and the curved cap: far below an arch's gap.
        assert!(packed < 0.5, "{packed}");
        let (p, r) = state(&[(10.0, 0.0, 0.5)]);
        assert_eq!(
            free_space_height(&p, &r, d, tip, &params),
            params.max_height
        );
        assert!(free_space_height(&p, &r, f64::NAN, tip, &params).is_nan());
    }

    #[test]
    fn a_disc_hanging_below_an_end_is_bridged_over_and_left_out() {
        // Below the right end of the arc (x = 2.55, outside the D = 5 column) hangs a disc
        // that the edge rays meet before the end disc; it touches the end disc but not the
        // arc's next disc. The chain is joined through the end disc, and the hanging disc,
        // beyond the first disc outside the column, is not part of the arch.
        let (discs, separation) = arch_over_d5();
        let mut discs: Vec<_> = discs[..7].to_vec();
        let (ex, ey, _) = discs[6];
        discs.push((ex, ey - 0.98, 0.5));
        let (p, r) = state(&discs);
        let arch = classify_arch(&p, &r, 5.0, 0.0, &ArchParams::default()).unwrap();
        assert_eq!(arch.members, vec![0, 1, 2, 3, 4, 5, 6]);
        assert!((arch.base_separation - separation).abs() < 1e-5);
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
}
