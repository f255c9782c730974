//! A run as files ParaView opens: one VTK XML PolyData file (`.vtp`) per rest state, the
//! contact network of each state beside it, and `.pvd` collections over them, so
//! ParaView reads the run as a time series.

use super::{arch_of, members, SeeingError};
use crate::analysis::arches::arch::StateArch;
use crate::output::atomic::write_atomic;
use crate::output::contacts::Contact;
use crate::output::progress::{bar, Progress};
use crate::output::record_error::RecordError;
use crate::output::run_folder::RecordedRun;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Name of the `.vtp` file of state `k` in an export.
pub fn vtk_state_file(k: usize) -> String {
    format!("state-{k:04}.vtp")
}

/// Name of the `.pvd` collection of an export.
pub const VTK_COLLECTION: &str = "run.pvd";

/// Name of the `.vtp` file of the contact network of state `k` in an export.
pub fn vtk_contacts_file(k: usize) -> String {
    format!("contacts-{k:04}.vtp")
}

/// Name of the `.pvd` collection of the contact networks of an export.
pub const VTK_CONTACTS_COLLECTION: &str = "contacts.pvd";

/// What [`export_vtk`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct VtkExport {
    /// The folder.
    pub dir: PathBuf,
    /// The `.pvd` collection.
    pub collection: PathBuf,
    /// Number of state files.
    pub states: usize,
    /// The collection of the contact networks (`None`: the run has no forces).
    pub contacts: Option<PathBuf>,
}

/// Writes one VTK XML PolyData file per rest state into `out` (default `RUN/vtk/`), and
/// the collection [`VTK_COLLECTION`] listing them with `timestep` = the state index.
///
/// Each state file holds one point per disc at its centre (`z = 0`), a vertex cell per
/// point, and the point data `radius` (`d_g`), `displacement` (since state 0, a 3-vector
/// with `z = 0`, `d_g`), `step_displacement` (since the previous state; zero in state 0)
/// `arch` (1 for the discs of the state's arch, else 0) and `free_space` (1 for the discs
/// lining the free space above the tip when it is held open, else 0); its field data hold
/// the `step`, the tip height `tip_y`, `N_A`, and the free space's area `free_area`
/// (`d_g^2`, 0 when none) and height `free_height` (`d_g`). The plain ASCII XML format, so that any
/// reader opens it; every file is written atomically, the collection last.
///
/// A run with forces gets, for every state whose network was kept, a second file
/// ([`vtk_contacts_file`]) and collection ([`VTK_CONTACTS_COLLECTION`]): one line cell per
/// contact, from a disc's centre to the other disc's centre, or to the contact point on a
/// boundary, with the cell data `normal_force` and `tangential_force` (`m_g g`), `force` (the
/// force on body `b`, a 3-vector) and the two bodies `body_a`, `body_b` (as in
/// `contact_bodies.npy`). ParaView draws the force chains by `Tube` filtering the lines with
/// their radius by `normal_force`.
///
/// Written by hand: the subset needed (points, vertices, point and field data) is a few
/// dozen lines, while the VTK crate on crates.io (`vtkio`: stable 0.6.3, 0.7 only as a
/// release candidate) brings compression libraries by default and writes no `.pvd`
/// collection.
pub fn export_vtk(
    run: &RecordedRun,
    out: Option<&Path>,
    progress: Progress,
) -> Result<VtkExport, SeeingError> {
    let dir = out.map_or_else(|| run.folder.dir.join("vtk"), Path::to_path_buf);
    std::fs::create_dir_all(&dir).map_err(|source| RecordError::Io {
        path: dir.clone(),
        source,
    })?;
    let states = run.positions.len();
    let progress = bar(
        progress,
        states as u64,
        "vtk       [{bar:40}] {pos}/{len} states  {elapsed_precise}",
    );
    for k in 0..states {
        let state = arch_of(run, k);
        let path = dir.join(vtk_state_file(k));
        write_atomic(&path, |w| write_vtp(w, run, k, &state))?;
        progress.inc(1);
    }
    let mut with_contacts = Vec::new();
    if let Some(forces) = &run.forces {
        for k in 0..states {
            let network = forces.networks.state(k);
            if network.is_empty() {
                continue;
            }
            let path = dir.join(vtk_contacts_file(k));
            write_atomic(&path, |w| write_contacts_vtp(w, run, k, network))?;
            with_contacts.push(k);
        }
    }
    progress.finish_and_clear();
    let contacts = if with_contacts.is_empty() {
        None
    } else {
        let path = dir.join(VTK_CONTACTS_COLLECTION);
        write_collection(&path, &with_contacts, vtk_contacts_file)?;
        Some(path)
    };
    let collection = dir.join(VTK_COLLECTION);
    write_collection(
        &collection,
        &(0..states).collect::<Vec<_>>(),
        vtk_state_file,
    )?;
    Ok(VtkExport {
        dir,
        collection,
        states,
        contacts,
    })
}

