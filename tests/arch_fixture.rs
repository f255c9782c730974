//! Arches over their life on a fixture cut from a real run: the discs near the column of
//! `intruder run scenes/d2.5.ron --seed 3`, rest states 66 to 123 (cut by
//! `examples/cut_arch_fixture.rs`). In that run one chain of four discs stands over the
//! tip from state 67 to state 121 while the tip goes down by 3.4 `d_g` and the free space
//! under it grows; the snapshot rule alone loses it in many of those states. At step 122
//! an avalanche of 1082 discs breaks it.

use intruder::analysis::arch::{classify_arch, free_space_height, ArchParams};
use intruder::analysis::arch_life::{follow_arches, ArchEnd};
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
fn the_standing_arch_is_followed_over_its_whole_life_and_broken_by_the_avalanche() {
    let f = fixture();
    let params = ArchParams::default();
    let history = follow_arches(
        &f.positions,
        &f.radii,
        2.5,
        &f.tips,
        &f.avalanche_sizes,
        &params,
    );
    let in_run = |members: &[usize]| -> Vec<usize> {
        let mut m: Vec<usize> = members.iter().map(|&k| f.disc[k]).collect();
        m.sort_unstable();
        m
    };
    let state = |k: usize| k - f.first;
    // The same four discs stand in every state from 68 to 121.
    for k in 68..=121 {
        let a = history.states[state(k)]
            .as_ref()
            .unwrap_or_else(|| panic!("no arch at state {k}"));
        assert_eq!(
            in_run(&a.arch.members),
            vec![1603, 1604, 1605, 1815],
            "state {k}"
        );
        assert_eq!(a.id, history.states[state(68)].as_ref().unwrap().id);
    }
    let id = history.states[state(68)].as_ref().unwrap().id;
    let life = history.lives.iter().find(|l| l.id == id).unwrap();
    assert_eq!(life.formed, state(67));
    assert_eq!(life.last, state(121));
    assert_eq!(
        life.end,
        ArchEnd::Broken {
            step: state(122),
            avalanche_size: 1082,
            members_moved: 4
        }
    );
    assert!((life.tip_travel - 54.0 / 16.0).abs() < 1e-9, "{life:?}");
    // What the carrying adds: the snapshot rule alone rejects the standing arch in most of
    // those states (the edge rays meet the discs beside the column below it).
    let lost = (68..=121)
        .filter(|&k| {
            classify_arch(
                &f.positions[state(k)],
                &f.radii,
                2.5,
                f.tips[state(k)],
                &params,
            )
            .is_err()
        })
        .count();
    assert!(
        lost > 20,
        "the snapshot rule lost the arch in only {lost} states"
    );
}

#[test]
fn the_free_space_under_the_standing_arch_grows_with_the_tip_travel_and_closes_at_the_collapse() {
    let f = fixture();
    let params = ArchParams::default();
    let h = |k: usize| {
        let s = k - f.first;
        free_space_height(&f.positions[s], &f.radii, 2.5, f.tips[s], &params)
    };
    // Packed on the tip before the arch forms, a growing gap under it, closed after.
    assert!(h(66) < 0.2, "{}", h(66));
    assert!(h(68) > 0.1 && h(68) < 0.4, "{}", h(68));
    // Between states 68 and 100 nothing falls into the gap: it grows by the tip travel.
    let growth = h(100) - h(68);
    assert!((growth - 32.0 / 16.0).abs() < 0.15, "grew by {growth}");
    assert!(h(121) > 1.5, "{}", h(121));
    assert!(h(123) < 0.2, "{}", h(123));
}
