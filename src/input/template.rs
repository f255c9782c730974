//! The commented scene template that `intruder new` writes.

use super::scene::Scene;

/// A commented scene template for an intruder of width `width`, accepted by `check`: the
/// full-size set-up of the study with every field written out and explained.
pub fn template(name: &str, width: f64) -> String {
    let s = Scene::default();
    format!(
        r#"// Scene of the intruder-withdrawal experiment. Lengths in d_g (small disc diameter,
// 4 mm), times in seconds. Any field left out takes the default shown here.
Scene(
    name: "{name}",
    // Seed of the packing: same scene and seed, same run, bit for bit.
    seed: {seed},
    discs: (
        count: {count},              // total number of discs
        small_diameter: {sd:?},      // d_g
        large_diameter: {ld:?},     // d_g
        number_ratio: ({rs:?}, {rl:?}),  // small : large, mixed at random
        density: {rho:?},         // kg/m^3 (nickel-plated brass)
    ),
    cell: (
        width: {cw:?},   // between the side walls, d_g
        height: {ch:?},   // floor to the top of the walls, d_g
    ),
    intruder: (
        width: {width:?},      // D, also the diameter of the round tip, d_g
        tip_height: {th:?}, // initial tip height above the floor, d_g
        step: {st:?},   // withdrawal per quasistatic step, d_g (1/16)
        steps: {steps},      // number of steps: 160 x 1/16 = 10 d_g in all
    ),
    lids: (
        count: {lc},        // blocks side by side, each moving vertically only
        weight: {lw:?},    // total weight of the blocks / total weight of the discs
        thickness: {lt:?},  // height of a block, d_g
    ),
    material: (
        friction: {mf:?},       // Coulomb, disc-disc and disc-lid
        wall_friction: {mw:?},  // Coulomb, disc-wall, disc-floor, disc-intruder
        restitution: {mr:?},     // inelastic contacts
    ),
    solver: (
        dt: {dt:?},                      // s per engine substep
        iterations: {it},                   // solver iterations per substep
        contact_frequency: {cf:?},       // Hz, contact stiffness between moving bodies
        contact_damping: {cd:?},            // damping ratio of contacts
        static_contact_frequency: {sf:?}, // Hz, contacts with walls and the intruder
        max_corrective_velocity: {mc:?},   // d_g/s, speed at which overlaps are pushed out; caps contact forces
        sleep_velocity: {sv:?},             // d_g/s, a body whose every point is slower is still
        sleep_time: {stime:?},                // s a body must stay still to be at rest
        max_substeps: {ms},              // a step not at rest after this many is unsettled
        packing_max_substeps: {pms},     // the same bound for the deposit of the packing
    ),
    output: "output",
)
"#,
        seed = s.seed,
        count = s.discs.count,
        sd = s.discs.small_diameter,
        ld = s.discs.large_diameter,
        rs = s.discs.number_ratio.0,
        rl = s.discs.number_ratio.1,
        rho = s.discs.density,
        cw = s.cell.width,
        ch = s.cell.height,
        th = s.intruder.tip_height,
        st = s.intruder.step,
        steps = s.intruder.steps,
        lc = s.lids.count,
        lw = s.lids.weight,
        lt = s.lids.thickness,
        mf = s.material.friction,
        mw = s.material.wall_friction,
        mr = s.material.restitution,
        dt = s.solver.dt,
        it = s.solver.iterations,
        cf = s.solver.contact_frequency,
        cd = s.solver.contact_damping,
        sf = s.solver.static_contact_frequency,
        mc = s.solver.max_corrective_velocity,
        sv = s.solver.sleep_velocity,
        stime = s.solver.sleep_time,
        ms = s.solver.max_substeps,
        pms = s.solver.packing_max_substeps,
    )
}
