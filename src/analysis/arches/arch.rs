//! The arch above a narrow intruder in one rest state: the ceiling of the free space held
//! open above the tip.
//!
//! When a narrow intruder is withdrawn, the discs above its tip may stop following it: a
//! ring of discs in mutual contact, from a disc beside the tip on one side over the tip to
//! a disc beside the tip on the other, carries the packing above it and holds a space open
//! over the cap. This module finds that ring from the disc positions alone (contacts are
//! inferred from geometry, not read from the engine).
//!
//! # Rule
//!
//! 1. **Free space.** The region above the cap where a probe disc fits
//!    ([`crate::analysis::arches::free_space`]: a fine grid, probe radius 0.12 `d_g`, pores under
//!    0.2 `d_g^2` are no free space). A state whose probe fits nowhere on the cap has no
//!    arch ([`NoArch::Closed`]); one whose region reaches the edge of the search window
//!    (4 `d_g` beside the intruder and below the cap's centre, 10 `d_g` above the tip) is
//!    not held open ([`NoArch::Open`]).
//! 2. **Floor.** The discs resting on the tip: those whose centres lie in the column
//!    `|x| < D/2` and that touch the cap, and, recursively, those in the column that touch
//!    a resting disc and lie higher than it. The cap and these discs are the floor of the
//!    space, never part of an arch. Two bodies *touch* when their surface gap is at most
//!    [`ArchParams::contact_tolerance`] (0.05 `d_g`): discs at rest never touch exactly in
//!    floating point.
//! 3. **Ceiling.** Around the space's outer boundary, the bodies lining it follow one
//!    another: the floor (the intruder, the discs resting on it, a wall if one is near)
//!    and the discs above. The ceiling is the unbroken run of discs that are not floor,
//!    read along the boundary, that contains the disc closing the space's highest point;
//!    if that body is the floor, the packing over the space rests on the tip
//!    ([`NoArch::RestsOnTip`]). A disc met twice along the run (the space wraps around a
//!    disc jutting into it) is kept once, and what lay between is dropped.
//! 4. **Chain and bases.** From the disc at the top, the arch follows the ceiling down
//!    each side while consecutive discs touch. Where two do not touch (the probe cannot
//!    pass between them, but they are more than the tolerance apart), the disc behind them
//!    that touches both carries the load between them and joins the arch; without one the
//!    chain ends there, and the discs beyond line the space without carrying the arch (a
//!    disc on the cap's flank that slides down with the tip, say). The last disc of the
//!    chain on each side is its **base disc**. A base whose centre still lies in the
//!    column stands on a disc further out and lower, which joins the arch (of the discs
//!    touching it, the one that continues most straightly along the outward 45-degree
//!    downward direction), until the base lies beside the column; an end with no such
//!    disc is not an arch ([`NoArch::UnsupportedEnd`]). The bases must lie on either side
//!    of the axis (left base centre at `x < 0`, right at `x > 0`), or the space is a
//!    pocket beside the tip ([`NoArch::OneSided`]).
//! 5. **Held off the tip.** No arch disc whose centre lies in the column may touch the cap
//!    or a disc resting on the tip ([`NoArch::RestsOnTip`]); discs beside the column (the
//!    bases and the discs down the flanks) may touch anything, the intruder's side
//!    included: they stand on the packing beside the intruder.
//!
//! **Base, on a snapshot**: follow the ringed discs down each side of the shaded space
//! from its top; the base is the last ringed disc, where the ring stops. Beyond it the
//! space is lined by discs that do not touch the ring (not ringed), by the intruder, or by
//! discs resting on the cap.
//!
//! The arch's size is its number of discs, base to base; its base separation the horizontal
//! distance between the centres of its two base discs; its rise the height of its highest
//! disc's centre above the mean height of the bases' centres; its span the widest
//! horizontal extent of the space it holds open.

use crate::analysis::arches::free_space::{
    free_space_near, Body, FreeSpace, FreeSpaceParams, Near, NoFreeSpace, Tip, Walls,
};

/// Settings of the arch rule, lengths in `d_g`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArchParams {
    /// Largest surface gap between two discs (or a disc and the intruder) that still
    /// counts as a contact (0.05).
    pub contact_tolerance: f64,
    /// The free space whose ceiling is the arch.
    pub free_space: FreeSpaceParams,
}

