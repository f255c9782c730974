//! Arches over their whole life (SPEC.md, "What is measured", 5): an arch is one object
//! from the state where it forms to the step that breaks it.
//!
//! # Rule
//!
//! The rule of [`crate::analysis::arch`] judges one rest state from its geometry. As the tip
//! moves down under a standing arch, that geometry changes under it although the arch does
//! not: the rays from the lower cap begin to meet the discs leaning beside the column below
//! the arch's ends, a disc or two fall from the walls onto the tip, and a ceiling that was
//! one chain is seen as two discs that do not touch (measured on a full-size `D = 2.5` run:
//! one four-disc arch stood for 55 states, and the snapshot rule accepted it in 9 of them).
//! So an arch is found once and then **carried forward while it still stands**, rather
//! than found again in every state:
//!
//! 1. An arch *forms* at a state in which the snapshot rule finds one while no arch
//!    stands; its members are the ones found there.
//! 2. It *stands* at the next state when its members are still one chain of contacts over
//!    a gap ([`crate::analysis::arch::still_standing`]: consecutive members in contact,
//!    none in the column touching the cap or resting on the tip), and no member moved by
//!    more than [`FALL_TOLERANCE`] over the step. Members may creep and the bases may shift
//!    a little (a few discs rearranging at an end), as a standing arch does under load.
//! 3. Otherwise it *ends* at that step: broken by the avalanche of the step, fully when
//!    every member moved by more than the avalanche threshold `d_g/16`, in part when some
//!    did. If the snapshot rule finds an arch in the state where the old one ended, a new
//!    one forms there.
//! 4. An arch still standing at the last state is *standing at the end*: its lifetime is
//!    cut by the run (censored), and it is counted apart from the broken ones.
//!
//! Carrying the arch keeps its identity, its members and its size over its whole life: the
//! snapshot of a later state may see the same arch with a base disc more or less, which is
//! not a new arch.

use crate::analysis::arch::{classify_arch, still_standing, Arch, ArchParams};
use crate::analysis::avalanche::DEFAULT_AVALANCHE_THRESHOLD;
use serde::{Deserialize, Serialize};

/// Largest displacement of a member over one step, `d_g`, for an arch to count as still
/// standing: a quarter of a small disc. A breaking arch's discs fall into the gap below it
/// (by a disc diameter or more); a standing arch's creep by hundredths, and a base disc
/// pushed aside when a neighbour rearranges moves by about a tenth.
pub const FALL_TOLERANCE: f64 = 0.25;

/// How an arch's life ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ArchEnd {
    /// Broken at `step` (the arch stood at state `step - 1`, not at `step`).
    Broken {
        /// The step whose avalanche broke it.
        step: usize,
        /// `N_A` of that step.
        avalanche_size: u32,
        /// Members that moved by more than the avalanche threshold `d_g/16` over that step
        /// (all of them: a full collapse; fewer: broken in part).
        members_moved: usize,
    },
    /// Still standing at the run's last state (its lifetime is cut by the run).
    Standing,
    /// Lost from view at `step`: the column was not fully observed in that state (an
    /// experiment whose tracker missed discs near it); its lifetime is cut there.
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
    /// The members, as found at formation (left base to right base).
    pub members: Vec<usize>,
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

    /// Whether it was broken (not standing at the end of the run).
    pub fn broken(&self) -> bool {
        matches!(self.end, ArchEnd::Broken { .. })
    }
}

/// The arch standing at one rest state.
#[derive(Debug, Clone, PartialEq)]
pub struct StandingArch {
    /// Id of its life (see [`ArchLife::id`]).
    pub id: usize,
    /// Its members, size and base separation in this state.
    pub arch: Arch,
    /// Rest states since it formed (0 at formation).
    pub age_states: usize,
    /// Tip travel since it formed, `d_g`.
    pub age_travel: f64,
}

