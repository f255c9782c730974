//! The rule of rest, the project's (`solver.sleep_velocity`, `solver.sleep_time`): a
//! quasistatic step is over when every disc and lid has been still for the sleep time,
//! still meaning that its fastest point — the centre's speed plus `|omega| r` for a disc,
//! the centre's speed for a lid — is slower than the sleep velocity. A step that does not
//! come to rest within its bound of simulated time is unsettled, and said so.
//!
//! Every body still for the sleep time is the same as the fastest point of the whole pile
//! slower than the sleep velocity for the sleep time without a break, so one clock over
//! the pile's fastest point is kept. Nothing is frozen: unlike rapier, which puts each
//! still body to sleep on its own and stops it, the engine keeps integrating every body
//! until the whole pile is still at once.

use super::stepper::{StepReport, System};

/// The rule of rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestRule {
    /// Speed below which a body's every point must stay, `d_g`/s.
    pub sleep_velocity: f64,
    /// Time for which it must stay below, s.
    pub sleep_time: f64,
}

/// How a settling to rest ended, and what the solver did on the way.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Settling {
    /// Time steps taken.
    pub time_steps: usize,
    /// Whether the rule of rest was met (else the bound was reached).
    pub settled: bool,
    /// Simulated time, s.
    pub sim_time: f64,
    /// Largest centre speed of a disc or lid on the last time step, `d_g`/s.
    pub rest_speed: f64,
    /// Gauss–Seidel sweeps over all time steps.
    pub iterations: usize,
    /// Most sweeps of one time step.
    pub max_iterations: usize,
    /// Time steps whose impulses did not converge within the sweep bound.
    pub unconverged: usize,
    /// Active contacts summed over the time steps (divide by `time_steps` for the mean).
    pub active_contacts: usize,
    /// Time steps on which the gap correction moved the bodies.
    pub projections: usize,
    /// Largest overlap the gap correction met, `d_g`.
    pub max_projected_overlap: f64,
}

/// One row of `contact_dynamics.csv`: what the solver did to reach rest state `step`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SolverRow {
    /// Index of the rest state.
    pub step: usize,
    /// Time steps taken.
    pub time_steps: usize,
    /// Gauss–Seidel sweeps over all time steps.
    pub iterations: usize,
    /// Mean sweeps per time step.
    pub mean_iterations: f64,
    /// Most sweeps of one time step.
    pub max_iterations: usize,
    /// Time steps whose impulses did not converge within `max_iterations`.
    pub unconverged: usize,
    /// Mean number of contacts in the contact problem per time step.
    pub mean_active_contacts: f64,
    /// Force-carrying contacts at rest.
    pub contacts_at_rest: usize,
    /// Time steps on which the gap correction moved bodies.
    pub projections: usize,
    /// Largest overlap the gap correction met, `d_g`.
    pub max_projected_overlap: f64,
    /// Wall time per time step, s.
    pub wall_time_per_time_step: f64,
}

impl Settling {
    fn add(&mut self, r: &StepReport) {
        self.time_steps += 1;
        self.iterations += r.solve.iterations;
        self.max_iterations = self.max_iterations.max(r.solve.iterations);
        self.unconverged += usize::from(!r.solve.converged);
        self.active_contacts += r.active;
        if r.projection.sweeps > 0 {
            self.projections += 1;
            self.max_projected_overlap =
                self.max_projected_overlap.max(r.projection.overlap_before);
        }
    }
}

/// The fastest point of any disc or lid, and the speed of the fastest centre, `d_g`/s.
pub fn fastest(system: &System) -> (Fastest, f64) {
    let b = &system.bodies;
    let mut point = Fastest::default();
    let mut centre = 0.0f64;
    for s in 0..b.first_imposed() {
        let [vx, vy, _] = b.vel[s];
        centre = centre.max((vx * vx + vy * vy).sqrt());
        let speed = b.fastest_point_speed(s);
        if speed > point.speed {
            point = Fastest {
                speed,
                centre: [b.pos[s][0], b.pos[s][1]],
                lid: s >= b.discs,
            };
        }
    }
    (point, centre)
}

/// The fastest point of the pile after a time step: what keeps it from rest.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Fastest {
    /// Its speed, `d_g`/s (0 for a pile at rest to the last digit).
    pub speed: f64,
    /// The centre of its disc or lid, `d_g`.
    pub centre: [f64; 2],
    /// Whether its body is a lid (else a disc).
    pub lid: bool,
}

