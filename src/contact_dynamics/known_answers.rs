//! Known answers of rigid contact dynamics, each of which the engine must reproduce: a
//! block on an incline below and above `atan(mu)`, a disc rolling or sliding down it, a
//! column of discs carrying the weight above each contact, a frictionless pile whose floor
//! carries all its weight, Janssen's saturation in a narrow column with wall friction, lids
//! that move vertically only, a kinematic bar dragging a disc by friction, and determinism.

use super::bodies::{Bodies, Shape};
use super::rest::{settle, RestRule};
use super::settings::Settings;
use super::stepper::System;

const G: f64 = crate::input::scene::GRAVITY;

/// A pseudo-random stream in [0, 1), for deterministic arrangements.
struct Stream(u64);

impl Stream {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A disc of radius `r` of unit areal density.
fn disc_mass(r: f64) -> f64 {
    std::f64::consts::PI * r * r
}

/// A floor whose top is `y = 0`, `2 half_width` wide, with surface friction `mu`.
fn add_floor(b: &mut Bodies, half_width: f64, mu: f64) -> usize {
    b.add_imposed(
        [0.0, -1.0],
        Shape::Box {
            half: [half_width, 1.0],
        },
        mu,
        -1,
    )
}

/// The force on slot `s` from all its contacts of the last time step, `[f_x, f_y]`.
fn force_on(system: &System, s: usize) -> [f64; 2] {
    let h = system.dt();
    let mut f = [0.0; 2];
    for c in system.contact_impulses() {
        let [nx, ny] = c.normal;
        let p = [
            c.impulse[0] * nx - c.impulse[1] * ny,
            c.impulse[0] * ny + c.impulse[1] * nx,
        ];
        let sign = if c.b == s {
            1.0
        } else if c.a == s {
            -1.0
        } else {
            0.0
        };
        f[0] += sign * p[0] / h;
        f[1] += sign * p[1] / h;
    }
    f
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

/// A block (a disc whose rotation is locked) on a plane inclined by `angle`, the contact's
/// friction `mu`: below `atan(mu)` it stays where it is and its contact holds gravity
/// exactly; above, it slides with acceleration `g (sin a - mu cos a)`.
#[test]
fn a_block_on_an_incline_holds_below_atan_mu_and_slides_above() {
    let mu = 0.3;
    for angle in [0.25f64, 0.35] {
        let mut b = Bodies::new();
        let m = disc_mass(0.5);
        b.add_disc([0.0, 0.5], 0.5, m, false, mu, 0);
        let floor = add_floor(&mut b, 100.0, mu);
        let gravity = [G * angle.sin(), -G * angle.cos()];
        let mut system = System::new(b, gravity, &Settings::default());
        let steps = 200;
        for _ in 0..steps {
            system.step();
        }
        let v = system.bodies.vel[0];
        let f = force_on(&system, floor);
        eprintln!(
            "incline {angle} rad (tan {:.3}, mu {mu}): friction / (m g sin a) = {:.15}, \
             normal / (m g cos a) = {:.15}, v = {:?}",
            angle.tan(),
            f[0] / (m * G * angle.sin()),
            -f[1] / (m * G * angle.cos()),
            v
        );
        assert!(close(-f[1], m * G * angle.cos(), 1e-12), "{f:?}");
        if angle.tan() < mu {
            assert_eq!(system.bodies.pos[0], [0.0, 0.5], "angle {angle}");
            assert!(v[0].abs() < 1e-12 && v[1].abs() < 1e-12, "{v:?}");
            // The friction holds the pull of gravity along the plane, exactly.
            assert!(close(f[0], m * G * angle.sin(), 1e-12), "{f:?}");
        } else {
            let a = G * (angle.sin() - mu * angle.cos());
            let t = steps as f64 * system.dt();
            assert!(close(v[0], a * t, 1e-12), "{v:?} against {}", a * t);
            assert!(v[1].abs() < 1e-12, "{v:?}");
            assert!(close(f[0], mu * m * G * angle.cos(), 1e-12), "{f:?}");
        }
    }
}

/// A free disc on the incline rolls without slipping, with acceleration `2/3 g sin a`,
/// while `tan a < 3 mu`; beyond, it slides and spins up, `g (sin a - mu cos a)` and
/// `2 mu g cos a / r`.
#[test]
fn a_disc_on_an_incline_rolls_below_atan_3mu_and_slides_above() {
    let angle = 0.35f64;
    let r = 0.5;
    for mu in [0.3, 0.1] {
        let mut b = Bodies::new();
        b.add_disc([0.0, r], r, disc_mass(r), true, mu, 0);
        add_floor(&mut b, 100.0, mu);
        let mut system = System::new(b, [G * angle.sin(), -G * angle.cos()], &Settings::default());
        let steps = 100;
        for _ in 0..steps {
            system.step();
        }
        let t = steps as f64 * system.dt();
        let [vx, vy, w] = system.bodies.vel[0];
        assert!(vy.abs() < 1e-12, "{vy}");
        if angle.tan() < 3.0 * mu {
            assert!(close(vx, 2.0 / 3.0 * G * angle.sin() * t, 1e-9), "{vx}");
            // Rolling: the contact point does not slip.
            assert!((vx + w * r).abs() < 1e-9 * vx, "{vx} {w}");
        } else {
            assert!(
                close(vx, G * (angle.sin() - mu * angle.cos()) * t, 1e-9),
                "{vx}"
            );
            assert!(close(-w, 2.0 * mu * G * angle.cos() / r * t, 1e-9), "{w}");
        }
    }
}

/// A column of equal discs standing on the floor: each contact carries the weight of the
/// discs above it.
#[test]
fn each_contact_of_a_column_carries_the_weight_above_it() {
    let n = 20;
    let r = 0.5;
    let m = disc_mass(r);
    let mut b = Bodies::new();
    for k in 0..n {
        b.add_disc([0.0, r + 2.0 * r * k as f64], r, m, true, 0.13, k as i32);
    }
    add_floor(&mut b, 10.0, 0.13);
    // Gauss-Seidel's error is its last sweep's change over its spectral gap, which closes as
    // 1/n^2 along a chain: a tight tolerance, so that the loads are exact to 1e-6.
    let settings = Settings {
        tolerance: 1e-9,
        max_iterations: 100_000,
        ..Settings::default()
    };
    let mut system = System::new(b, [0.0, -G], &settings);
    let s = settle(&mut system, STILL, 2.0, |_| {});
    assert!(s.settled, "{s:?}");
    let h = system.dt();
    let contacts: Vec<_> = system.contact_impulses().collect();
    assert_eq!(contacts.len(), n);
    let worst = contacts
        .iter()
        .map(|c| {
            let k = if c.b == n { 0 } else { c.b };
            (c.impulse[0] / h / ((n - k) as f64 * m * G) - 1.0).abs()
        })
        .fold(0.0, f64::max);
    eprintln!("column of {n}: largest relative error of a contact's load {worst:.2e}, {s:?}");
    for c in contacts {
        // Disc k's contact below it carries discs k .. n-1.
        let k = if c.b == n { 0 } else { c.b };
        let load = (n - k) as f64 * m * G;
        assert!(
            close(c.impulse[0] / h, load, 1e-6),
            "{k}: {:?} against {load}",
            c
        );
        assert_eq!(c.impulse[1], 0.0);
    }
}

/// Discs rained into a box of width `2 half_width`: `count` discs of radius 0.5 and 0.625
/// at random, in loose rows from the floor up, with surface friction `mu_discs` and
/// `mu_walls` on the floor and walls. Returns the system and the slots of the floor and
/// the two walls.
fn rained(
    count: usize,
    half_width: f64,
    mu_discs: f64,
    mu_walls: f64,
    seed: u64,
    settings: &Settings,
) -> (System, [usize; 3]) {
    let mut s = Stream(seed);
    let mut b = Bodies::new();
    let (mut x, mut y) = (-half_width, 0.7);
    for k in 0..count {
        let r = if s.next() < 0.6 { 0.5 } else { 0.625 };
        if x + 2.0 * r + 0.05 > half_width {
            x = -half_width;
            y += 1.4;
        }
        let cx = x + r + 0.01 + 0.04 * s.next();
        b.add_disc(
            [cx, y + 0.05 * s.next()],
            r,
            disc_mass(r),
            true,
            mu_discs,
            k as i32,
        );
        x = cx + r;
    }
    let floor = add_floor(&mut b, half_width + 1.0, mu_walls);
    let wall = Shape::Box { half: [0.5, 100.0] };
    let left = b.add_imposed([-half_width - 0.5, 99.0], wall, mu_walls, -2);
    let right = b.add_imposed([half_width + 0.5, 99.0], wall, mu_walls, -3);
    (System::new(b, [0.0, -G], settings), [floor, left, right])
}

/// A tight rule of rest, so that at rest the forces balance the weight closely.
const STILL: RestRule = RestRule {
    sleep_velocity: 0.05,
    sleep_time: 0.01,
};

fn total_weight(system: &System) -> f64 {
    (0..system.bodies.discs)
        .map(|s| system.bodies.mass_y(s) * G)
        .sum()
}

/// A frictionless pile at rest in a box: the floor carries the whole weight, the walls
/// none of it.
#[test]
fn the_floor_of_a_frictionless_pile_carries_its_weight() {
    let (mut system, [floor, left, right]) = rained(80, 4.0, 0.0, 0.0, 3, &Settings::default());
    let s = settle(&mut system, STILL, 5.0, |_| {});
    assert!(s.settled, "{s:?}");
    let w = total_weight(&system);
    let f = force_on(&system, floor);
    eprintln!(
        "frictionless pile: floor / weight = {:.8}, walls' vertical / weight = {:.1e}",
        -f[1] / w,
        (force_on(&system, left)[1] + force_on(&system, right)[1]) / w
    );
    assert!(close(-f[1], w, 1e-3), "floor {f:?} against {w}");
    for wall in [left, right] {
        assert!(force_on(&system, wall)[1].abs() < 1e-9 * w);
    }
}

/// The column of [`rained`] discs, let down by a tenth of a grain onto its walls' friction
/// and at rest again: its height (floor to the top disc) and the share of the weight above
/// each of `cuts` (fractions of the height; 0 is the floor) that is carried across that line,
/// the weight above it less what the walls hold above it.
fn janssen_column(count: usize, half_width: f64, cuts: &[f64]) -> (f64, Vec<f64>) {
    // The column's slide down its walls when the floor is let down is a tenth of a grain,
    // and how much of the walls' friction it mobilises depends on how the column shortens
    // meanwhile: overlaps of the default slop (0.005) left by the landings along 47 d_g of
    // column take up half of it. So the gap correction keeps the column rigid to 1e-4, as
    // when the test was set up (docs/contact-dynamics.md, "Known answers").
    let settings = Settings {
        overlap_slop: 1e-4,
        projection_sweeps: 50,
        ..Settings::default()
    };
    let (mut system, [floor, left, right]) = rained(count, half_width, 0.5, 0.5, 11, &settings);
    assert!(settle(&mut system, STILL, 5.0, |_| {}).settled, "{count}");
    system.bodies.set_velocity(floor, [0.0, -2.0]);
    for _ in 0..500 {
        system.step();
    }
    system.bodies.set_velocity(floor, [0.0, 0.0]);
    assert!(
        settle(&mut system, STILL, 5.0, |_| {}).settled,
        "{count}, let down"
    );
    let b = &system.bodies;
    let w = total_weight(&system);
    let on_floor = -force_on(&system, floor)[1];
    let on_walls = -force_on(&system, left)[1] - force_on(&system, right)[1];
    assert!(
        close(on_floor + on_walls, w, 1e-3),
        "{count}: {on_floor} + {on_walls} against {w}"
    );
    let bottom = b.pos[floor][1] + 1.0;
    let top = (0..b.discs)
        .map(|s| b.pos[s][1] + b.radius[s])
        .fold(f64::NEG_INFINITY, f64::max);
    let h = system.dt();
    let shares = cuts
        .iter()
        .map(|&f| {
            if f == 0.0 {
                return on_floor / w;
            }
            let y = bottom + f * (top - bottom);
            let above: f64 = (0..b.discs)
                .filter(|&s| b.pos[s][1] > y)
                .map(|s| b.mass_y(s) * G)
                .sum();
            // The walls' vertical force on the discs above the line.
            let walls: f64 = system
                .contact_impulses()
                .filter(|c| (c.b == left || c.b == right) && b.pos[c.a][1] > y)
                .map(|c| -(c.impulse[0] * c.normal[1] + c.impulse[1] * c.normal[0]) / h)
                .sum();
            (above - walls) / above
        })
        .collect();
    (top - bottom, shares)
}

/// Janssen's share of the weight above depth `z` carried across it, with screening length
/// `lambda`: `lambda/z (1 - exp(-z/lambda))`.
fn janssen_share(z: f64, lambda: f64) -> f64 {
    lambda / z * (1.0 - (-z / lambda).exp())
}

/// Janssen: in a column with wall friction mobilised upward, the walls carry a share of
/// the weight that grows with depth, `F(z)/W(z) = lambda/z (1 - exp(-z/lambda))`, so the
/// floor's load saturates as the column grows. Two columns 8 `d_g` wide, of 150 and 300
/// discs (`mu = 0.5`): the screening length `lambda` fitted to the taller one's floor load
/// predicts the share carried across its mid-line and both of the shorter one's, and floor
/// and walls together carry the whole weight. Janssen's analysis takes the wall friction
/// at its limit, which a rained column need not reach (its wall loads depend on how it came
/// to rest: rained 8 wide, 150 discs put 1.14 of their weight on the floor, the walls
/// pulling down), so after the deposit the floor is let down by a tenth of a grain and the
/// column slides onto its walls' friction, as a silo's fill does.
#[test]
fn a_column_with_wall_friction_saturates_as_janssen_says() {
    let cuts = [0.0, 0.5];
    let (tall_h, tall) = janssen_column(300, 4.0, &cuts);
    let (short_h, short) = janssen_column(150, 4.0, &cuts);
    // The share of the floor rises with lambda: bisection.
    let (mut lo, mut hi) = (0.1f64, 1e4f64);
    for _ in 0..200 {
        let mid = (lo * hi).sqrt();
        if janssen_share(tall_h, mid) < tall[0] {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let lambda = lo;
    let predicted = [
        janssen_share(tall_h / 2.0, lambda),
        janssen_share(short_h, lambda),
        janssen_share(short_h / 2.0, lambda),
    ];
    let measured = [tall[1], short[0], short[1]];
    eprintln!(
        "Janssen, 8 d_g wide: 300 discs ({tall_h:.1} tall) floor {:.4}, mid-line {:.4}; 150 \
         discs ({short_h:.1} tall) floor {:.4}, mid-line {:.4}; lambda = {lambda:.1} d_g \
         (K = {:.3}) predicts {predicted:.4?}",
        tall[0],
        tall[1],
        short[0],
        short[1],
        8.0 / (2.0 * 0.5 * lambda)
    );
    // Hydrostatic: every share 1; the walls carry a good part of the taller column.
    assert!(tall[0] < 0.7, "{tall:?}");
    assert!(
        short[0] > tall[0] && tall[1] > tall[0],
        "{short:?} {tall:?}"
    );
    for (p, m) in predicted.iter().zip(measured) {
        assert!(
            (p - m).abs() < 0.1,
            "Janssen {predicted:?} against {measured:?}"
        );
    }
}

/// A lid resting on discs, one of them under its corner: the lid moves vertically only,
/// and at rest its contacts carry its weight.
#[test]
fn a_lid_moves_vertically_only_and_its_contacts_carry_its_weight() {
    let mut b = Bodies::new();
    let r = 0.5;
    // Two discs under the lid and one under its right corner, pushing it sideways.
    for (k, x) in [-1.5, 0.0, 2.1].into_iter().enumerate() {
        b.add_disc([x, r], r, disc_mass(r), true, 0.3, k as i32);
    }
    let lid_mass = 5.0;
    let lid = b.add_lid([0.0, 2.0 * r + 0.5 + 0.01], [2.0, 0.5], lid_mass, 0.3, -5);
    add_floor(&mut b, 10.0, 0.3);
    let x0 = b.pos[lid][0];
    let mut system = System::new(b, [0.0, -G], &Settings::default());
    let s = settle(&mut system, STILL, 2.0, |_| {});
    assert!(s.settled, "{s:?}");
    assert_eq!(system.bodies.pos[lid][0], x0);
    assert_eq!(system.bodies.vel[lid][0], 0.0);
    assert!(
        system.bodies.pos[lid][1] < 2.0 * r + 0.5 + 0.01,
        "it came down"
    );
    let f = force_on(&system, lid);
    assert!(close(f[1], lid_mass * G, 1e-3), "{f:?}");
}

/// A disc pressed against the side of a kinematic bar moving down at speed `V`: friction
/// drags it, and once its contact sticks it rolls down the bar with the speed `V/3`
/// (angular momentum about the contact line is conserved) and spins at `2V/(3r)`.
#[test]
fn the_kinematic_bar_drags_a_disc_by_friction() {
    let (r, speed) = (0.5, 10.0);
    // The disc beside the bar, both of friction `mu`, after 300 time steps; the bar's index.
    let dragged = |mu: f64| {
        let mut b = Bodies::new();
        b.add_disc([1.0 + r, 0.0], r, disc_mass(r), true, mu, 0);
        let bar = b.add_imposed(
            [0.0, 0.0],
            Shape::Capsule {
                half_length: 50.0,
                radius: 1.0,
            },
            mu,
            -4,
        );
        b.set_velocity(bar, [0.0, -speed]);
        // Gravity presses the disc against the bar, and nothing else acts along it.
        let mut system = System::new(b, [-G, 0.0], &Settings::default());
        for _ in 0..300 {
            system.step();
        }
        (system, bar)
    };
    let (system, bar) = dragged(0.5);
    let [vx, vy, w] = system.bodies.vel[0];
    assert!(vx.abs() < 1e-9, "{vx}");
    assert!(close(vy, -speed / 3.0, 1e-9), "{vy}");
    assert!(close(w, 2.0 * speed / (3.0 * r), 1e-9), "{w}");
    assert!(close(
        system.bodies.pos[bar][1],
        -speed * 300.0 * system.dt(),
        1e-12
    ));
    // A frictionless bar slides past.
    let (system, _) = dragged(0.0);
    let [vx, vy, w] = system.bodies.vel[0];
    assert!(
        vx.abs() < 1e-9 && vy.abs() < 1e-9 && w.abs() < 1e-9,
        "{vx} {vy} {w}"
    );
}

/// The same system stepped twice gives the same state, bit for bit.
#[test]
fn contact_dynamics_is_deterministic() {
    let run = || {
        let (mut system, _) = rained(100, 5.0, 0.13, 0.13, 5, &Settings::default());
        for _ in 0..1500 {
            system.step();
        }
        (system.bodies.pos.clone(), system.bodies.vel.clone())
    };
    let (a, b) = (run(), run());
    assert!(a == b);
}
