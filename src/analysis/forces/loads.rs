//! Forces of a rest state, from its contact network (`output::contacts`): the loads on the
//! intruder, floor, walls and lids; the balance of every disc and lid against its weight;
//! the contacts at the Coulomb limit. Forces in units of a small disc's weight `m_g g`.

use crate::output::contacts::{body, Contact, Loads};

/// A contact is at the Coulomb limit (sliding, or about to) when its tangential force is at
/// least this share of `mu` times its normal force. The engine clamps the friction impulse
/// of every substep at `mu` times that substep's normal impulse, so a sliding contact sits
/// at the limit to within the rounding of f32 sums (about 1e-6); a thousandth leaves room
/// for the normal impulse changing from substep to substep while the contact slides.
pub const AT_LIMIT: f64 = 0.999;

/// The loads of rest state `step` of a run of `scene` with `lids` lids and the tip at
/// `tip_y`, each contact's friction coefficient as the engine combines the material's.
pub fn state_loads(
    scene: &crate::input::scene::Scene,
    step: usize,
    contacts: &[Contact],
    lids: usize,
    tip_y: f64,
) -> Loads {
    let m = &scene.material;
    loads(
        step,
        contacts,
        lids,
        tip_y - scene.intruder.width / 2.0,
        |a, b| friction_between(a, b, m.friction, m.wall_friction),
    )
}

/// The loads of one rest state `step` with `lids` lids, the intruder's round tip having its
/// centre at height `cap_centre_y` (`d_g`): every load the contacts put on the supports.
pub fn loads(
    step: usize,
    contacts: &[Contact],
    lids: usize,
    cap_centre_y: f64,
    mu: impl Fn(i32, i32) -> f64,
) -> Loads {
    let mut l = Loads {
        step,
        contacts: contacts.len(),
        at_coulomb_limit: coulomb_limit_share(contacts, mu),
        lids: vec![0.0; lids],
        ..Loads::default()
    };
    let add = |acc: &mut [f64; 2], f: [f64; 2]| {
        acc[0] += f[0];
        acc[1] += f[1];
    };
    for c in contacts {
        for id in [c.a, c.b] {
            let f = c.force_on(id);
            match id {
                body::INTRUDER => {
                    add(&mut l.intruder, f);
                    if c.point[1] as f64 >= cap_centre_y {
                        add(&mut l.tip, f);
                    }
                }
                body::FLOOR => add(&mut l.floor, [-f[1], f[0]]),
                body::LEFT_WALL => add(&mut l.left_wall, [-f[0], -f[1]]),
                body::RIGHT_WALL => add(&mut l.right_wall, [f[0], -f[1]]),
                _ => {
                    if let Some(k) = body::lid_index(id).filter(|&k| k < lids) {
                        l.lids[k] += f[1];
                    }
                }
            }
        }
    }
    l
}

/// Share of the contacts whose tangential force reaches the Coulomb limit (see
/// [`AT_LIMIT`]); `mu(a, b)` is the friction coefficient between bodies `a` and `b`. 0 for
/// a state without contacts.
pub fn coulomb_limit_share(contacts: &[Contact], mu: impl Fn(i32, i32) -> f64) -> f64 {
    if contacts.is_empty() {
        return 0.0;
    }
    let at = contacts
        .iter()
        .filter(|c| coulomb_ratio(c, &mu) >= AT_LIMIT)
        .count();
    at as f64 / contacts.len() as f64
}

/// `|f_t| / (mu f_n)` of a contact: at most 1 by Coulomb's law (0 for a contact without
/// normal force and friction, infinite for friction without normal force).
pub fn coulomb_ratio(c: &Contact, mu: impl Fn(i32, i32) -> f64) -> f64 {
    let t = (c.tangential_force as f64).abs();
    let limit = mu(c.a, c.b) * c.normal_force as f64;
    if t == 0.0 {
        0.0
    } else {
        t / limit
    }
}

/// The friction coefficient of a contact between bodies `a` and `b`, as the engine combines
/// the coefficients of the two surfaces: their mean (rapier's default rule). A disc's and a
/// lid's surface have `friction`; the walls', floor's and intruder's `wall_friction`.
pub fn friction_between(a: i32, b: i32, friction: f64, wall_friction: f64) -> f64 {
    let surface = |id: i32| {
        if id >= 0 || body::lid_index(id).is_some() {
            friction
        } else {
            wall_friction
        }
    };
    (surface(a) + surface(b)) / 2.0
}

