//! Arches over their life on a fixture cut from a real run: the discs near the column of
//! `intruder run scenes/d2.5.ron --seed 3`, rest states 66 to 123 (cut by
//! `examples/cut_arch_fixture.rs`). In that run a ring of discs stands over the tip from
//! state 67 to state 121 while the tip goes down by 3.4 `d_g` and the free space under it
//! grows from 0.4 to 7.5 `d_g^2`; at step 122 an avalanche of 1082 discs closes the space.
//! The ringed discs of states 70, 90 and 118 were checked by eye on pictures of the
//! states (`ARCH_PNG=DIR cargo run --release --example arch_states -- FIXTURE 2.5`).

use intruder::analysis::arches::arch::{analyse_state, ArchParams};
use intruder::analysis::arches::free_space::FreeSpaceParams;
use intruder::analysis::arches::life::{follow_arches, ArchEnd};
use intruder::output::run_folder::RunFolder;
use std::path::Path;
struct Fixture {
    positions: Vec<Vec<[f32; 2]>>,
    radii: Vec<f32>,
    /// Index in the run of each disc of the fixture.
    disc: Vec<usize>,
    /// First state of the fixture.
    first: usize,
    tips: Vec<f64>,
    avalanche_sizes: Vec<u32>,
}

fn fixture() -> Fixture {
    let folder = RunFolder::new(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/arch-d2.5-seed3"),
    );
    let positions = folder.read_positions().unwrap();
    let radii = folder.read_radii().unwrap();
    let text = std::fs::read_to_string(folder.file("discs.csv")).unwrap();
    let disc = text.lines().skip(1).map(|l| l.parse().unwrap()).collect();
    let text = std::fs::read_to_string(folder.file("states.csv")).unwrap();
    let rows: Vec<(usize, f64, u32)> = text
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[0].parse().unwrap(),
                f[1].parse().unwrap(),
                f[2].parse().unwrap(),
            )
        })
        .collect();
    Fixture {
        positions,
        radii,
        disc,
        first: rows[0].0,
        tips: rows.iter().map(|r| r.1).collect(),
        // N_A of the step into each state after the first.
        avalanche_sizes: rows.iter().skip(1).map(|r| r.2).collect(),
    }
}

#[test]
fn the_ring_stands_from_its_formation_to_the_1082_disc_avalanche_that_closes_its_space() {
    let f = fixture();
    let params = ArchParams::default();
    let history = follow_arches(
        &f.positions,
        &f.radii,
        2.5,
        &f.tips,
        &f.avalanche_sizes,
        None,
        &params,
    );
    let state = |k: usize| k - f.first;
    let in_run = |members: &[usize]| -> Vec<usize> { members.iter().map(|&k| f.disc[k]).collect() };
    let id = history.states[state(67)]
        .as_ref()
        .expect("an arch at 67")
        .id;
    for k in 67..=121 {
        let a = history.states[state(k)]
            .as_ref()
            .unwrap_or_else(|| panic!("no arch at state {k}"));
        assert_eq!(a.id, id, "state {k}");
        // The crown of the chain rule stands throughout; the ring is larger than it.
        let members = in_run(&a.arch.members);
        for crown in [1603, 1604, 1605, 1815] {
            assert!(members.contains(&crown), "state {k}: {members:?}");
        }
        assert!(a.arch.size >= 5, "state {k}: {members:?}");
        assert_eq!(a.arch.size, a.arch.members.len());
    }
    let life = history.lives.iter().find(|l| l.id == id).unwrap();
    assert_eq!((life.formed, life.last), (state(67), state(121)));
    assert!(
        matches!(
            life.end,
            ArchEnd::Broken {
                avalanche_size: 1082,
                fully: true,
                ..
            }
        ),
        "{life:?}"
    );
    assert_eq!(life.collapse_step(), Some(state(122)));
    assert!((life.tip_travel - 54.0 / 16.0).abs() < 1e-9, "{life:?}");
    // No other arch collapses in the fixture: the 1082-disc avalanche is its only collapse.
    assert_eq!(history.collapse_steps(), vec![state(122)]);
    // The ringed discs as checked on the pictures: from the left base over the top to the
    // right base.
    let ring = |k: usize| in_run(&history.states[state(k)].as_ref().unwrap().arch.members);
    assert_eq!(ring(70), vec![1603, 1815, 1604, 1605, 1499]);
    assert_eq!(
        ring(90),
        vec![1602, 1708, 1603, 1815, 1604, 1605, 1712, 1606, 1395, 1499]
    );
    assert_eq!(ring(118), vec![1602, 1708, 1603, 1815, 1604, 1605, 1712]);
}

