//! Arches over their whole life (SPEC.md, "What is measured", 5): an arch is one object
//! from the state where it forms to the step that breaks it.
//!
//! # Rule
//!
//! Each rest state is judged by the rule of [`crate::analysis::arches::arch`]: its free space
//! above the tip and the arch that holds it open. Then, from state to state:
//!
//! 1. An arch *forms* at a state that has one while none stands.
//! 2. It *collapses* at the step whose avalanche closes its space, fully or in part: discs
//!    now cover at least [`CLOSURE_SHARE`] of the free space of the state before (discs
//!    resting on the tip in both states are left out: they ride on the intruder into the
//!    room it leaves). *Fully* when less than the least area of a free space (0.2
//!    `d_g^2`) of the new state's free space lies where the old one was, *in part*
//!    otherwise. The avalanche of that step is its collapse.
//! 3. Otherwise it *stands*: as the arch the state has, whose discs may differ from the
//!    ones before (the space grows as the tip goes down, a flank disc joins as the tip
//!    passes below it or rolls off with it); or, in a state where no arch is seen (its
//!    space opened through a side channel, say), as it was, while none of its discs moved
//!    by more than [`FALL_TOLERANCE`].
//! 4. It *gives way* when none of these holds: its space did not close, the state has no
//!    arch, and its discs moved. Not a collapse; a new arch may form in that state.
//! 5. An arch standing at the last state is *standing at the end*: its lifetime is cut
//!    by the run. Where discs were not seen (an experiment), a state is judged only when
//!    every disc near the tip was seen ([`column_observed`]); a standing arch is cut
//!    ([`ArchEnd::Unobserved`]) at the first state that cannot be judged, and a space is
//!    never an arch there.
//!
//! Over a step, a standing arch's space loses a few per cent of its area to the discs
//! around it (creep, a flank disc following the tip); a collapse fills most of it
//! (measured on the fixture of `tests/suite/arch_fixture.rs`: at most 3% while the arch stood
//! for 55 states, 10% at the 41-disc avalanche before its end, 69% at the collapse).

use crate::analysis::arches::arch::{analyse_state, Arch, ArchParams, NoArch, StateArch};
use crate::analysis::arches::free_space::Walls;
use crate::analysis::arches::grid::GridMask;
use crate::analysis::avalanches::sizes::DEFAULT_AVALANCHE_THRESHOLD;
use serde::{Deserialize, Serialize};

/// Largest move of an arch's disc over a step, `d_g`, for the arch to stand through a
/// state in which its space did not close but is not seen as held by an arch (it opened
/// through a throat about as wide as the probe, say): a quarter of a small disc. A
/// standing arch's discs creep by hundredths, a disc pushed aside when a neighbour
/// rearranges moves by about a tenth, a breaking arch's discs fall by a disc diameter.
pub const FALL_TOLERANCE: f64 = 0.25;

/// Share of the free space of the state before that discs must cover for that space to
/// have closed: a quarter, far above what a standing arch's space loses over a step and
/// far below what a collapse fills (see the module documentation).
pub const CLOSURE_SHARE: f64 = 0.25;

/// How an arch's life ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ArchEnd {
    /// Collapsed at `step`: the avalanche of that step closed its space (it stood at state
    /// `step - 1`, not at `step`).
    Broken {
        /// The step whose avalanche broke it.
        step: usize,
        /// `N_A` of that step.
        avalanche_size: u32,
        /// Whether no free space is left where its space was (else it closed in part).
        fully: bool,
        /// Its discs (at the state before) that moved by more than the avalanche threshold
        /// `d_g/16` over that step.
        members_moved: usize,
    },
    /// Gave way at `step` without its space closing: the state has no arch and the arch's
    /// discs moved.
    GaveWay {
        /// The first state in which it no longer stands.
        step: usize,
    },
    /// Still standing at the run's last state (its lifetime is cut by the run).
    Standing,
    /// Lost from view at `step`: a disc near the tip was not seen in that state (an
    /// experiment); its lifetime is cut there.
    Unobserved {
        /// The first step whose state could not be judged.
        step: usize,
    },
}

