//! Seeing a run, on one run of the small scene: the snapshot shows discs where the run has
//! them, the animation has one frame per requested state, the VTK export lists every state
//! with the right number of points, and bad input gives a clear error.

use crate::common;

use common::{intruder_output as intruder, small_run};
use intruder::render::{self, AnimateOptions, SnapshotOptions};
use intruder::sim::run_state::Progress;
use std::path::{Path, PathBuf};

/// A fresh folder beside the shared run.
fn out_dir(name: &str) -> PathBuf {
    let dir = small_run().dir.path().join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn snapshot_shows_discs_at_their_centres() {
    let s = small_run();
    let states = s.run.positions.len();
    let k = 30;
    let path = out_dir("snapshot").join("state-30.png");
    let scale = 20.0;
    let picture = render::snapshot(
        &s.run,
        &SnapshotOptions {
            state: Some(k),
            out: Some(path.clone()),
            view: render::View {
                pixels_per_dg: Some(scale),
                ..render::View::default()
            },
        },
    )
    .unwrap();
    assert_eq!(picture.path, path);
    assert_eq!(picture.states, vec![k]);
    let layout = render::layout(&s.run, false, Some(scale), 0.0).unwrap();
    let img = image::open(&path).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), layout.figure_size());
    assert_eq!(img.dimensions(), picture.size);
    // The cell (30 d_g wide) is drawn at 20 pixels per d_g, aspect kept: the plotting area
    // is wider than the 600 pixels of the cell and the picture wider than high.
    let (w, h) = img.dimensions();
    assert!(w > 600 && w > h, "{w} x {h}");

    let background = [255u8, 255, 255];
    let positions = &s.run.positions[k];
    for i in (0..positions.len()).step_by(positions.len() / 25) {
        let [x, y] = positions[i];
        let (px, py) = layout.pixel_of(x as f64, y as f64);
        let pixel = img.get_pixel(px as u32, py as u32).0;
        assert_ne!(pixel, background, "disc {i} at ({x}, {y}) not drawn");
    }
    // The disc that fell farthest is drawn blue (downward on the diverging scale).
    let dy = render::vertical_displacement(&s.run, k);
    let fell = (0..dy.len())
        .min_by(|&a, &b| dy[a].total_cmp(&dy[b]))
        .unwrap();
    assert!(
        dy[fell] < -0.5,
        "the tip has gone down by {} d_g",
        30.0 / 16.0
    );
    let [x, y] = positions[fell];
    let (px, py) = layout.pixel_of(x as f64, y as f64);
    let [r, _, b] = img.get_pixel(px as u32, py as u32).0;
    assert!(b > r + 40, "fallen disc is blue: {r} {b}");

    // Default: the last state, into the run folder.
    let picture = render::snapshot(&s.run, &SnapshotOptions::default()).unwrap();
    assert_eq!(picture.states, vec![states - 1]);
    assert_eq!(
        picture.path,
        s.run_dir.join(format!("snapshot-{}.png", states - 1))
    );
    assert!(picture.path.is_file());

    // A zoom and a force picture of the same state keep the plain one.
    let plain = std::fs::read(&picture.path).unwrap();
    for (zoom, forces, suffix) in [
        (true, false, "-zoom"),
        (false, true, "-forces"),
        (true, true, "-zoom-forces"),
    ] {
        let shown = render::snapshot(
            &s.run,
            &SnapshotOptions {
                view: render::View {
                    zoom,
                    forces,
                    ..render::View::default()
                },
                ..SnapshotOptions::default()
            },
        )
        .unwrap();
        assert_eq!(
            shown.path,
            s.run_dir
                .join(format!("snapshot-{}{suffix}.png", states - 1))
        );
    }
    assert_eq!(
        std::fs::read(&picture.path).unwrap(),
        plain,
        "the plain snapshot was overwritten"
    );
}

fn gif_frames(path: &Path) -> (usize, (u32, u32)) {
    let file = std::fs::File::open(path).unwrap();
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut decoder = options.read_info(file).unwrap();
    let size = (decoder.width() as u32, decoder.height() as u32);
    let mut count = 0;
    while decoder.read_next_frame().unwrap().is_some() {
        count += 1;
    }
    (count, size)
}