impl Default for ArchParams {
    /// `contact_tolerance` = 0.05 `d_g` and the default free space.
    fn default() -> Self {
        Self {
            contact_tolerance: 0.05,
            free_space: FreeSpaceParams::default(),
        }
    }
}

/// An arch found in one rest state.
#[derive(Debug, Clone, PartialEq)]
pub struct Arch {
    /// Number of discs in the arch, base discs included (`members.len()`).
    pub size: usize,
    /// Indices of the member discs (into the state's positions), in order along the
    /// chain from the left base disc to the right base disc.
    pub members: Vec<usize>,
    /// Horizontal distance between the centres of the two base discs, `d_g`.
    pub base_separation: f64,
    /// Height of the highest member's centre above the mean height of the bases' centres,
    /// `d_g`.
    pub rise: f64,
    /// Widest horizontal extent of the space it holds open, `d_g`.
    pub span: f64,
    /// Members that do not line the space but join two lining discs that do not touch.
    pub bridges: usize,
}

/// Why a state has no arch (the step of the rule that failed; see the module
/// documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoArch {
    /// Empty state, mismatched lengths, a non-finite or non-positive width or setting.
    InvalidInput,
    /// No free space above the tip (step 1).
    Closed,
    /// The free space is not held open: a probe can leave it (step 1).
    Open,
    /// The packing over the space rests on the tip (steps 3 and 5).
    RestsOnTip,
    /// Both base discs lie on one side of the axis (step 4).
    OneSided,
    /// An end of the chain lies inside the column and no disc supports it from further
    /// out and below (step 4).
    UnsupportedEnd,
}

/// The free space above the tip of one rest state and its arch.
#[derive(Debug, Clone, PartialEq)]
pub struct StateArch {
    /// The free space, or why there is none.
    pub free_space: Result<FreeSpace, NoFreeSpace>,
    /// The arch, or why there is none.
    pub arch: Result<Arch, NoArch>,
    /// The discs resting on the tip (step 2), by index in the state.
    pub floor: Vec<usize>,
}

impl StateArch {
    /// Area of the free space, `d_g^2` (0 when there is none, NaN for invalid input).
    pub fn area(&self) -> f64 {
        match &self.free_space {
            Ok(f) => f.area,
            Err(NoFreeSpace::Closed) => 0.0,
            Err(NoFreeSpace::InvalidInput) => f64::NAN,
        }
    }

    /// Height of the free space above the tip, `d_g` (0 when there is none, NaN for
    /// invalid input).
    pub fn height(&self) -> f64 {
        match &self.free_space {
            Ok(f) => f.height,
            Err(NoFreeSpace::Closed) => 0.0,
            Err(NoFreeSpace::InvalidInput) => f64::NAN,
        }
    }

    /// Whether the free space is held open.
    pub fn held_open(&self) -> bool {
        self.free_space.as_ref().is_ok_and(|f| f.held_open)
    }
}

/// The free space and the arch of one rest state (see the module documentation).
/// `positions` and `radii` are per disc, `width` the intruder width `D` and `tip_y` the
/// height of the top of its cap, `walls` the cell's when known; all in `d_g`.
pub fn analyse_state(
    positions: &[[f32; 2]],
    radii: &[f32],
    width: f64,
    tip_y: f64,
    walls: Option<Walls>,
    params: &ArchParams,
) -> StateArch {
    let tip = Tip { width, tip_y };
    let invalid = || StateArch {
        free_space: Err(NoFreeSpace::InvalidInput),
        arch: Err(NoArch::InvalidInput),
        floor: Vec::new(),
    };
    let fs = &params.free_space;
    let tol = params.contact_tolerance;
    if !(tol.is_finite()
        && tol >= 0.0
        && width.is_finite()
        && width > 0.0
        && width < 1e3
        && tip_y.is_finite())
        || positions.is_empty()
        || positions.len() != radii.len()
    {
        return invalid();
    }
    let half = 0.5 * width;
    let window = [
        -(half + fs.reach),
        half + fs.reach,
        tip.cap_centre()[1] - fs.reach,
        tip_y + fs.max_height,
    ];
    let near = Near::new(positions, radii, window, 2.0);
    let free_space = free_space_near(&near, tip, walls, fs);
    let floor = floor(&near, tip, tol);
    let arch = match &free_space {
        Err(NoFreeSpace::InvalidInput) => Err(NoArch::InvalidInput),
        Err(NoFreeSpace::Closed) => Err(NoArch::Closed),
        Ok(f) if !f.held_open => Err(NoArch::Open),
        Ok(f) => ceiling_arch(&near, tip, f, &floor, tol),
    };
    StateArch {
        free_space,
        arch,
        floor: (0..near.index.len())
            .filter(|&k| floor[k])
            .map(|k| near.index[k])
            .collect(),
    }
}