/// One arch from formation to end.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArchLife {
    /// Number of the arch in its run, from 1 in order of formation.
    pub id: usize,
    /// First rest state in which it stands.
    pub formed: usize,
    /// Last rest state in which it stands.
    pub last: usize,
    /// Its discs at formation (left base to right base).
    pub members: Vec<usize>,
    /// Its size at formation, discs.
    pub size_formed: usize,
    /// Its largest size over its life, discs.
    pub size_max: usize,
    /// Its size at its last state, discs.
    pub size_last: usize,
    /// Tip travel over its life, from `formed` to `last`, `d_g`.
    pub tip_travel: f64,
    /// How it ended.
    pub end: ArchEnd,
}

impl ArchLife {
    /// Number of rest states in which it stands.
    pub fn lifetime(&self) -> usize {
        self.last + 1 - self.formed
    }

    /// Whether it collapsed (its space closed in an avalanche).
    pub fn collapsed(&self) -> bool {
        matches!(self.end, ArchEnd::Broken { .. })
    }

    /// The step of its collapse, if it collapsed.
    pub fn collapse_step(&self) -> Option<usize> {
        match self.end {
            ArchEnd::Broken { step, .. } => Some(step),
            _ => None,
        }
    }
}

/// The arch standing at one rest state.
#[derive(Debug, Clone, PartialEq)]
pub struct StandingArch {
    /// Id of its life (see [`ArchLife::id`]).
    pub id: usize,
    /// Its members, size, base separation, rise and span in this state.
    pub arch: Arch,
    /// Rest states since it formed (0 at formation).
    pub age_states: usize,
    /// Tip travel since it formed, `d_g`.
    pub age_travel: f64,
}

/// The free space above the tip of one rest state, as a number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeSpaceRow {
    /// Area, `d_g^2` (0: none; NaN: not judged).
    pub area: f64,
    /// Height of its highest point above the tip, `d_g` (0: none; NaN: not judged).
    pub height: f64,
    /// Whether it is held open.
    pub held_open: bool,
    /// Why the state has no arch, when it has none (`None`: it has one).
    pub no_arch: Option<NoArch>,
}

/// The arches of one run, followed over its states.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ArchHistory {
    /// The arch standing at each rest state (`None`: none).
    pub states: Vec<Option<StandingArch>>,
    /// The free space above the tip at each rest state.
    pub free_space: Vec<FreeSpaceRow>,
    /// Every arch's life, in order of formation.
    pub lives: Vec<ArchLife>,
    /// Whether each state could be judged ([`column_observed`]).
    pub observed: Vec<bool>,
}

impl ArchHistory {
    /// The arch of each state, without its life.
    pub fn arches(&self) -> Vec<Option<Arch>> {
        self.states
            .iter()
            .map(|s| s.as_ref().map(|s| s.arch.clone()))
            .collect()
    }

    /// The life that collapsed at `step`, if any.
    pub fn ended_at(&self, step: usize) -> Option<&ArchLife> {
        self.lives.iter().find(|l| l.collapse_step() == Some(step))
    }

    /// The steps at which an arch collapsed, in order.
    pub fn collapse_steps(&self) -> Vec<usize> {
        let mut s: Vec<usize> = self
            .lives
            .iter()
            .filter_map(|l| l.collapse_step())
            .collect();
        s.sort_unstable();
        s
    }
}

/// How far beside the intruder's column, `d_g`, every disc must be seen for a state to be
/// judged: an arch's base discs stand within a disc and a half of the column.
pub const OBSERVED_REACH: f64 = 1.5;

/// How high above the tip, `d_g`, every disc must be seen for a state to be judged: arches form right over the tip, and the free space under one reached 3.4 `d_g` of
/// tip travel in the full-size runs before it broke.
pub const OBSERVED_HEIGHT: f64 = 6.0;