/// A `.pvd` collection of the files `file(k)` of states `states`, `timestep` = `k`.
pub(super) fn write_collection(
    path: &Path,
    states: &[usize],
    file: fn(usize) -> String,
) -> Result<(), crate::output::atomic::WriteError> {
    write_atomic(path, |w| {
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(
            w,
            r#"<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">"#
        )?;
        writeln!(w, "  <Collection>")?;
        for &k in states {
            writeln!(
                w,
                r#"    <DataSet timestep="{k}" group="" part="0" file="{}"/>"#,
                file(k)
            )?;
        }
        writeln!(w, "  </Collection>")?;
        writeln!(w, "</VTKFile>")
    })
}

/// The contact network of one state as VTK XML PolyData lines (ASCII).
pub(super) fn write_contacts_vtp(
    w: &mut impl Write,
    run: &RecordedRun,
    k: usize,
    network: &[Contact],
) -> std::io::Result<()> {
    // One VTK file, written section by section in the order the format lays them out.
    let pos = &run.positions[k];
    let end = |id: i32, c: &Contact| {
        usize::try_from(id)
            .ok()
            .and_then(|i| pos.get(i))
            .map_or([c.point[0] as f64, c.point[1] as f64], |p| {
                [p[0] as f64, p[1] as f64]
            })
    };
    let n = network.len();
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        w,
        r#"<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">"#
    )?;
    writeln!(w, "  <PolyData>")?;
    writeln!(
        w,
        r#"    <Piece NumberOfPoints="{}" NumberOfVerts="0" NumberOfLines="{n}" NumberOfStrips="0" NumberOfPolys="0">"#,
        2 * n
    )?;
    writeln!(
        w,
        r#"      <CellData Scalars="normal_force" Vectors="force">"#
    )?;
    for (name, value) in [
        (
            "normal_force",
            (|c: &Contact| c.normal_force) as fn(&Contact) -> f32,
        ),
        ("tangential_force", |c: &Contact| c.tangential_force),
    ] {
        data_array(w, "Float32", name, 1, |w| {
            for c in network {
                writeln!(w, "{}", finite(value(c) as f64))?;
            }
            Ok(())
        })?;
    }
    data_array(w, "Float32", "force", 3, |w| {
        for c in network {
            let f = c.force_on_b();
            writeln!(w, "{} {} 0", finite(f[0]), finite(f[1]))?;
        }
        Ok(())
    })?;
    for (name, body) in [
        ("body_a", (|c: &Contact| c.a) as fn(&Contact) -> i32),
        ("body_b", |c: &Contact| c.b),
    ] {
        data_array(w, "Int32", name, 1, |w| {
            write_rows(w, network.iter().map(body))
        })?;
    }
    writeln!(w, "      </CellData>")?;
    writeln!(w, "      <Points>")?;
    data_array(w, "Float32", "position", 3, |w| {
        for c in network {
            for p in [end(c.a, c), end(c.b, c)] {
                writeln!(w, "{} {} 0", finite(p[0]), finite(p[1]))?;
            }
        }
        Ok(())
    })?;
    writeln!(w, "      </Points>")?;
    writeln!(w, "      <Lines>")?;
    data_array(w, "Int32", "connectivity", 1, |w| {
        write_counting(w, 0, 2 * n)?;
        Ok(())
    })?;
    data_array(w, "Int32", "offsets", 1, |w| {
        write_rows(w, (0..n).map(|i| 2 * (i + 1)))
    })?;
    writeln!(w, "      </Lines>")?;
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </PolyData>")?;
    writeln!(w, "</VTKFile>")
}