/// The sum of the contact forces on every disc (`discs` of them) and on every lid, `m_g g`.
pub fn net_forces(contacts: &[Contact], discs: usize, lids: usize) -> (Vec<[f64; 2]>, Vec<f64>) {
    let mut on_discs = vec![[0.0; 2]; discs];
    let mut on_lids = vec![0.0; lids];
    for c in contacts {
        for id in [c.a, c.b] {
            let f = c.force_on(id);
            if id >= 0 {
                if let Some(d) = on_discs.get_mut(id as usize) {
                    d[0] += f[0];
                    d[1] += f[1];
                }
            } else if let Some(k) = body::lid_index(id).filter(|&k| k < lids) {
                on_lids[k] += f[1];
            }
        }
    }
    (on_discs, on_lids)
}

/// The weight of a disc of radius `r`, `m_g g` (a small disc of diameter `small_diameter`
/// weighs 1).
pub fn disc_weight(r: f32, small_diameter: f64) -> f64 {
    (2.0 * r as f64 / small_diameter).powi(2)
}

/// How far each disc is from balance: `|sum of its contact forces + its weight|` over its
/// weight, in the order of the discs.
pub fn balance_residuals(contacts: &[Contact], radii: &[f32], small_diameter: f64) -> Vec<f64> {
    let (on_discs, _) = net_forces(contacts, radii.len(), 0);
    on_discs
        .iter()
        .zip(radii)
        .map(|(f, &r)| {
            let w = disc_weight(r, small_diameter);
            (f[0].powi(2) + (f[1] - w).powi(2)).sqrt() / w
        })
        .collect()
}

/// The `q`-quantile of a sample (nearest rank), `None` when empty.
pub fn quantile(values: &[f64], q: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let i = ((q * (v.len() - 1) as f64).round() as usize).min(v.len() - 1);
    Some(v[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One disc of weight 1 (`r = 0.5`) standing on the floor against the left wall, with
    /// the wall's friction holding a quarter of its weight.
    fn disc_in_a_corner() -> Vec<Contact> {
        vec![
            // Floor (a) to disc (b): normal up.
            Contact {
                a: body::FLOOR,
                b: 0,
                point: [-9.5, 0.0],
                normal: [0.0, 1.0],
                normal_force: 0.75,
                tangential_force: 0.0,
            },
            // Disc (a) to left wall (b): normal towards -x, the wall pushes back +x... and
            // carries 0.25 of the weight by friction: the force on the disc is +y.
            Contact {
                a: 0,
                b: body::LEFT_WALL,
                point: [-10.0, 0.5],
                normal: [-1.0, 0.0],
                normal_force: 0.0,
                tangential_force: 0.25,
            },
        ]
    }

    #[test]
    fn a_disc_in_a_corner_balances_and_loads_floor_and_wall() {
        let c = disc_in_a_corner();
        // The tangent of the wall contact is (-n_y, n_x) = (0, -1): force on the wall is
        // 0.25 down, on the disc 0.25 up.
        assert_eq!(c[1].force_on(0), [0.0, 0.25]);
        let r = balance_residuals(&c, &[0.5], 1.0);
        assert!(r[0] < 1e-12, "{r:?}");
        let l = loads(0, &c, 0, -5.0, |_, _| 0.5);
        assert_eq!(l.floor, [0.75, 0.0]);
        assert_eq!(l.left_wall, [0.0, 0.25]);
        assert_eq!(l.right_wall, [0.0, 0.0]);
        // The wall contact has friction without normal force: beyond Coulomb.
        assert!(coulomb_ratio(&c[1], |_, _| 0.5).is_infinite());
        assert_eq!(l.at_coulomb_limit, 0.5);
        // A wrong weight shows as a residual.
        let r = balance_residuals(&c[..1], &[0.5], 1.0);
        assert!((r[0] - 0.25).abs() < 1e-12, "{r:?}");
    }

    #[test]
    fn the_tip_carries_what_touches_it_above_the_centre_of_its_cap() {
        let on_cap = Contact {
            a: body::INTRUDER,
            b: 3,
            point: [0.0, 0.0],
            normal: [0.0, 1.0],
            normal_force: 2.0,
            tangential_force: 0.0,
        };
        let on_bar = Contact {
            point: [1.0, -3.0],
            normal: [1.0, 0.0],
            ..on_cap
        };
        let l = loads(4, &[on_cap, on_bar], 2, -1.0, |_, _| 0.13);
        assert_eq!(l.intruder, [-2.0, -2.0]);
        assert_eq!(l.tip, [0.0, -2.0]);
        assert_eq!(l.lids, vec![0.0, 0.0]);
        assert_eq!(l.step, 4);
    }

    #[test]
    fn friction_is_the_mean_of_the_two_surfaces() {
        assert_eq!(friction_between(0, 1, 0.2, 0.4), 0.2);
        assert_eq!(friction_between(0, body::lid(1), 0.2, 0.4), 0.2);
        assert!((friction_between(body::FLOOR, 1, 0.2, 0.4) - 0.3).abs() < 1e-12);
        assert_eq!(quantile(&[3.0, 1.0, 2.0], 0.5), Some(2.0));
        assert_eq!(quantile(&[], 0.5), None);
    }
}