/// Whether each state can be judged, every disc near the tip seen:
/// no disc whose position is unknown (non-finite) in that state was, where last seen
/// (before, else after), within [`OBSERVED_REACH`] of the column, from the cap's centre
/// up to [`OBSERVED_HEIGHT`] above the tip, unless a disc that is seen now stands within
/// half a `d_g` of that place (a track broken and relabelled, or a neighbour that moved
/// in). Always true for a simulation, whose every disc is known.
pub fn column_observed(
    states: &[Vec<[f32; 2]>],
    width: f64,
    tip_heights: &[f64],
    params: &ArchParams,
) -> Vec<bool> {
    let n = states.len().min(tip_heights.len());
    let known = |p: &[f32; 2]| p[0].is_finite() && p[1].is_finite();
    let discs = states.first().map_or(0, |s| s.len());
    let near_column = |p: [f32; 2], tip: f64| {
        let (x, y) = (f64::from(p[0]), f64::from(p[1]));
        x.abs() <= 0.5 * width + OBSERVED_REACH
            && y >= tip - 0.5 * width - OBSERVED_REACH
            && y <= tip + OBSERVED_HEIGHT.min(params.free_space.max_height)
    };
    let mut observed = vec![true; n];
    for i in 0..discs {
        let seen: Vec<usize> = (0..n)
            .filter(|&k| states[k].get(i).is_some_and(known))
            .collect();
        if seen.len() == n {
            continue;
        }
        for k in (0..n).filter(|k| seen.binary_search(k).is_err()) {
            let nearest = match seen.partition_point(|&j| j < k) {
                0 => seen.first(),
                at => seen.get(at - 1),
            };
            let Some(&j) = nearest else {
                continue;
            };
            let place = states[j][i];
            // A disc seen in its place (a broken track under a new id, or another disc
            // that took the place) leaves nothing unseen there.
            let taken = || {
                states[k].iter().any(|q| {
                    known(q)
                        && (f64::from(q[0]) - f64::from(place[0])).powi(2)
                            + (f64::from(q[1]) - f64::from(place[1])).powi(2)
                            < 0.25
                })
            };
            if near_column(place, tip_heights[k]) && !taken() {
                observed[k] = false;
            }
        }
    }
    observed
}