/// The arch of one rest state, or why there is none ([`analyse_state`] without walls).
pub fn classify_arch(
    positions: &[[f32; 2]],
    radii: &[f32],
    width: f64,
    tip_y: f64,
    params: &ArchParams,
) -> Result<Arch, NoArch> {
    analyse_state(positions, radii, width, tip_y, None, params).arch
}

/// The arch of one rest state, or `None` ([`classify_arch`]).
pub fn detect_arch(
    positions: &[[f32; 2]],
    radii: &[f32],
    width: f64,
    tip_y: f64,
    params: &ArchParams,
) -> Option<Arch> {
    classify_arch(positions, radii, width, tip_y, params).ok()
}

/// Step 2: whether each near disc rests on the tip.
fn floor(near: &Near, tip: Tip, tol: f64) -> Vec<bool> {
    let half = 0.5 * tip.width;
    let in_column = |k: usize| near.p[k][0].abs() < half;
    let n = near.index.len();
    let mut floor = vec![false; n];
    let mut queue: Vec<usize> = (0..n)
        .filter(|&k| {
            in_column(k)
                && near.p[k][1] >= tip.cap_centre()[1]
                && tip.gap(near.p[k], near.r[k]) <= tol
        })
        .collect();
    for &k in &queue {
        floor[k] = true;
    }
    while let Some(k) = queue.pop() {
        for j in near.around(near.p[k]) {
            if !floor[j] && in_column(j) && near.p[j][1] > near.p[k][1] && near.gap(k, j) <= tol {
                floor[j] = true;
                queue.push(j);
            }
        }
    }
    floor
}

/// Steps 3 to 6 on a held-open free space.
fn ceiling_arch(
    near: &Near,
    tip: Tip,
    fs: &FreeSpace,
    floor: &[bool],
    tol: f64,
) -> Result<Arch, NoArch> {
    let local = |b: &Body| match b {
        Body::Disc(i) => near.local(*i),
        _ => None,
    };
    // A ceiling disc: a disc near the tip that does not rest on it.
    let ceiling_disc = |b: &Body| local(b).is_some_and(|k| !floor[k]);
    let Some(top) = fs
        .boundary
        .iter()
        .position(|b| *b == fs.top)
        .filter(|_| ceiling_disc(&fs.top))
    else {
        return Err(NoArch::RestsOnTip);
    };
    let n = fs.boundary.len();
    if fs.boundary.iter().all(ceiling_disc) {
        // No floor on the boundary: the space does not reach the cap (cannot happen for a
        // region seeded on it, kept for safety).
        return Err(NoArch::RestsOnTip);
    }
    // Counter-clockwise along the ceiling is right to left: forward from the top runs to
    // the left base, backward to the right base.
    let run = |forward: bool| -> Vec<usize> {
        let mut out = Vec::new();
        for s in 1..n {
            let at = if forward {
                (top + s) % n
            } else {
                (top + n - s) % n
            };
            let b = &fs.boundary[at];
            if !ceiling_disc(b) {
                break;
            }
            out.push(local(b).unwrap_or(0));
        }
        out
    };
    let mut chain: Vec<usize> = run(true);
    chain.reverse();
    chain.push(local(&fs.top).unwrap_or(0));
    chain.extend(run(false));
    let chain = without_pockets(chain);
    let top_at = chain
        .iter()
        .position(|&k| Some(k) == local(&fs.top))
        .unwrap_or(0);
    // From the top down each side, while consecutive discs touch (or share a disc that
    // touches both): where the chain breaks, the disc before the break is the base, and
    // the discs beyond it line the space without carrying the arch.
    let mut members = vec![chain[top_at]];
    let mut bridges = 0;
    for (side, next) in [
        (
            -1i64,
            chain[..top_at].iter().rev().copied().collect::<Vec<_>>(),
        ),
        (1i64, chain[top_at + 1..].to_vec()),
    ] {
        let mut end = chain[top_at];
        let mut part = Vec::new();
        for k in next {
            match link(near, floor, &chain, end, k, tol) {
                Link::Touch => part.push(k),
                Link::Bridge(j) => {
                    part.push(j);
                    part.push(k);
                    bridges += 1;
                }
                Link::Broken => break,
            }
            end = k;
        }
        // An end inside the column stands on a disc further out and lower.
        let mut guard = 0;
        while near.p[end][0].abs() < 0.5 * tip.width && guard < MAX_BASE_STEPS {
            guard += 1;
            let Some(support) = support(near, floor, &members, &part, end, side as f64, tol) else {
                return Err(NoArch::UnsupportedEnd);
            };
            part.push(support);
            end = support;
        }
        if side < 0 {
            part.reverse();
            part.extend(members);
            members = part;
        } else {
            members.extend(part);
        }
    }
    let (left, right) = (members[0], members[members.len() - 1]);
    if !(near.p[left][0] < 0.0 && near.p[right][0] > 0.0) {
        return Err(NoArch::OneSided);
    }
    let half = 0.5 * tip.width;
    let rests = members.iter().any(|&k| {
        near.p[k][0].abs() < half
            && (tip.gap(near.p[k], near.r[k]) <= tol
                || near
                    .around(near.p[k])
                    .any(|j| floor[j] && near.gap(j, k) <= tol))
    });
    if rests {
        return Err(NoArch::RestsOnTip);
    }
    let (pl, pr) = (near.p[left], near.p[right]);
    let crown = members
        .iter()
        .map(|&k| near.p[k][1])
        .fold(f64::NEG_INFINITY, f64::max);
    Ok(Arch {
        size: members.len(),
        members: members.iter().map(|&k| near.index[k]).collect(),
        base_separation: (pr[0] - pl[0]).abs(),
        rise: crown - 0.5 * (pl[1] + pr[1]),
        span: fs.span,
        bridges,
    })
}