#[test]
fn the_free_space_under_the_ring_grows_with_the_tip_travel_and_closes_at_the_collapse() {
    let f = fixture();
    let params = ArchParams::default();
    let s = |k: usize| {
        let i = k - f.first;
        analyse_state(&f.positions[i], &f.radii, 2.5, f.tips[i], None, &params)
    };
    // While nothing falls into it (states 72 to 97), the space grows by about the
    // intruder's width times the tip travel, and its top stays put as the tip goes down.
    let (a, b) = (s(72), s(97));
    assert!(a.held_open() && b.held_open());
    let growth = b.area() - a.area();
    let travel = 25.0 / 16.0;
    assert!(
        growth > 2.5 * travel && growth < 2.5 * travel * 1.6,
        "grew by {growth} d_g^2"
    );
    assert!(((b.height() - a.height()) - travel).abs() < 0.1);
    assert!(s(121).area() > 7.0);
    // Closed after the collapse: the probe fits nowhere on the cap.
    assert_eq!(s(122).area(), 0.0);
}

#[test]
fn the_free_space_area_agrees_with_a_grid_four_times_finer() {
    let f = fixture();
    let coarse = ArchParams::default();
    let finer = |by: f64| ArchParams {
        free_space: FreeSpaceParams {
            grid: coarse.free_space.grid / by,
            ..coarse.free_space
        },
        ..coarse
    };
    let fine = finer(4.0);
    let mut differ = Vec::new();
    for k in (66..=123).step_by(3) {
        let i = k - f.first;
        let a = analyse_state(&f.positions[i], &f.radii, 2.5, f.tips[i], None, &coarse);
        let b = analyse_state(&f.positions[i], &f.radii, 2.5, f.tips[i], None, &fine);
        let lining = |s: &intruder::analysis::arches::arch::StateArch| {
            let mut l = s.free_space.as_ref().map_or(Vec::new(), |f| f.lining());
            l.sort_unstable();
            l
        };
        if lining(&a) != lining(&b) {
            // A pore joined through a throat within a grid spacing of the probe's
            // diameter on one grid and not on the other.
            differ.push(k);
            continue;
        }
        // Where both grids see the same space, the areas agree within the coarse grid's
        // error along the boundary: 0.04 d_g^2 and 1%.
        let (x, y) = (a.area(), b.area());
        assert!(
            (x - y).abs() < 0.04 + 0.01 * y,
            "state {k}: {x} against {y}"
        );
        assert!((a.height() - b.height()).abs() < 0.03, "state {k}");
    }
    assert!(
        differ.len() <= 3,
        "the grids see different spaces at {differ:?}"
    );
    // And the ring's life is the same on a grid twice as fine.
    let life = |params: &ArchParams| {
        let h = follow_arches(
            &f.positions,
            &f.radii,
            2.5,
            &f.tips,
            &f.avalanche_sizes,
            None,
            params,
        );
        let id = h.states[67 - f.first].as_ref().map(|s| s.id);
        h.lives
            .into_iter()
            .find(|l| Some(l.id) == id)
            .map(|l| (l.formed, l.last, l.collapse_step()))
    };
    assert_eq!(life(&coarse), life(&finer(2.0)));
}