/// Follows the arches of a run over its rest states (see the module documentation).
/// `states[k]` are the positions of state `k`, `tip_heights[k]` its tip height and
/// `avalanche_sizes[k - 1]` the `N_A` of step `k`; `walls` the cell's, when known. States
/// without a tip height are left out.
pub fn follow_arches(
    states: &[Vec<[f32; 2]>],
    radii: &[f32],
    width: f64,
    tip_heights: &[f64],
    avalanche_sizes: &[u32],
    walls: Option<Walls>,
    params: &ArchParams,
) -> ArchHistory {
    let n = states.len().min(tip_heights.len());
    let observed = column_observed(states, width, tip_heights, params);
    let mut history = ArchHistory::default();
    // The arch standing at the previous state: (index into `lives`, its arch, the free
    // space it held there).
    let mut standing: Option<(usize, Arch, GridMask)> = None;
    // The discs resting on the tip in the state before.
    let mut floor_before: Vec<usize> = Vec::new();
    for k in 0..n {
        let judged = if observed[k] {
            Some(analyse_state(
                &states[k],
                radii,
                width,
                tip_heights[k],
                walls,
                params,
            ))
        } else {
            None
        };
        history.free_space.push(match &judged {
            Some(s) => FreeSpaceRow {
                area: s.area(),
                height: s.height(),
                held_open: s.held_open(),
                no_arch: s.arch.as_ref().err().copied(),
            },
            None => FreeSpaceRow {
                area: f64::NAN,
                height: f64::NAN,
                held_open: false,
                no_arch: None,
            },
        });
        if let Some((life, old, space)) = standing.take() {
            match &judged {
                None => history.lives[life].end = ArchEnd::Unobserved { step: k },
                Some(now) => match carry(
                    &old,
                    &space,
                    now,
                    Before {
                        positions: &states[k - 1],
                        floor: &floor_before,
                    },
                    &states[k],
                    radii,
                    params,
                ) {
                    Carry::Stands(arch, space) => {
                        let l = &mut history.lives[life];
                        l.last = k;
                        l.size_max = l.size_max.max(arch.size);
                        l.size_last = arch.size;
                        standing = Some((life, arch, space));
                    }
                    Carry::Collapsed { fully } => {
                        history.lives[life].end = ArchEnd::Broken {
                            step: k,
                            avalanche_size: avalanche_sizes.get(k - 1).copied().unwrap_or(0),
                            fully,
                            members_moved: old
                                .members
                                .iter()
                                .filter(|&&i| {
                                    moved_beyond(
                                        &states[k - 1],
                                        &states[k],
                                        i,
                                        DEFAULT_AVALANCHE_THRESHOLD,
                                    )
                                })
                                .count(),
                        };
                    }
                    Carry::GaveWay => history.lives[life].end = ArchEnd::GaveWay { step: k },
                },
            }
        }
        floor_before = judged.as_ref().map_or(Vec::new(), |s| s.floor.clone());
        if standing.is_none() {
            if let Some(StateArch {
                free_space: Ok(fs),
                arch: Ok(arch),
                ..
            }) = judged
            {
                history.lives.push(ArchLife {
                    id: history.lives.len() + 1,
                    formed: k,
                    last: k,
                    members: arch.members.clone(),
                    size_formed: arch.size,
                    size_max: arch.size,
                    size_last: arch.size,
                    tip_travel: 0.0,
                    end: ArchEnd::Standing,
                });
                standing = Some((history.lives.len() - 1, arch, fs.covered));
            }
        }
        history
            .states
            .push(standing.as_ref().map(|(life, arch, _)| {
                let l = &history.lives[*life];
                StandingArch {
                    id: l.id,
                    arch: arch.clone(),
                    age_states: k - l.formed,
                    age_travel: tip_heights[l.formed] - tip_heights[k],
                }
            }));
    }
    for l in &mut history.lives {
        l.tip_travel = tip_heights[l.formed] - tip_heights[l.last];
    }
    history.observed = observed;
    history
}

/// The state before a step: its positions and the discs resting on the tip there.
#[derive(Clone, Copy)]
struct Before<'a> {
    positions: &'a [[f32; 2]],
    floor: &'a [usize],
}

/// What became of a standing arch over one step.
enum Carry {
    /// It stands, as this arch over this space.
    Stands(Arch, GridMask),
    /// Its space closed.
    Collapsed { fully: bool },
    /// It no longer holds the space, which did not close.
    GaveWay,
}

/// The arch `old`, which held the free space `space` at the state before, judged at the
/// state `now` (rules 2 to 4 of the module documentation).
fn carry(
    old: &Arch,
    space: &GridMask,
    now: &StateArch,
    before: Before,
    positions: &[[f32; 2]],
    radii: &[f32],
    params: &ArchParams,
) -> Carry {
    // Discs resting on the tip in both states ride on it; a disc that fell onto the tip
    // fills the space.
    let mut resting = vec![false; radii.len()];
    for &i in now.floor.iter().filter(|i| before.floor.contains(i)) {
        if let Some(f) = resting.get_mut(i) {
            *f = true;
        }
    }
    let area = space.area();
    if filled_area(space, positions, radii, &resting) >= CLOSURE_SHARE * area {
        let left = match &now.free_space {
            Ok(fs) => {
                fs.covered.points().filter(|&p| space.contains(p)).count() as f64
                    * fs.covered.h
                    * fs.covered.h
            }
            Err(_) => 0.0,
        };
        return Carry::Collapsed {
            fully: left < params.free_space.min_area,
        };
    }
    match now {
        StateArch {
            free_space: Ok(fs),
            arch: Ok(arch),
            ..
        } => Carry::Stands(arch.clone(), fs.covered.clone()),
        // Not seen as an arch here, though its space did not close: it stands while its
        // discs stay in place (its space opened through a side channel, say).
        _ if old
            .members
            .iter()
            .all(|&i| !moved_beyond(before.positions, positions, i, FALL_TOLERANCE)) =>
        {
            Carry::Stands(old.clone(), space.clone())
        }
        _ => Carry::GaveWay,
    }
}