/// The arches of one run, followed over its states.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ArchHistory {
    /// The arch standing at each rest state (`None`: none).
    pub states: Vec<Option<StandingArch>>,
    /// Every arch's life, in order of formation.
    pub lives: Vec<ArchLife>,
    /// Whether each state's column was fully observed ([`column_observed`]), so that a
    /// new arch could be looked for there.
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

    /// The life that ended at `step`, if any.
    pub fn ended_at(&self, step: usize) -> Option<&ArchLife> {
        self.lives
            .iter()
            .find(|l| matches!(l.end, ArchEnd::Broken { step: s, .. } if s == step))
    }
}

/// How far beside the intruder's column, `d_g`, every disc must be seen for a new arch to
/// be looked for: an arch's base discs stand within a disc and a half of the column.
pub const OBSERVED_REACH: f64 = 1.5;

/// How high above the tip, `d_g`, every disc must be seen for a new arch to be looked
/// for: arches form right over the tip, and the free space under one reached 3.4 `d_g` of
/// tip travel in the full-size runs before it broke.
pub const OBSERVED_HEIGHT: f64 = 6.0;

/// Whether each state's column is fully observed, so that a new arch can be looked for:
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
            && y <= tip + OBSERVED_HEIGHT.min(params.max_height)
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
/// `avalanche_sizes[k - 1]` the `N_A` of step `k`; states without a tip height are left
/// out. Where discs were not seen (an experiment): a new arch is looked for only in
/// states whose column is fully observed ([`column_observed`]); a standing arch is judged
/// while every one of its members is seen, and is cut ([`ArchEnd::Unobserved`]) at the
/// first state where one is not.
pub fn follow_arches(
    states: &[Vec<[f32; 2]>],
    radii: &[f32],
    width: f64,
    tip_heights: &[f64],
    avalanche_sizes: &[u32],
    params: &ArchParams,
) -> ArchHistory {
    let n = states.len().min(tip_heights.len());
    let observed = column_observed(states, width, tip_heights, params);
    let mut history = ArchHistory::default();
    let run = RunStates {
        states,
        radii,
        width,
        tip_heights,
        params,
    };
    // The arch standing at the previous state: (index into `lives`, arch there).
    let mut standing: Option<(usize, Arch)> = None;
    let seen = |k: usize, i: usize| {
        states[k]
            .get(i)
            .is_some_and(|p| p[0].is_finite() && p[1].is_finite())
    };
    for k in 0..n {
        if let Some((life, arch)) = &standing {
            if !arch.members.iter().all(|&i| seen(k, i)) {
                history.lives[*life].end = ArchEnd::Unobserved { step: k };
                standing = None;
            }
        }
        let found = if observed[k] {
            classify_arch(&states[k], radii, width, tip_heights[k], params).ok()
        } else {
            None
        };
        if let Some((life, arch)) = standing.take() {
            match carry(arch, k, found.as_ref(), &run) {
                Ok(now) => {
                    history.lives[life].last = k;
                    standing = Some((life, now));
                }
                Err(members_moved) => {
                    history.lives[life].end = ArchEnd::Broken {
                        step: k,
                        avalanche_size: avalanche_sizes.get(k - 1).copied().unwrap_or(0),
                        members_moved,
                    };
                }
            }
        }
        if standing.is_none() {
            if let Some(arch) = found.filter(|_| observed[k]) {
                history.lives.push(ArchLife {
                    id: history.lives.len() + 1,
                    formed: k,
                    last: k,
                    members: arch.members.clone(),
                    tip_travel: 0.0,
                    end: ArchEnd::Standing,
                });
                standing = Some((history.lives.len() - 1, arch));
            }
        }
        history.states.push(standing.as_ref().map(|(life, arch)| {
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

/// What the arch rule needs of a run's states.
struct RunStates<'a> {
    states: &'a [Vec<[f32; 2]>],
    radii: &'a [f32],
    width: f64,
    tip_heights: &'a [f64],
    params: &'a ArchParams,
}

/// The arch of state `k - 1` judged at state `k` (rule 2 of the module documentation):
/// still standing, with its base separation there; or broken, with the number of its
/// members that moved by more than the avalanche threshold over the step. `found` is what
/// the snapshot rule finds at `k`.
fn carry(arch: Arch, k: usize, found: Option<&Arch>, run: &RunStates) -> Result<Arch, usize> {
    let moved_by = |tolerance: f64| {
        arch.members
            .iter()
            .filter(|&&i| moved_beyond(&run.states[k - 1], &run.states[k], i, tolerance))
            .count()
    };
    let same_members = found.is_some_and(|f| same_set(&f.members, &arch.members));
    let holds = moved_by(FALL_TOLERANCE) == 0
        && still_standing(
            &arch.members,
            &run.states[k],
            run.radii,
            run.width,
            run.tip_heights[k],
            run.params,
        );
    if holds || same_members {
        Ok(Arch {
            base_separation: base_separation(&arch.members, &run.states[k]),
            ..arch
        })
    } else {
        Err(moved_by(DEFAULT_AVALANCHE_THRESHOLD))
    }
}

/// Whether disc `i` moved by more than `tolerance` between two states (a disc missing
/// from either counts as moved).
fn moved_beyond(before: &[[f32; 2]], after: &[[f32; 2]], i: usize, tolerance: f64) -> bool {
    match (before.get(i), after.get(i)) {
        (Some(a), Some(b)) => {
            let dx = f64::from(b[0]) - f64::from(a[0]);
            let dy = f64::from(b[1]) - f64::from(a[1]);
            let d = (dx * dx + dy * dy).sqrt();
            // A non-finite position counts as moved.
            d.is_nan() || d > tolerance
        }
        _ => true,
    }
}

fn same_set(a: &[usize], b: &[usize]) -> bool {
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    a.sort_unstable();
    b.sort_unstable();
    a == b
}

/// Horizontal distance between the centres of the first and last member.
fn base_separation(members: &[usize], positions: &[[f32; 2]]) -> f64 {
    match (
        members.first().and_then(|&i| positions.get(i)),
        members.last().and_then(|&i| positions.get(i)),
    ) {
        (Some(l), Some(r)) => (f64::from(r[0]) - f64::from(l[0])).abs(),
        _ => f64::NAN,
    }
}

/// For every avalanche with `N_A > large`, whether it ended an arch (fully or in part):
/// `(number of such avalanches, number that ended an arch, number that broke one fully)`.
/// `avalanche_sizes[k - 1]` is the `N_A` of step `k`.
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
            if let ArchEnd::Broken { members_moved, .. } = life.end {
                if members_moved == life.members.len() {
                    full += 1;
                }
            }
        }
    }
    (n, ended, full)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A five-disc arch over a D = 2.5 tip at height `tip`: three discs across the column
    /// whose ends stand on two base discs outside it, which stand on two more.
    fn arch_state(lift: f64) -> (Vec<[f32; 2]>, Vec<f32>) {
        let h = 2.0 + lift;
        let bx = 1.9;
        let by = h - (1.0_f64 - 0.81).sqrt() - 0.001;
        let discs = [
            (-bx, by),
            (-1.0, h),
            (0.0, h + 0.2),
            (1.0, h),
            (bx, by),
            (-bx, by - 1.0),
            (bx, by - 1.0),
        ];
        (
            discs.iter().map(|d| [d.0 as f32, d.1 as f32]).collect(),
            vec![0.5; discs.len()],
        )
    }

    #[test]
    fn a_still_arch_is_carried_while_the_tip_goes_down() {
        let (mut p, mut r) = arch_state(0.0);
        // A disc leaning beside the column, below the arch's left end: far away at first,
        // then in place from state 3 on, where the edge rays meet it before the arch, so
        // that the snapshot rule sees a broken chain. The arch's own members stay put.
        p.push([-20.0, 0.0]);
        r.push(0.5);
        let mut states = vec![p.clone(); 6];
        for s in &mut states[3..] {
            s[7] = [-1.65, 0.4];
        }
        let tips: Vec<f64> = (0..6).map(|k| -0.0625 * k as f64).collect();
        let params = ArchParams::default();
        assert!(classify_arch(&states[3], &r, 2.5, tips[3], &params).is_err());
        let h = follow_arches(&states, &r, 2.5, &tips, &[0; 5], &params);
        assert_eq!(h.lives.len(), 1, "{:?}", h.lives);
        let life = &h.lives[0];
        assert_eq!(
            (life.formed, life.last, life.end),
            (0, 5, ArchEnd::Standing)
        );
        assert!((life.tip_travel - 0.3125).abs() < 1e-12);
        assert!(h
            .states
            .iter()
            .all(|s| s.as_ref().is_some_and(|s| s.id == 1)));
        assert_eq!(h.states[4].as_ref().unwrap().age_states, 4);
    }

    #[test]
    fn an_arch_broken_by_an_avalanche_ends_at_its_step() {
        let (p, r) = arch_state(0.0);
        let mut fallen = p.clone();
        for d in &mut fallen[..5] {
            d[1] -= 1.2;
        }
        let states = vec![p.clone(), p.clone(), fallen.clone(), fallen];
        let tips = [0.0, -0.0625, -0.125, -0.1875];
        let sizes = [0, 300, 0];
        let h = follow_arches(&states, &r, 2.5, &tips, &sizes, &ArchParams::default());
        let life = &h.lives[0];
        assert_eq!(life.lifetime(), 2);
        assert_eq!(
            life.end,
            ArchEnd::Broken {
                step: 2,
                avalanche_size: 300,
                members_moved: 5
            }
        );
        assert!(h.states[2].is_none() || h.states[2].as_ref().unwrap().id == 2);
        assert_eq!(avalanches_ending_arches(&h, &sizes, 100), (1, 1, 1));
        assert_eq!(avalanches_ending_arches(&h, &[0, 0, 300], 100), (1, 0, 0));
    }

    #[test]
    fn an_arch_that_moves_as_a_whole_is_the_same_arch() {
        let (p, r) = arch_state(0.0);
        // Arch and supports 0.2 d_g lower: every member moved, and the snapshot rule finds
        // the same members.
        let (q, _) = arch_state(-0.2);
        let states = vec![p, q];
        let h = follow_arches(&states, &r, 2.5, &[0.0, -0.3], &[5], &ArchParams::default());
        assert_eq!(h.lives.len(), 1);
        assert_eq!(h.lives[0].last, 1);
    }

    #[test]
    fn arches_are_judged_only_where_the_column_is_fully_observed() {
        let (p, r) = arch_state(0.0);
        let mut p = p;
        // A far disc, unseen at state 2: the column stays observed.
        p.push([40.0, 3.0]);
        let mut r = r;
        r.push(0.5);
        let mut states = vec![p.clone(); 5];
        states[2][7] = [f32::NAN, f32::NAN];
        // An arch member unseen at state 3: that state cannot be judged.
        states[3][2] = [f32::NAN, f32::NAN];
        let tips: Vec<f64> = (0..5).map(|k| -0.0625 * k as f64).collect();
        let params = ArchParams::default();
        assert_eq!(
            column_observed(&states, 2.5, &tips, &params),
            vec![true, true, true, false, true]
        );
        let h = follow_arches(&states, &r, 2.5, &tips, &[0; 4], &params);
        assert!(h.states[3].is_none());
        assert_eq!(h.lives[0].end, ArchEnd::Unobserved { step: 3 });
        assert_eq!((h.lives[0].formed, h.lives[0].last), (0, 2));
        // Found again once the column is seen whole: a new life, not the old one.
        assert_eq!(h.lives.len(), 2);
        assert_eq!(h.lives[1].formed, 4);
        // A disc unseen beside the column, not a member: the standing arch is still judged
        // (and stands), though no new arch could have been looked for there.
        let mut states = vec![p.clone(); 3];
        states[1][5] = [f32::NAN, f32::NAN];
        assert_eq!(
            column_observed(&states, 2.5, &tips[..3], &params),
            vec![true, false, true]
        );
        let h = follow_arches(&states, &r, 2.5, &tips[..3], &[0; 2], &params);
        assert_eq!(h.lives.len(), 1);
        assert_eq!((h.lives[0].last, h.lives[0].end), (2, ArchEnd::Standing));
    }
}
