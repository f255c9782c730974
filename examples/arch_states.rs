//! The free space above the tip and its arch, state by state: a diagnostic for checking
//! the arch rule on a run by hand, beside `intruder snapshot RUN --state K --zoom`.
//!
//! `cargo run --release --example arch_states -- FOLDER WIDTH [FIRST [LAST]]`
//!
//! `FOLDER` is a run folder, or a fixture cut by `cut_arch_fixture` (its `states.csv`
//! gives the tip heights and `N_A`). Prints, per state: `N_A`, the tip height, the free
//! space's area, height and whether it is held open, the discs lining it, and the arch
//! (size, base discs with their centres, base separation) or why there is none; then the
//! arches' lives.

use intruder::analysis::arches::arch::{analyse_state, ArchParams};
use intruder::analysis::arches::life::follow_arches;
use intruder::output::run_folder::{RecordedRun, RunFolder};
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, folder, width, rest @ ..] = args.as_slice() else {
        return Err("usage: arch_states FOLDER WIDTH [FIRST [LAST]]".into());
    };
    let width: f64 = width.parse()?;
    let dir = Path::new(folder);
    let fixture = dir.join("states.csv");
    // (first state, positions, radii, tips, N_A into each state, index in the run of each disc)
    let (first, positions, radii, tips, sizes, index) = if fixture.exists() {
        let f = RunFolder::new(dir);
        let positions = f.read_positions()?;
        let radii = f.read_radii()?;
        let rows: Vec<(usize, f64, u32)> = std::fs::read_to_string(&fixture)?
            .lines()
            .skip(1)
            .filter_map(|l| {
                let v: Vec<&str> = l.split(',').collect();
                Some((
                    v.first()?.parse().ok()?,
                    v.get(1)?.parse().ok()?,
                    v.get(2)?.parse().ok()?,
                ))
            })
            .collect();
        let index: Vec<usize> = std::fs::read_to_string(dir.join("discs.csv"))?
            .lines()
            .skip(1)
            .filter_map(|l| l.parse().ok())
            .collect();
        (
            rows[0].0,
            positions,
            radii,
            rows.iter().map(|r| r.1).collect::<Vec<f64>>(),
            rows.iter().map(|r| r.2).collect::<Vec<u32>>(),
            index,
        )
    } else {
        let run = RecordedRun::load(dir)?;
        let tips = run.tip_heights();
        let sizes = run.steps.iter().map(|s| s.avalanche_size).collect();
        let n = run.radii.len();
        (0, run.positions, run.radii, tips, sizes, (0..n).collect())
    };
    let lo: usize = rest.first().map_or(Ok(first), |s| s.parse())?;
    let hi: usize = rest
        .get(1)
        .map_or(Ok(first + positions.len() - 1), |s| s.parse())?;
    let mut params = ArchParams::default();
    if let Some(g) = std::env::var("ARCH_GRID").ok().and_then(|g| g.parse().ok()) {
        params.free_space.grid = g;
    }
    if let Some(r) = std::env::var("ARCH_REACH")
        .ok()
        .and_then(|g| g.parse().ok())
    {
        params.free_space.reach = r;
    }
    let mut previous: Option<intruder::analysis::arches::grid::GridMask> = None;
    let mut floor_before: Vec<usize> = Vec::new();
    for k in lo.max(first)..=hi.min(first + positions.len() - 1) {
        let s = k - first;
        let st = analyse_state(&positions[s], &radii, width, tips[s], None, &params);
        let p = |i: usize| positions[s][i];
        let lining = st.free_space.as_ref().map_or(0, |f| f.lining().len());
        let arch = match &st.arch {
            Ok(a) => {
                let (l, r) = (a.members[0], a.members[a.size - 1]);
                format!(
                    "arch {} [{}] bases {} ({:.2}, {:.2}) and {} ({:.2}, {:.2}), separation {:.2}",
                    a.size,
                    a.members
                        .iter()
                        .map(|&i| index[i].to_string())
                        .collect::<Vec<_>>()
                        .join(" "),
                    index[l],
                    p(l)[0],
                    p(l)[1],
                    index[r],
                    p(r)[0],
                    p(r)[1],
                    a.base_separation
                )
            }
            Err(e) => format!("no arch: {e:?}"),
        };
        if let (Some(old), true) = (&previous, std::env::var_os("ARCH_INTRUSIONS").is_some()) {
            for (i, q) in positions[s].iter().enumerate() {
                let (cx, cy, r) = (q[0] as f64, q[1] as f64, radii[i] as f64);
                let depth = old
                    .points()
                    .map(|c| r - ((c[0] - cx).powi(2) + (c[1] - cy).powi(2)).sqrt())
                    .fold(f64::NEG_INFINITY, f64::max);
                if depth > 0.03 {
                    let b = positions[s - 1][i];
                    println!("    disc {} ({cx:.3}, {cy:.3}) reaches {depth:.3} into the space before; was at ({:.3}, {:.3})", index[i], b[0], b[1]);
                }
            }
        }
        if let (Some(old), true) = (&previous, std::env::var_os("ARCH_FILLED").is_some()) {
            let mut skip = vec![false; radii.len()];
            for &i in st.floor.iter().filter(|i| floor_before.contains(i)) {
                skip[i] = true;
            }
            let filled =
                intruder::analysis::arches::life::filled_area(old, &positions[s], &radii, &skip);
            println!(
                "    filled {:.3} of {:.3} d_g^2 ({:.1} %)",
                filled,
                old.area(),
                100.0 * filled / old.area()
            );
        }
        previous = st.free_space.as_ref().ok().map(|f| f.covered.clone());
        floor_before = st.floor.clone();
        if std::env::var_os("ARCH_VERBOSE").is_some() {
            if let Ok(f) = &st.free_space {
                let mut prev: Option<usize> = None;
                for b in &f.boundary {
                    match b {
                        intruder::analysis::arches::free_space::Body::Disc(i) => {
                            let gap = prev.map_or(f64::NAN, |j| {
                                let (a, c) = (p(*i), p(j));
                                (((a[0] - c[0]) as f64).powi(2) + ((a[1] - c[1]) as f64).powi(2))
                                    .sqrt()
                                    - radii[*i] as f64
                                    - radii[j] as f64
                            });
                            println!(
                                "    disc {} ({:.3}, {:.3}) r {:.3}  gap to previous {:.3}",
                                index[*i],
                                p(*i)[0],
                                p(*i)[1],
                                radii[*i],
                                gap
                            );
                            prev = Some(*i);
                        }
                        other => {
                            println!("    {other:?}");
                            prev = None;
                        }
                    }
                }
                println!("    top {:?}", f.top.clone());
            }
        }
        if let Some(dir) = std::env::var_os("ARCH_PNG") {
            let layout = intruder::plot::packing::PackingLayout {
                walls: intruder::plot::packing::CellOutline {
                    width: 125.0,
                    floor_y: -20.0,
                    top_y: 55.0,
                    slot_width: width,
                },
                intruder_width: width,
                colour_range: 1.0,
                pixels_per_dg: 60.0,
                zoom: Some((-5.5, 5.5, tips[s] - 0.5 * width - 3.0, tips[s] + 6.0)),
            };
            let discs: Vec<([f32; 2], f32, f64)> = positions[s]
                .iter()
                .zip(&radii)
                .map(|(&q, &r)| (q, r, 0.0))
                .collect();
            let members = st.arch.as_ref().map_or(vec![], |a| a.members.clone());
            let shade = st.free_space.as_ref().ok().map(|f| &f.covered);
            intruder::plot::packing::packing_snapshot(
                &Path::new(&dir).join(format!("state-{k}.png")),
                &layout,
                &discs,
                tips[s],
                &[],
                intruder::plot::packing::Marks {
                    highlight: &members,
                    shade,
                    chains: &[],
                },
                &format!("state {k}"),
            )?;
        }
        println!(
            "state {k:3}  N_A {:5}  tip {:6.3}  centres {:5.2}  area {:5.2}  height {:5.2}  {}  lining {lining:2}  {arch}",
            sizes[s],
            tips[s],
            st.free_space.as_ref().map_or(0.0, |f| f.region.area()),
            st.area(),
            st.height(),
            if st.held_open() { "held" } else { "    " },
        );
    }
    let h = follow_arches(&positions, &radii, width, &tips, &sizes[1..], None, &params);
    for l in &h.lives {
        println!(
            "life {}: states {}..{} ({} states, tip travel {:.2}), size {} -> {} (max {}), {:?}",
            l.id,
            first + l.formed,
            first + l.last,
            l.lifetime(),
            l.tip_travel,
            l.size_formed,
            l.size_last,
            l.size_max,
            l.end
        );
    }
    Ok(())
}