/// The area of the points of `space` that discs of `positions` now cover, `d_g^2`, leaving
/// out the discs flagged in `skip` (those resting on the tip: they ride on the intruder
/// down into the room it leaves, and are the space's floor).
pub fn filled_area(space: &GridMask, positions: &[[f32; 2]], radii: &[f32], skip: &[bool]) -> f64 {
    let mut filled = vec![false; space.inside.len()];
    let (x1, y1) = (
        space.x0 + space.nx as f64 * space.h,
        space.y0 + space.ny as f64 * space.h,
    );
    for (i, (q, &r)) in positions.iter().zip(radii).enumerate() {
        let (cx, cy, r) = (f64::from(q[0]), f64::from(q[1]), f64::from(r));
        if skip.get(i).copied().unwrap_or(false)
            || !(cx.is_finite() && cy.is_finite() && r.is_finite() && r > 0.0)
            || cx + r < space.x0
            || cx - r > x1
            || cy + r < space.y0
            || cy - r > y1
        {
            continue;
        }
        let i0 = ((cx - r - space.x0) / space.h).floor().max(0.0) as usize;
        let i1 = (((cx + r - space.x0) / space.h).ceil().max(0.0) as usize).min(space.nx);
        let j0 = ((cy - r - space.y0) / space.h).floor().max(0.0) as usize;
        let j1 = (((cy + r - space.y0) / space.h).ceil().max(0.0) as usize).min(space.ny);
        for j in j0..j1 {
            for i in i0..i1 {
                let at = j * space.nx + i;
                if space.inside[at] && !filled[at] {
                    let p = space.centre(i, j);
                    if (p[0] - cx).powi(2) + (p[1] - cy).powi(2) < r * r {
                        filled[at] = true;
                    }
                }
            }
        }
    }
    filled.iter().filter(|&&f| f).count() as f64 * space.h * space.h
}

/// Whether disc `i` moved by more than `tolerance` between two states (a disc missing
/// from either counts as moved).
fn moved_beyond(before: &[[f32; 2]], after: &[[f32; 2]], i: usize, tolerance: f64) -> bool {
    match (before.get(i), after.get(i)) {
        (Some(a), Some(b)) => {
            let dx = f64::from(b[0]) - f64::from(a[0]);
            let dy = f64::from(b[1]) - f64::from(a[1]);
            let d = (dx * dx + dy * dy).sqrt();
            d.is_nan() || d > tolerance
        }
        _ => true,
    }
}

