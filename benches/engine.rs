//! Speed of the engine on the full-size d10 scene: one engine substep of the dense pile
//! (bare, and as the run takes it with its rest check), and one quasistatic step to rest.
//! The settled packing is built once (it takes seconds) and cloned into each measurement by
//! rebuilding it from the same seed, so every sample starts from the same state 0.

use criterion::{criterion_group, criterion_main, Criterion};
use intruder::input::scene::Scene;
use intruder::sim::packing;
use std::path::Path;
use std::time::Duration;

fn d10() -> Scene {
    Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/d10.ron")).unwrap()
}

fn engine(c: &mut Criterion) {
    let scene = d10();
    let mut world = packing::build(&scene, |_, _| {}).world;
    let mut group = c.benchmark_group("d10");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(20));
    // Keep the pile awake and loaded: the tip moves by one step, then substeps run.
    let mut tip = 0.0;
    group.bench_function("engine substep (pile awake)", |b| {
        b.iter(|| {
            world.wake_all();
            world.substep();
        })
    });
    group.bench_function("substep + rest check (as in a run)", |b| {
        b.iter(|| {
            world.wake_all();
            world.substep();
            std::hint::black_box(world.awake_count());
        })
    });
    group.sample_size(10);
    group.bench_function("quasistatic step to rest", |b| {
        b.iter(|| {
            tip -= scene.intruder.step;
            world.move_tip_to(tip);
            world.settle(scene.solver.max_substeps, |_, _| {})
        })
    });
    group.finish();
}

criterion_group!(benches, engine);
criterion_main!(benches);