/// A settling to rest under way: the time steps taken, the stillness so far and the bound.
/// It can be saved between two time steps and taken up again, to the same end.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Settler {
    max_steps: usize,
    needed: usize,
    still: usize,
    settling: Settling,
}

impl Settler {
    /// A settling of a system of time step `h` under `rule`, for at most `max_time` of
    /// simulated time (at least one time step: an order to an imposed body is carried out by
    /// the next).
    pub fn new(h: f64, rule: RestRule, max_time: f64) -> Settler {
        Settler {
            max_steps: (max_time / h).ceil().max(1.0) as usize,
            // Whole steps of stillness make the sleep time; the half step absorbs rounding.
            needed: ((rule.sleep_time / h) - 0.5).ceil().max(1.0) as usize,
            still: 0,
            settling: Settling::default(),
        }
    }

    /// The settling so far.
    pub fn so_far(&self) -> &Settling {
        &self.settling
    }

    /// Steps `system` once under `rule`; the settling when it is over (at rest, or at the
    /// bound). `on_step(report, fastest)` is called after the time step (for progress).
    pub fn advance(
        &mut self,
        system: &mut System,
        rule: RestRule,
        on_step: &mut impl FnMut(&StepReport, Fastest),
    ) -> Option<Settling> {
        let s = &mut self.settling;
        let report = system.step();
        s.add(&report);
        let (point, centre) = fastest(system);
        on_step(&report, point);
        s.rest_speed = centre;
        if point.speed < rule.sleep_velocity {
            self.still += 1;
        } else {
            self.still = 0;
        }
        if self.still >= self.needed {
            s.settled = true;
        }
        if s.settled || s.time_steps >= self.max_steps {
            s.sim_time = s.time_steps as f64 * system.dt();
            return Some(*s);
        }
        None
    }
}

/// Steps `system` until the rule of rest holds, or `max_time` of simulated time has
/// passed; at least one time step (an order to an imposed body is carried out by the
/// next). `on_step(report)` is called after each time step (for progress).
pub fn settle(
    system: &mut System,
    rule: RestRule,
    max_time: f64,
    mut on_step: impl FnMut(&StepReport),
) -> Settling {
    let mut settler = Settler::new(system.dt(), rule, max_time);
    let mut on_step = |r: &StepReport, _: Fastest| on_step(r);
    loop {
        if let Some(done) = settler.advance(system, rule, &mut on_step) {
            return done;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::bodies::{Bodies, Shape};
    use super::super::settings::Settings;
    use super::*;

    #[test]
    fn a_falling_disc_rests_only_after_landing_and_staying_still() {
        let mut b = Bodies::new();
        b.add_disc([0.0, 1.0], 0.5, 1.0, true, 0.1, 0);
        b.add_imposed([0.0, -1.0], Shape::Box { half: [5.0, 1.0] }, 0.1, -1);
        let settings = Settings::default();
        let mut system = System::new(b, [0.0, -crate::input::scene::GRAVITY], &settings);
        let rule = RestRule {
            sleep_velocity: 2.0,
            sleep_time: 0.005,
        };
        let s = settle(&mut system, rule, 1.0, |_| {});
        assert!(s.settled, "{s:?}");
        // The fall of half a d_g takes sqrt(2 * 0.5 / g) = 20.2 ms; then 5 ms of rest.
        let fall = (2.0 * 0.5 / crate::input::scene::GRAVITY).sqrt();
        assert!(
            s.sim_time > fall + 0.005 - 1e-3 && s.sim_time < fall + 0.005 + 2e-3,
            "{s:?}"
        );
        // It lands on the floor, sunk by at most the overlap the landing makes, which the
        // slop leaves alone: the gap closed on the last time step before the contact is
        // active (up to half a step at the landing speed), and half a step more on the one
        // that stops it.
        let landing = settings.dt * (2.0 * 0.5 * crate::input::scene::GRAVITY).sqrt();
        let sunk = 0.5 - system.bodies.pos[0][1];
        assert!(
            (0.0..=landing * 1.01).contains(&sunk) && sunk < settings.overlap_slop,
            "{:?}: sunk {sunk} against the landing's {landing}",
            system.bodies.pos
        );
        // Too short a bound: unsettled.
        let mut b = Bodies::new();
        b.add_disc([0.0, 1.0], 0.5, 1.0, true, 0.1, 0);
        let mut falling = System::new(b, [0.0, -crate::input::scene::GRAVITY], &settings);
        let s = settle(&mut falling, rule, 0.01, |_| {});
        assert!(!s.settled && s.time_steps == 100, "{s:?}");
    }
}