/// For every avalanche with `N_A > large`, whether it collapsed an arch (its space closed,
/// fully or in part): `(number of such avalanches, number at a collapse, number at a full
/// collapse)`. `avalanche_sizes[k - 1]` is the `N_A` of step `k`.
pub fn avalanches_ending_arches(
    history: &ArchHistory,
    avalanche_sizes: &[u32],
    large: u32,
) -> (usize, usize, usize) {
    let (mut n, mut ended, mut full) = (0, 0, 0);
    for (i, &size) in avalanche_sizes.iter().enumerate() {
        if size <= large {
            continue;
        }
        n += 1;
        if let Some(life) = history.ended_at(i + 1) {
            ended += 1;
            if matches!(life.end, ArchEnd::Broken { fully: true, .. }) {
                full += 1;
            }
        }
    }
    (n, ended, full)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::arches::arch::tests::{ring, state};

    /// The ring of six discs over a D = 2.5 tip, with a roof of discs resting on it.
    fn ring_state() -> (Vec<[f32; 2]>, Vec<f32>) {
        state(&ring(2.5, 6))
    }

    #[test]
    fn a_still_arch_is_followed_while_the_tip_goes_down_and_collapses_when_its_space_closes() {
        let (p, r) = ring_state();
        let mut fallen = p.clone();
        // The crown discs fall 0.4 into the space.
        for q in &mut fallen[2..4] {
            q[1] -= 0.4;
        }
        let states = vec![p.clone(), p.clone(), p.clone(), fallen];
        let tips = [0.0, -0.0625, -0.125, -0.1875];
        let sizes = [0, 0, 300];
        let params = ArchParams::default();
        let h = follow_arches(&states, &r, 2.5, &tips, &sizes, None, &params);
        // The sunken ring still holds a smaller space: a new arch forms in it.
        assert_eq!(h.lives.len(), 2, "{:?}", h.lives);
        assert_eq!(h.lives[1].formed, 3);
        let life = &h.lives[0];
        assert_eq!((life.formed, life.last), (0, 2));
        assert!(
            matches!(
                life.end,
                ArchEnd::Broken {
                    step: 3,
                    avalanche_size: 300,
                    members_moved: 2,
                    ..
                }
            ),
            "{life:?}"
        );
        assert!((life.tip_travel - 0.125).abs() < 1e-12);
        // The space grows as the tip goes down under the standing ring.
        assert!(h.free_space[2].area > h.free_space[0].area + 0.1);
        assert_eq!(h.states[2].as_ref().unwrap().age_states, 2);
        assert_eq!(avalanches_ending_arches(&h, &sizes, 100), (1, 1, 0));
        assert_eq!(h.collapse_steps(), vec![3]);
    }

    #[test]
    fn a_space_filled_whole_is_a_full_collapse() {
        let (p, r) = ring_state();
        // Every ring disc falls onto the tip: packed over the cap, no free space left.
        let tip = crate::analysis::arches::free_space::Tip {
            width: 2.5,
            tip_y: -0.0625,
        };
        let mut fallen: Vec<[f32; 2]> = Vec::new();
        for k in 0..6 {
            let a = std::f64::consts::PI * (0.1 + 0.8 * k as f64 / 5.0);
            let c = tip.cap_centre();
            let rr = 1.25 + 0.5 + 0.001;
            fallen.push([(c[0] - rr * a.cos()) as f32, (c[1] + rr * a.sin()) as f32]);
        }
        let states = vec![p, fallen];
        let h = follow_arches(
            &states,
            &r,
            2.5,
            &[0.0, -0.0625],
            &[500],
            None,
            &ArchParams::default(),
        );
        assert!(
            matches!(
                h.lives[0].end,
                ArchEnd::Broken {
                    fully: true,
                    step: 1,
                    ..
                }
            ),
            "{:?} {:?}",
            h.lives[0],
            h.free_space[1]
        );
    }

    #[test]
    fn arches_are_judged_only_where_the_tip_was_fully_seen() {
        let (mut p, mut r) = ring_state();
        p.push([40.0, 3.0]);
        r.push(0.5);
        let far = p.len() - 1;
        let mut states = vec![p.clone(); 5];
        // A far disc unseen at state 2: judged. A ring disc unseen at state 3: not judged.
        states[2][far] = [f32::NAN, f32::NAN];
        states[3][2] = [f32::NAN, f32::NAN];
        let tips: Vec<f64> = (0..5).map(|k| -0.0625 * k as f64).collect();
        let params = ArchParams::default();
        assert_eq!(
            column_observed(&states, 2.5, &tips, &params),
            vec![true, true, true, false, true]
        );
        let h = follow_arches(&states, &r, 2.5, &tips, &[0; 4], None, &params);
        assert!(h.states[3].is_none());
        assert!(h.free_space[3].area.is_nan());
        assert_eq!(h.lives[0].end, ArchEnd::Unobserved { step: 3 });
        assert_eq!((h.lives[0].formed, h.lives[0].last), (0, 2));
        // Found again once every disc near the tip is seen: a new life.
        assert_eq!(h.lives.len(), 2);
        assert_eq!(h.lives[1].formed, 4);
    }
}