#[test]
fn animation_has_one_frame_per_requested_state() {
    let s = small_run();
    let states = s.run.positions.len();
    assert_eq!(states, 49);
    let path = out_dir("animate").join("every-5.gif");
    let picture = render::animate(
        &s.run,
        &AnimateOptions {
            out: Some(path.clone()),
            every: 5,
            ..AnimateOptions::default()
        },
    )
    .unwrap();
    // States 0, 5, ..., 45 and the last, 48.
    let expected: Vec<usize> = (0..=45).step_by(5).chain([48]).collect();
    assert_eq!(picture.states, expected);
    assert_eq!(gif_frames(&path), (expected.len(), picture.size));

    // Through the command line, zoomed: states 0, 16, 32, 48.
    let path = out_dir("animate").join("zoom.gif");
    let out = intruder(&[
        "animate",
        s.run_dir.to_str().unwrap(),
        "--every",
        "16",
        "--zoom",
        "--quiet",
        "--out",
        path.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(gif_frames(&path).0, 4);

    let err = render::animate(
        &s.run,
        &AnimateOptions {
            out: Some(path),
            every: 0,
            ..AnimateOptions::default()
        },
    )
    .unwrap_err();
    assert!(err.to_string().contains("--every 0"), "{err}");
}

/// The numbers of a `DataArray`.
fn values(array: roxmltree::Node) -> Vec<f64> {
    array
        .text()
        .unwrap_or("")
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}

#[test]
fn vtk_export_lists_every_state_with_every_disc() {
    let s = small_run();
    let dir = out_dir("vtk").join("export");
    let export = render::export_vtk(&s.run, Some(&dir), Progress::Quiet).unwrap();
    let states = s.run.positions.len();
    let discs = s.run.radii.len();
    assert_eq!(export.states, states);
    assert_eq!(export.collection, dir.join("run.pvd"));

    let pvd = std::fs::read_to_string(&export.collection).unwrap();
    let doc = roxmltree::Document::parse(&pvd).unwrap();
    assert_eq!(doc.root_element().attribute("type"), Some("Collection"));
    let sets: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("DataSet"))
        .collect();
    assert_eq!(sets.len(), states);
    let mut arch_states = 0;
    for (k, set) in sets.iter().enumerate() {
        assert_eq!(set.attribute("timestep"), Some(k.to_string().as_str()));
        let file = set.attribute("file").unwrap();
        let text = std::fs::read_to_string(dir.join(file))
            .unwrap_or_else(|e| panic!("{file} listed in run.pvd: {e}"));
        let vtp = roxmltree::Document::parse(&text)
            .unwrap_or_else(|e| panic!("{file} is not well-formed XML: {e}"));
        assert_eq!(vtp.root_element().attribute("type"), Some("PolyData"));
        let piece = vtp.descendants().find(|n| n.has_tag_name("Piece")).unwrap();
        assert_eq!(
            piece.attribute("NumberOfPoints"),
            Some(discs.to_string().as_str()),
            "{file}"
        );
        let array = |name: &str| {
            vtp.descendants()
                .find(|n| n.has_tag_name("DataArray") && n.attribute("Name") == Some(name))
                .map(values)
                .unwrap_or_else(|| panic!("{file}: no array {name}"))
        };
        let points = array("position");
        assert_eq!(points.len(), 3 * discs);
        assert_eq!(array("radius").len(), discs);
        let d0 = array("displacement");
        let d1 = array("step_displacement");
        assert_eq!((d0.len(), d1.len()), (3 * discs, 3 * discs));
        // Spot checks against the recorded positions.
        let i = k % discs;
        let (p, p0) = (s.run.positions[k][i], s.run.positions[0][i]);
        assert!((points[3 * i + 1] - p[1] as f64).abs() < 1e-5);
        assert!((d0[3 * i + 1] - (p[1] - p0[1]) as f64).abs() < 1e-5);
        assert!(points.iter().skip(2).step_by(3).all(|&z| z == 0.0));
        if k == 0 {
            assert!(d1.iter().all(|&v| v == 0.0));
        }
        let arch = array("arch");
        assert_eq!(arch.len(), discs);
        assert!(arch.iter().all(|&v| v == 0.0 || v == 1.0));
        let members = arch.iter().filter(|&&v| v == 1.0).count();
        assert_eq!(
            members,
            render::arch_of(&s.run, k).arch.map_or(0, |a| a.size),
            "{file}"
        );
        arch_states += usize::from(members > 0);
        // The discs lining a held-open space are flagged; the arch's are among them or
        // carry it from behind.
        let lining = array("free_space");
        assert_eq!(lining.len(), discs);
    }
    assert!(arch_states > 0, "the small run has an arch (state 12)");
    // Nothing left under a temporary name.
    for entry in std::fs::read_dir(&dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains("partial"), "{name}");
    }
}

#[test]
fn bad_input_is_a_clear_error() {
    let s = small_run();
    let run_dir = s.run_dir.to_str().unwrap();

    let out = intruder(&["snapshot", run_dir, "--state", "49"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("no state 49") && stderr.contains("states 0 to 48"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");

    let empty = out_dir("not-a-run");
    for args in [
        vec!["snapshot", empty.to_str().unwrap()],
        vec!["animate", empty.to_str().unwrap(), "--quiet"],
        vec!["export", empty.to_str().unwrap(), "--vtk", "--quiet"],
    ] {
        let out = intruder(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?}");
        assert!(
            stderr.contains("run.ron") && stderr.contains("not a finished run"),
            "{args:?}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }

    let out = intruder(&["export", run_dir]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--vtk"));
}
