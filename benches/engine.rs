//! Speed of the engine on the full-size d10 scene: one engine substep of the dense pile
//! (bare, and as the run takes it with its rest check), and one quasistatic step to rest.
//!
//! The settled packing (state 0) is built once (it takes seconds), on the first call of a
//! measurement that needs it, and saved; each of the three measurements, and the 5500-disc
//! point of the scaling, starts from its own restored copy of it, so none depends on which
//! of the others ran before it. Within a measurement the world is not reset between samples:
//!
//! - the two substep measurements keep the pile of state 0 awake (every body woken before
//!   each substep, the tip held still), and each sample continues from where the warm-up
//!   and the samples before it left the pile; the cost of a substep of the awake pile
//!   hardly depends on which substep it is.
//! - the quasistatic-step measurement takes the run's steps in the run's order (step `k`
//!   moves the tip to `-k` times the step length, then settles to rest), from step 1 on,
//!   and starts again from state 0 after the scene's last step (the restore is not
//!   timed). Each sample thus times the next steps of the withdrawal, as a run makes them:
//!   the mean is a per-step cost of the real withdrawal, and the spread between samples
//!   is mostly the spread between steps (avalanches), not noise. Restarting every sample
//!   from state 0 instead would time step 1 again and again: the cost of one step, not of
//!   a step.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use intruder::input::scene::Scene;
use intruder::sim::packing;
use intruder::sim::world::World;
use std::path::Path;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

fn d10() -> Scene {
    Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/d10.ron")).unwrap()
}

/// A fresh copy of the d10 scene's state 0, built on the first call.
fn d10_state0() -> World {
    static STATE0: OnceLock<Vec<u8>> = OnceLock::new();
    let saved = STATE0.get_or_init(|| packing::build(&d10(), |_, _| {}).world.save());
    World::restore(saved).expect("a world just saved restores")
}

fn engine(c: &mut Criterion) {
    let scene = d10();
    let mut group = c.benchmark_group("d10");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(20));
    let mut pile: Option<World> = None;
    group.bench_function("engine substep (pile awake)", |b| {
        let world = pile.get_or_insert_with(d10_state0);
        b.iter(|| {
            world.wake_all();
            world.substep();
        })
    });
    let mut pile: Option<World> = None;
    group.bench_function("substep + rest check (as in a run)", |b| {
        let world = pile.get_or_insert_with(d10_state0);
        b.iter(|| {
            world.wake_all();
            world.substep();
            std::hint::black_box(world.awake_count());
        })
    });
    group.sample_size(10);
    let mut pile: Option<World> = None;
    let mut step = 0;
    group.bench_function("quasistatic step to rest", |b| {
        let world = pile.get_or_insert_with(d10_state0);
        b.iter_custom(|iterations| {
            let mut timed = Duration::ZERO;
            for _ in 0..iterations {
                if step == scene.intruder.steps {
                    *world = d10_state0();
                    step = 0;
                }
                step += 1;
                let t0 = Instant::now();
                world.move_tip_to(-(step as f64) * scene.intruder.step);
                std::hint::black_box(world.settle(scene.solver.max_substeps, |_, _| {}));
                timed += t0.elapsed();
            }
            timed
        })
    });
    group.finish();
}

/// The cost of a substep of the awake pile against its size: the d10 scene with its height
/// kept and its cell narrowed or widened with the disc count (1375 discs in 31.25 `d_g`,
/// 5500 in 125, 22000 in 500), so that the pile's depth, and with it the load on each
/// contact, is that of the study. Reported per disc (`Throughput::Elements`): a cost that
/// grows only with the number of discs gives the same time per disc at every size. The
/// packing of the 22000-disc pile takes about 40 s to build, so each pile is built on the
/// first call of its measurement: one that the filter leaves out builds nothing. The
/// 5500-disc pile is the d10 scene's own state 0.
fn scaling(c: &mut Criterion) {
    let mut group = c.benchmark_group("d10 scaling");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(20));
    for factor in [0.25, 1.0, 4.0] {
        let mut scene = d10();
        scene.discs.count = (5500.0 * factor) as usize;
        scene.cell.width *= factor;
        scene.lids.count = ((scene.lids.count as f64 * factor).round() as usize).max(1);
        let mut pile: Option<World> = None;
        group.throughput(Throughput::Elements(scene.discs.count as u64));
        group.bench_with_input(
            BenchmarkId::new("substep (pile awake)", scene.discs.count),
            &scene,
            |b, scene| {
                let world = pile.get_or_insert_with(|| {
                    if *scene == d10() {
                        d10_state0()
                    } else {
                        packing::build(scene, |_, _| {}).world
                    }
                });
                b.iter(|| {
                    world.wake_all();
                    world.substep();
                })
            },
        );
    }
    group.finish();
}

criterion_group!(benches, engine, scaling);
criterion_main!(benches);