/// One state as VTK XML PolyData (ASCII).
pub(super) fn write_vtp(
    w: &mut impl Write,
    run: &RecordedRun,
    k: usize,
    state: &StateArch,
) -> std::io::Result<()> {
    // One VTK file, written section by section in the order the format lays them out.
    let now = &run.positions[k];
    let first = &run.positions[0];
    let before = &run.positions[k.saturating_sub(1)];
    let n = now.len();
    let mut member = vec![0u8; n];
    for &i in members(state) {
        if let Some(m) = member.get_mut(i) {
            *m = 1;
        }
    }
    let mut lining = vec![0u8; n];
    if let Some(f) = state.free_space.as_ref().ok().filter(|f| f.held_open) {
        for i in f.lining() {
            if let Some(m) = lining.get_mut(i) {
                *m = 1;
            }
        }
    }
    let row = &run.steps[k];
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        w,
        r#"<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">"#
    )?;
    writeln!(w, "  <PolyData>")?;
    writeln!(w, "    <FieldData>")?;
    writeln!(
        w,
        r#"      <DataArray type="Int32" Name="step" NumberOfTuples="1" format="ascii">{k}</DataArray>"#
    )?;
    writeln!(
        w,
        r#"      <DataArray type="Float64" Name="tip_y" NumberOfTuples="1" format="ascii">{}</DataArray>"#,
        finite(row.tip_y)
    )?;
    writeln!(
        w,
        r#"      <DataArray type="Int32" Name="N_A" NumberOfTuples="1" format="ascii">{}</DataArray>"#,
        row.avalanche_size
    )?;
    for (name, value) in [("free_area", state.area()), ("free_height", state.height())] {
        writeln!(
            w,
            r#"      <DataArray type="Float64" Name="{name}" NumberOfTuples="1" format="ascii">{}</DataArray>"#,
            finite(value)
        )?;
    }
    writeln!(w, "    </FieldData>")?;
    writeln!(
        w,
        r#"    <Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="0">"#
    )?;
    writeln!(
        w,
        r#"      <PointData Scalars="radius" Vectors="displacement">"#
    )?;
    data_array(w, "Float32", "radius", 1, |w| {
        for r in &run.radii {
            writeln!(w, "{}", finite(*r as f64))?;
        }
        Ok(())
    })?;
    for (name, reference) in [("displacement", first), ("step_displacement", before)] {
        data_array(w, "Float32", name, 3, |w| {
            for (p, q) in now.iter().zip(reference) {
                writeln!(
                    w,
                    "{} {} 0",
                    finite((p[0] - q[0]) as f64),
                    finite((p[1] - q[1]) as f64)
                )?;
            }
            Ok(())
        })?;
    }
    for (name, flags) in [("arch", &member), ("free_space", &lining)] {
        data_array(w, "UInt8", name, 1, |w| write_rows(w, flags.iter()))?;
    }
    writeln!(w, "      </PointData>")?;
    writeln!(w, "      <Points>")?;
    data_array(w, "Float32", "position", 3, |w| {
        for p in now {
            writeln!(w, "{} {} 0", finite(p[0] as f64), finite(p[1] as f64))?;
        }
        Ok(())
    })?;
    writeln!(w, "      </Points>")?;
    writeln!(w, "      <Verts>")?;
    data_array(w, "Int32", "connectivity", 1, |w| {
        write_counting(w, 0, n)?;
        Ok(())
    })?;
    data_array(w, "Int32", "offsets", 1, |w| {
        write_counting(w, 1, n)?;
        Ok(())
    })?;
    writeln!(w, "      </Verts>")?;
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </PolyData>")?;
    writeln!(w, "</VTKFile>")
}

/// `start, start + 1, ...` (`n` integers), 32 to a line.
pub(super) fn write_counting(w: &mut impl Write, start: usize, n: usize) -> std::io::Result<()> {
    write_rows(w, (0..n).map(|i| start + i))
}

/// `values`, 32 to a line.
fn write_rows<T: std::fmt::Display>(
    w: &mut impl Write,
    values: impl IntoIterator<Item = T>,
) -> std::io::Result<()> {
    let values: Vec<String> = values.into_iter().map(|v| v.to_string()).collect();
    for line in values.chunks(32) {
        writeln!(w, "{}", line.join(" "))?;
    }
    Ok(())
}

/// One `DataArray` of VTK's type `kind`, `components` numbers per tuple, its values
/// written by `values`.
fn data_array<W: Write>(
    w: &mut W,
    kind: &str,
    name: &str,
    components: u8,
    values: impl FnOnce(&mut W) -> std::io::Result<()>,
) -> std::io::Result<()> {
    if components == 1 {
        writeln!(
            w,
            r#"        <DataArray type="{kind}" Name="{name}" format="ascii">"#
        )?;
    } else {
        writeln!(
            w,
            r#"        <DataArray type="{kind}" Name="{name}" NumberOfComponents="{components}" format="ascii">"#
        )?;
    }
    values(w)?;
    writeln!(w, "        </DataArray>")
}

/// A number as VTK's ASCII reader takes it: non-finite values (never in a sound run) are
/// written as `nan`, which it reads.
pub(super) fn finite(v: f64) -> String {
    if v.is_finite() {
        format!("{}", v as f32)
    } else {
        "nan".to_string()
    }
}