/// Upper bound on the supports added at an end inside the column; an arch end never needs
/// more than a few, this only guards against pathological input.
const MAX_BASE_STEPS: usize = 16;

/// How two consecutive ceiling discs are joined.
enum Link {
    /// They touch.
    Touch,
    /// Through this disc, which touches both.
    Bridge(usize),
    /// Not at all.
    Broken,
}

/// How ceiling discs `a` and `b` are joined (step 4).
fn link(near: &Near, floor: &[bool], chain: &[usize], a: usize, b: usize, tol: f64) -> Link {
    if near.gap(a, b) <= tol {
        return Link::Touch;
    }
    near.around(near.p[b])
        .filter(|&j| {
            !floor[j] && !chain.contains(&j) && near.gap(a, j) <= tol && near.gap(b, j) <= tol
        })
        .min_by(|&x, &y| {
            (near.gap(a, x) + near.gap(b, x)).total_cmp(&(near.gap(a, y) + near.gap(b, y)))
        })
        .map_or(Link::Broken, Link::Bridge)
}

/// The disc supporting the arch end `end` from further out (`side` -1: smaller `x`, 1:
/// larger) and lower: of the discs touching it that are neither floor nor already in the
/// arch, the one that continues the arch most straightly (largest cosine between the new
/// link and the outward, 45 degree downward direction).
fn support(
    near: &Near,
    floor: &[bool],
    members: &[usize],
    part: &[usize],
    end: usize,
    side: f64,
    tol: f64,
) -> Option<usize> {
    let pe = near.p[end];
    let dir = [
        side * std::f64::consts::FRAC_1_SQRT_2,
        -std::f64::consts::FRAC_1_SQRT_2,
    ];
    near.around(pe)
        .filter(|&j| {
            j != end
                && !floor[j]
                && !members.contains(&j)
                && !part.contains(&j)
                && near.gap(end, j) <= tol
                && (near.p[j][0] - pe[0]) * side > 0.0
                && near.p[j][1] < pe[1]
        })
        .map(|j| {
            let v = [near.p[j][0] - pe[0], near.p[j][1] - pe[1]];
            let norm = (v[0] * v[0] + v[1] * v[1]).sqrt().max(1e-12);
            (j, (v[0] * dir[0] + v[1] * dir[1]) / norm)
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(j, _)| j)
}

/// A path with every loop cut out: where a disc comes back, what lay since its first
/// visit is dropped.
fn without_pockets(path: Vec<usize>) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::with_capacity(path.len());
    for k in path {
        if let Some(at) = out.iter().position(|&j| j == k) {
            out.truncate(at + 1);
        } else {
            out.push(k);
        }
    }
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Discs as (x, y, r).
    pub(crate) fn state(discs: &[(f64, f64, f64)]) -> (Vec<[f32; 2]>, Vec<f32>) {
        (
            discs.iter().map(|d| [d.0 as f32, d.1 as f32]).collect(),
            discs.iter().map(|d| d.2 as f32).collect(),
        )
    }

    /// A ring of `n` discs of radius 0.5 over a tip of width `d` at y = 0, surface gaps of
    /// 0.001 between neighbours: its two end discs (the bases) touch the cap (gap 0.001)
    /// at 30 degrees above its equator, outside the column, and the others lie on a
    /// circular arc through them. Returns the discs, left base first, left to right.
    pub(crate) fn ring(d: f64, n: usize) -> Vec<(f64, f64, f64)> {
        ring_with_gaps(d, &vec![0.001; n - 1])
    }

    /// Like [`ring`], with the surface gap between discs `k` and `k + 1` given: `gaps[k]`.
    pub(crate) fn ring_with_gaps(d: f64, gaps: &[f64]) -> Vec<(f64, f64, f64)> {
        let n = gaps.len() + 1;
        let rc = 0.5 * d + 0.5 + 0.001;
        let (bx, by) = (rc * 30f64.to_radians().cos(), -0.5 * d + rc * 0.5);
        // The arc's centre (0, yc) and radius R = bx / sin(phi), phi the angle of a base
        // from the top: the chords of 1 + gap turn through 2 phi.
        let turn = |phi: f64| -> Vec<f64> {
            gaps.iter()
                .map(|g| 2.0 * ((1.0 + g) * phi.sin() / (2.0 * bx)).min(1.0).asin())
                .collect()
        };
        let (mut lo, mut hi) = (1e-6, std::f64::consts::PI - 1e-6);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if turn(mid).iter().sum::<f64>() > 2.0 * mid {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let phi = 0.5 * (lo + hi);
        let r = bx / phi.sin();
        let yc = by - r * phi.cos();
        let mut a = -phi;
        let mut discs = vec![(r * a.sin(), yc + r * a.cos(), 0.5)];
        for t in turn(phi) {
            a += t;
            discs.push((r * a.sin(), yc + r * a.cos(), 0.5));
        }
        let tip = Tip {
            width: d,
            tip_y: 0.0,
        };
        for (w, g) in discs.windows(2).zip(gaps) {
            let gap = ((w[0].0 - w[1].0).powi(2) + (w[0].1 - w[1].1).powi(2)).sqrt() - 1.0;
            assert!((gap - g).abs() < 1e-6, "ring gap {gap}");
        }
        for q in &discs[1..n - 1] {
            assert!(
                tip.gap([q.0, q.1], q.2) > 0.3,
                "ring disc {q:?} near the cap"
            );
        }
        assert!(
            (discs[n - 1].0 - bx).abs() < 1e-6,
            "ring closes on its right base"
        );
        discs
    }

    /// A disc of radius 0.5 touching discs `a` and `b` (gap 0.001), on the side away from
    /// the point `away`.
    fn behind(a: (f64, f64, f64), b: (f64, f64, f64), away: (f64, f64)) -> (f64, f64, f64) {
        let m = (0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1));
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let half = 0.5 * (dx * dx + dy * dy).sqrt();
        let mut nrm = (-dy / (2.0 * half), dx / (2.0 * half));
        if (m.0 - away.0) * nrm.0 + (m.1 - away.1) * nrm.1 < 0.0 {
            nrm = (-nrm.0, -nrm.1);
        }
        let out = (1.001f64.powi(2) - half * half).sqrt();
        (m.0 + out * nrm.0, m.1 + out * nrm.1, 0.5)
    }

    fn sorted(mut v: Vec<usize>) -> Vec<usize> {
        v.sort_unstable();
        v
    }

    #[test]
    fn the_ring_over_the_tip_is_the_arch_base_to_base() {
        let discs = ring(2.5, 6);
        let (p, r) = state(&discs);
        let s = analyse_state(&p, &r, 2.5, 0.0, None, &ArchParams::default());
        let fs = s.free_space.as_ref().unwrap();
        assert!(fs.held_open);
        let arch = s.arch.unwrap();
        assert_eq!(arch.members, (0..6).collect::<Vec<_>>());
        assert_eq!(arch.bridges, 0);
        let sep = discs[5].0 - discs[0].0;
        assert!((arch.base_separation - sep).abs() < 1e-5, "{arch:?}");
        assert!(sep > 2.5, "the bases stand beside the column");
    }

    #[test]
    fn a_ring_open_at_its_side_holds_no_space() {
        let mut discs = ring(2.5, 6);
        // Without its second disc the ring leaves a gap of a disc: the space runs out.
        discs.remove(1);
        let (p, r) = state(&discs);
        let s = analyse_state(&p, &r, 2.5, 0.0, None, &ArchParams::default());
        assert!(!s.held_open());
        assert_eq!(s.arch, Err(NoArch::Open));
    }

    #[test]
    fn a_gap_narrower_than_the_probe_keeps_the_space_held_and_the_disc_behind_joins_the_arch() {
        // Discs 2 and 3 of a seven-disc ring stand 0.15 apart: the probe (0.24 across)
        // cannot pass, and the disc behind them, touching both, carries the load.
        let mut gaps = vec![0.001; 6];
        gaps[2] = 0.15;
        let mut discs = ring_with_gaps(2.5, &gaps);
        let centre = (0.0, -1.25);
        discs.push(behind(discs[2], discs[3], centre));
        let (p, r) = state(&discs);
        let s = analyse_state(&p, &r, 2.5, 0.0, None, &ArchParams::default());
        assert!(s.held_open());
        let arch = s.arch.unwrap();
        assert_eq!(arch.members, vec![0, 1, 2, 7, 3, 4, 5, 6]);
        assert_eq!((arch.size, arch.bridges), (8, 1));
        // Without the disc behind, the space is still held (the probe cannot pass), but no
        // chain of contacts crosses the gap: no arch.
        let (p, r) = state(&discs[..7]);
        let s = analyse_state(&p, &r, 2.5, 0.0, None, &ArchParams::default());
        assert!(s.held_open());
        assert!(s.arch.is_err(), "{:?}", s.arch);
        // With the gap wider than the probe (0.3) and nothing behind: the space runs out.
        gaps[2] = 0.3;
        let (p, r) = state(&ring_with_gaps(2.5, &gaps));
        let s = analyse_state(&p, &r, 2.5, 0.0, None, &ArchParams::default());
        assert_eq!(s.arch, Err(NoArch::Open));
    }

    #[test]
    fn a_disc_on_the_cap_is_floor_and_a_prop_to_the_crown_rests_the_ring_on_the_tip() {
        let ring7 = ring(2.5, 7);
        let mut discs = ring7.clone();
        // One disc resting on the top of the cap, well below the ring.
        discs.push((0.0, 0.501, 0.5));
        let (p, r) = state(&discs);
        let s = analyse_state(&p, &r, 2.5, 0.0, None, &ArchParams::default());
        assert_eq!(s.floor, vec![7]);
        assert_eq!(s.arch.unwrap().members, (0..7).collect::<Vec<_>>());
        // A second disc on it, sized to touch the crown (disc 3, at x = 0): the packing
        // over the space now rests on the tip.
        let crown = ring7[3];
        let r2 = 0.5 * (crown.1 - 0.5 - 0.001 - 0.501 - 0.5 - 0.001);
        assert!(r2 > 0.1, "room for a prop: {r2}");
        discs.push((0.0, 0.501 + 0.5 + 0.001 + r2, r2));
        let (p, r) = state(&discs);
        let s = analyse_state(&p, &r, 2.5, 0.0, None, &ArchParams::default());
        assert_eq!(
            s.arch,
            Err(NoArch::RestsOnTip),
            "{:?}",
            s.free_space.map(|f| f.boundary)
        );
    }

    #[test]
    fn the_area_under_a_ring_agrees_with_a_grid_four_times_finer() {
        let (p, r) = state(&ring(2.5, 7));
        let coarse = ArchParams::default();
        let fine = ArchParams {
            free_space: FreeSpaceParams {
                grid: 0.005,
                ..coarse.free_space
            },
            ..coarse
        };
        let a = analyse_state(&p, &r, 2.5, 0.0, None, &coarse);
        let b = analyse_state(&p, &r, 2.5, 0.0, None, &fine);
        assert!(
            (a.area() - b.area()).abs() < 0.01 * b.area(),
            "{} {}",
            a.area(),
            b.area()
        );
        assert_eq!(
            sorted(a.free_space.unwrap().lining()),
            sorted(b.free_space.unwrap().lining())
        );
    }
}
