//! The contact network of the rest states and the loads on the supports: the force files of
//! a run folder.
//!
//! ```text
//! <run>/contact_offsets.npy  i64 [states + 1]   the contacts of state k are rows
//!                                               offsets[k] .. offsets[k+1] of the arrays below
//!                                               (none for a state whose network was not kept)
//! <run>/contact_bodies.npy   i32 [contacts, 2]  the two bodies a, b: a disc's index in
//!                                               positions.npy, or a boundary (see [`body`])
//! <run>/contact_points.npy   f32 [contacts, 2]  the contact point, d_g
//! <run>/contact_normals.npy  f32 [contacts, 2]  unit normal, from a towards b
//! <run>/contact_forces.npy   f32 [contacts, 2]  normal and tangential force on b, m_g g
//! <run>/forces.csv           per rest state: the loads on the intruder, floor, walls, lids
//! ```
//!
//! The force that `a` exerts on `b` is `f_n n + f_t t`, with `t = (-n_y, n_x)` the normal
//! turned a quarter turn anticlockwise; `b` exerts the opposite on `a`. `f_n > 0` pushes the
//! bodies apart. Forces are in units of the weight `m_g g` of a small disc, so they read the
//! same at any density.

use crate::output::atomic::write_atomic;
use crate::output::record_error::RecordError;
use npyz::WriterBuilder;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The bodies a disc touches besides other discs, as they are numbered in
/// `contact_bodies.npy` (discs are `0 .. discs`, in the order of `positions.npy`).
pub mod body {
    /// The floor (both pieces, on either side of the slot).
    pub const FLOOR: i32 = -1;
    /// The side wall at `x = -width/2`.
    pub const LEFT_WALL: i32 = -2;
    /// The side wall at `x = +width/2`.
    pub const RIGHT_WALL: i32 = -3;
    /// The intruder (its bar and its round tip).
    pub const INTRUDER: i32 = -4;
    /// Lid `k` (numbered from the left, as in `lids.npy`) is `LID_0 - k`.
    pub const LID_0: i32 = -5;

    /// The number of lid `k`.
    pub fn lid(k: usize) -> i32 {
        LID_0 - k as i32
    }

    /// The lid a body number stands for, if it is one.
    pub fn lid_index(id: i32) -> Option<usize> {
        (id <= LID_0).then(|| (LID_0 - id) as usize)
    }
}

/// One contact of a rest state between two bodies.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// The first body (see [`body`]).
    pub a: i32,
    /// The second body.
    pub b: i32,
    /// The contact point, `d_g`.
    pub point: [f32; 2],
    /// Unit normal from `a` towards `b`.
    pub normal: [f32; 2],
    /// Normal force, `m_g g` (positive: the bodies push each other apart).
    pub normal_force: f32,
    /// Tangential (friction) force on `b` along `(-n_y, n_x)`, `m_g g`.
    pub tangential_force: f32,
}

impl Contact {
    /// The force that `a` exerts on `b`, `m_g g`.
    pub fn force_on_b(&self) -> [f64; 2] {
        let [nx, ny] = self.normal.map(f64::from);
        let (f_n, f_t) = (self.normal_force as f64, self.tangential_force as f64);
        [f_n * nx - f_t * ny, f_n * ny + f_t * nx]
    }

    /// The force this contact exerts on `body` (zero if `body` is neither of its two).
    pub fn force_on(&self, body: i32) -> [f64; 2] {
        let f = self.force_on_b();
        if body == self.b {
            f
        } else if body == self.a {
            [-f[0], -f[1]]
        } else {
            [0.0, 0.0]
        }
    }
}

/// Which rest states keep their whole contact network (the loads of `forces.csv` are
/// written for every state either way, except with `None`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum ContactsKept {
    /// Every rest state.
    #[default]
    All,
    /// State 0 and the last state only.
    Ends,
    /// No force files at all.
    None,
}

impl ContactsKept {
    /// Whether the network of `state` (of `last` + 1 states) is kept.
    pub fn keeps(self, state: usize, last: usize) -> bool {
        match self {
            ContactsKept::All => true,
            ContactsKept::Ends => state == 0 || state == last,
            ContactsKept::None => false,
        }
    }

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ContactsKept::All => "all",
            ContactsKept::Ends => "ends",
            ContactsKept::None => "none",
        }
    }
}

impl std::fmt::Display for ContactsKept {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for ContactsKept {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "all" => Ok(ContactsKept::All),
            "ends" => Ok(ContactsKept::Ends),
            "none" => Ok(ContactsKept::None),
            _ => Err(format!("`{s}`: expected all, ends or none")),
        }
    }
}

/// The loads of one rest state, every force in `m_g g`: what the pile (discs and lids)
/// exerts on each support, and what holds each lid up.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Loads {
    /// Index of the rest state.
    pub step: usize,
    /// Force-carrying contacts of the state.
    pub contacts: usize,
    /// Share of them at the Coulomb limit (sliding or about to slide, see
    /// `analysis::forces::loads::AT_LIMIT`).
    pub at_coulomb_limit: f64,
    /// Net force on the intruder, `x` and `y` (negative `y`: pushed down).
    pub intruder: [f64; 2],
    /// The part of it carried by the round tip (contacts above the centre of the cap).
    pub tip: [f64; 2],
    /// The floor: the weight it carries (downward push) and the horizontal friction force
    /// on it (`x`).
    pub floor: [f64; 2],
    /// The left wall: its normal load (outward push) and the weight its friction carries
    /// (downward force on it).
    pub left_wall: [f64; 2],
    /// The right wall, as the left one.
    pub right_wall: [f64; 2],
    /// For each lid: the upward force of its contacts (at rest, its weight).
    pub lids: Vec<f64>,
}

/// Names of the force files.
pub mod files {
    /// Where each state's contacts start.
    pub const OFFSETS: &str = "contact_offsets.npy";
    /// The two bodies of each contact.
    pub const BODIES: &str = "contact_bodies.npy";
    /// The contact points.
    pub const POINTS: &str = "contact_points.npy";
    /// The contact normals.
    pub const NORMALS: &str = "contact_normals.npy";
    /// The normal and tangential forces.
    pub const FORCES: &str = "contact_forces.npy";
    /// The loads of every state.
    pub const LOADS: &str = "forces.csv";
    /// The network files, in the order they are written.
    pub const NETWORK: [&str; 5] = [BODIES, POINTS, NORMALS, FORCES, OFFSETS];
    /// Every force file.
    pub const ALL: [&str; 6] = [BODIES, POINTS, NORMALS, FORCES, OFFSETS, LOADS];
}

/// The contact networks of a run: one list per rest state (empty when not kept).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Networks {
    /// `offsets[k] .. offsets[k+1]` are state `k`'s contacts.
    pub offsets: Vec<u64>,
    /// Every kept contact, state after state.
    pub contacts: Vec<Contact>,
}

impl Networks {
    /// Appends the contacts of rest state `step` of `steps` if `kept` keeps its network,
    /// else an empty state.
    pub fn push_kept(
        &mut self,
        kept: ContactsKept,
        step: usize,
        steps: usize,
        contacts: &[Contact],
    ) {
        if kept.keeps(step, steps) {
            self.push(contacts);
        } else {
            self.push(&[]);
        }
    }

    /// The contacts of rest state `k` (empty if it was not kept or does not exist).
    pub fn state(&self, k: usize) -> &[Contact] {
        match (self.offsets.get(k), self.offsets.get(k + 1)) {
            (Some(&a), Some(&b)) => &self.contacts[a as usize..b as usize],
            _ => &[],
        }
    }

    /// Number of states.
    pub fn states(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Appends the next state's network.
    pub fn push(&mut self, state: &[Contact]) {
        self.contacts.extend_from_slice(state);
        self.offsets.push(self.contacts.len() as u64);
    }

    /// Networks of the given states, one list per state.
    pub fn from_states<'a>(states: impl IntoIterator<Item = &'a [Contact]>) -> Networks {
        let mut n = Networks {
            offsets: vec![0],
            contacts: Vec::new(),
        };
        for s in states {
            n.contacts.extend_from_slice(s);
            n.offsets.push(n.contacts.len() as u64);
        }
        n
    }
}

fn invalid(path: &Path, reason: impl Into<String>) -> RecordError {
    RecordError::Invalid {
        path: path.to_owned(),
        reason: reason.into(),
    }
}

fn write_npy<T: npyz::Serialize + npyz::AutoSerialize + Copy>(
    path: &Path,
    shape: &[u64],
    data: impl Iterator<Item = T>,
) -> Result<(), RecordError> {
    write_atomic(path, |w| {
        let mut npy = npyz::WriteOptions::<T>::new()
            .default_dtype()
            .shape(shape)
            .writer(w)
            .begin_nd()?;
        npy.extend(data)?;
        npy.finish()
    })?;
    Ok(())
}

/// Writes the networks into `dir` (the offsets last, so that a folder with an offsets file
/// has every array).
pub fn write_networks(dir: &Path, n: &Networks) -> Result<(), RecordError> {
    let c = &n.contacts;
    let rows = c.len() as u64;
    write_npy(
        &dir.join(files::BODIES),
        &[rows, 2],
        c.iter().flat_map(|c| [c.a, c.b]),
    )?;
    write_npy(
        &dir.join(files::POINTS),
        &[rows, 2],
        c.iter().flat_map(|c| c.point),
    )?;
    write_npy(
        &dir.join(files::NORMALS),
        &[rows, 2],
        c.iter().flat_map(|c| c.normal),
    )?;
    write_npy(
        &dir.join(files::FORCES),
        &[rows, 2],
        c.iter().flat_map(|c| [c.normal_force, c.tangential_force]),
    )?;
    write_npy(
        &dir.join(files::OFFSETS),
        &[n.offsets.len() as u64],
        n.offsets.iter().map(|&o| o as i64),
    )
}

/// The lid columns of `forces.csv` for `lids` lids.
fn header(lids: usize) -> Vec<String> {
    let mut h: Vec<String> = [
        "step",
        "contacts",
        "at_coulomb_limit",
        "intruder_fx",
        "intruder_fy",
        "tip_fx",
        "tip_fy",
        "floor_normal",
        "floor_friction",
        "left_wall_normal",
        "left_wall_friction",
        "right_wall_normal",
        "right_wall_friction",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    h.extend((0..lids).map(|k| format!("lid_{k}")));
    h
}

/// Writes `forces.csv`: one row per rest state.
pub fn write_loads(dir: &Path, rows: &[Loads]) -> Result<(), RecordError> {
    let lids = rows.first().map_or(0, |r| r.lids.len());
    write_atomic(&dir.join(files::LOADS), |w| {
        let mut csv = csv::Writer::from_writer(w);
        csv.write_record(header(lids))?;
        for r in rows {
            let mut rec = vec![r.step.to_string(), r.contacts.to_string()];
            let values = [r.at_coulomb_limit]
                .into_iter()
                .chain(r.intruder)
                .chain(r.tip)
                .chain(r.floor)
                .chain(r.left_wall)
                .chain(r.right_wall)
                .chain(r.lids.iter().copied());
            rec.extend(values.map(|v| v.to_string()));
            csv.write_record(rec)?;
        }
        csv.flush()
    })?;
    Ok(())
}

/// Reads `forces.csv` of a run of `states` states and `lids` lids.
pub fn read_loads(dir: &Path, states: usize, lids: usize) -> Result<Vec<Loads>, RecordError> {
    let path = dir.join(files::LOADS);
    let file = std::fs::File::open(&path).map_err(|source| RecordError::Io {
        path: path.clone(),
        source,
    })?;
    let mut reader = csv::Reader::from_reader(file);
    let expected = header(lids);
    let got: Vec<String> = reader
        .headers()
        .map_err(|e| invalid(&path, format!("not a load table: {e}")))?
        .iter()
        .map(String::from)
        .collect();
    if got != expected {
        return Err(invalid(
            &path,
            format!("columns {got:?}, expected {expected:?} ({lids} lids)"),
        ));
    }
    let mut rows = Vec::new();
    for (k, rec) in reader.records().enumerate() {
        let rec = rec.map_err(|e| invalid(&path, format!("state {k}: {e}")))?;
        let num = |i: usize| -> Result<f64, RecordError> {
            rec[i]
                .parse::<f64>()
                .map_err(|e| invalid(&path, format!("state {k}, {}: {e}", expected[i])))
        };
        let step = rec[0]
            .parse::<usize>()
            .map_err(|e| invalid(&path, format!("state {k}, step: {e}")))?;
        if step != k {
            return Err(invalid(&path, format!("row {k} is state {step}")));
        }
        rows.push(Loads {
            step,
            contacts: num(1)? as usize,
            at_coulomb_limit: num(2)?,
            intruder: [num(3)?, num(4)?],
            tip: [num(5)?, num(6)?],
            floor: [num(7)?, num(8)?],
            left_wall: [num(9)?, num(10)?],
            right_wall: [num(11)?, num(12)?],
            lids: (0..lids).map(|l| num(13 + l)).collect::<Result<_, _>>()?,
        });
    }
    if rows.len() != states {
        return Err(invalid(
            &path,
            format!(
                "{} states, but run.ron says {states} (truncated after state {})",
                rows.len(),
                rows.len().saturating_sub(1)
            ),
        ));
    }
    Ok(rows)
}

/// Length of a `.npy` file's magic string and header (format 1: a 2-byte header length,
/// later formats 4 bytes).
fn npy_header_len(bytes: &[u8]) -> usize {
    match bytes.get(6) {
        Some(1) if bytes.len() >= 10 => 10 + u16::from_le_bytes([bytes[8], bytes[9]]) as usize,
        Some(_) if bytes.len() >= 12 => {
            12 + u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize
        }
        _ => bytes.len(),
    }
}

/// Reads one `[rows, 2]` array of the network, checking its shape against the offsets.
fn read_pairs<T: npyz::Deserialize>(
    path: &Path,
    rows: u64,
    offsets: &[u64],
) -> Result<Vec<T>, RecordError> {
    let bytes = std::fs::read(path).map_err(|source| RecordError::Io {
        path: path.to_owned(),
        source,
    })?;
    let npy = npyz::NpyFile::new(&bytes[..])
        .map_err(|e| invalid(path, format!("not a .npy array: {e}")))?;
    let shape = npy.shape().to_vec();
    if shape != [rows, 2] {
        return Err(invalid(
            path,
            format!(
                "shape {shape:?}, but contact_offsets.npy counts {rows} contacts (expected [{rows}, 2])"
            ),
        ));
    }
    // The contacts whose two values are whole in the file (every element is 4 bytes), to
    // name the state where a cut-short file ends.
    let whole = (bytes.len().saturating_sub(npy_header_len(&bytes)) / 8) as u64;
    let truncated = |got: u64| {
        let state = offsets.partition_point(|&o| o <= got).saturating_sub(1);
        invalid(
            path,
            format!("truncated: {got} of {rows} contacts whole, state {state} is cut short"),
        )
    };
    let data: Vec<T> = npy.into_vec().map_err(|_| truncated(whole.min(rows)))?;
    if data.len() as u64 != 2 * rows {
        return Err(truncated(data.len() as u64 / 2));
    }
    Ok(data)
}

/// Reads the networks of a run of `states` states, `discs` discs and `lids` lids, checking
/// them against these counts: every file is whole, every body number names a disc or a
/// boundary of the run, every force and point is finite. Errors name the file and the state.
pub fn read_networks(
    dir: &Path,
    states: usize,
    discs: usize,
    lids: usize,
) -> Result<Networks, RecordError> {
    let path = dir.join(files::OFFSETS);
    let bytes = std::fs::read(&path).map_err(|source| RecordError::Io {
        path: path.clone(),
        source,
    })?;
    let npy = npyz::NpyFile::new(&bytes[..])
        .map_err(|e| invalid(&path, format!("not a .npy array: {e}")))?;
    let offsets: Vec<i64> = npy
        .into_vec()
        .map_err(|e| invalid(&path, format!("unreadable i64 data: {e}")))?;
    if offsets.len() != states + 1 {
        return Err(invalid(
            &path,
            format!(
                "{} offsets, but run.ron says {states} states (expected {})",
                offsets.len(),
                states + 1
            ),
        ));
    }
    if offsets[0] != 0 {
        return Err(invalid(&path, "the first offset is not 0"));
    }
    if let Some(k) = offsets.windows(2).position(|w| w[1] < w[0]) {
        return Err(invalid(
            &path,
            format!(
                "state {k}: the offsets decrease ({} then {})",
                offsets[k],
                offsets[k + 1]
            ),
        ));
    }
    let offsets: Vec<u64> = offsets.iter().map(|&o| o as u64).collect();
    let rows = *offsets.last().unwrap_or(&0);
    let bodies: Vec<i32> = read_pairs(&dir.join(files::BODIES), rows, &offsets)?;
    let points: Vec<f32> = read_pairs(&dir.join(files::POINTS), rows, &offsets)?;
    let normals: Vec<f32> = read_pairs(&dir.join(files::NORMALS), rows, &offsets)?;
    let forces: Vec<f32> = read_pairs(&dir.join(files::FORCES), rows, &offsets)?;
    let lowest = body::lid(lids) + 1;
    let mut contacts = Vec::with_capacity(rows as usize);
    for i in 0..rows as usize {
        let state = offsets.partition_point(|&o| o <= i as u64) - 1;
        let (a, b) = (bodies[2 * i], bodies[2 * i + 1]);
        for id in [a, b] {
            if id >= discs as i32 || id < lowest {
                return Err(invalid(
                    &dir.join(files::BODIES),
                    format!(
                        "state {state}, contact {i}: body {id} is neither one of the {discs} discs of positions.npy nor a boundary of the run ({lids} lids)"
                    ),
                ));
            }
        }
        let values = [
            points[2 * i],
            points[2 * i + 1],
            normals[2 * i],
            normals[2 * i + 1],
            forces[2 * i],
            forces[2 * i + 1],
        ];
        if values.iter().any(|v| !v.is_finite()) {
            return Err(invalid(
                &dir.join(files::FORCES),
                format!("state {state}, contact {i}: a point, normal or force is not finite"),
            ));
        }
        contacts.push(Contact {
            a,
            b,
            point: [values[0], values[1]],
            normal: [values[2], values[3]],
            normal_force: values[4],
            tangential_force: values[5],
        });
    }
    Ok(Networks { offsets, contacts })
}

/// The force record of a run folder: its loads and its (possibly partial) contact networks.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedForces {
    /// Which states kept their network (`None`: not said, as in a run folder written by
    /// another program).
    pub kept: Option<ContactsKept>,
    /// The loads of every rest state.
    pub loads: Vec<Loads>,
    /// The contact networks.
    pub networks: Networks,
}

/// The force record of a run folder, `None` when it has none (runs recorded before forces
/// were, imported experiments, DEM runs, runs made with `--contacts none`).
pub fn read(
    dir: &Path,
    kept: Option<ContactsKept>,
    states: usize,
    discs: usize,
    lids: usize,
) -> Result<Option<RecordedForces>, RecordError> {
    if kept == Some(ContactsKept::None) {
        return Ok(None);
    }
    let has_loads = dir.join(files::LOADS).is_file();
    let has_network = dir.join(files::OFFSETS).is_file();
    if !has_loads && !has_network {
        return Ok(None);
    }
    let loads = read_loads(dir, states, lids)?;
    let networks = if has_network {
        read_networks(dir, states, discs, lids)?
    } else {
        Networks::from_states(std::iter::repeat_n(&[][..], states))
    };
    Ok(Some(RecordedForces {
        kept,
        loads,
        networks,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn contact(a: i32, b: i32, f: f32) -> Contact {
        Contact {
            a,
            b,
            point: [0.5, 1.0],
            normal: [0.0, 1.0],
            normal_force: f,
            tangential_force: 0.1 * f,
        }
    }

    fn sample() -> (Networks, Vec<Loads>) {
        let s0 = [contact(0, 1, 1.0), contact(body::FLOOR, 0, 2.0)];
        let s2 = [contact(1, body::lid(1), 0.5)];
        let n = Networks::from_states([&s0[..], &[][..], &s2[..]]);
        let loads = (0..3)
            .map(|step| Loads {
                step,
                lids: vec![1.0, 2.0],
                ..Loads::default()
            })
            .collect();
        (n, loads)
    }

    #[test]
    fn networks_and_loads_read_back_as_written() {
        let dir = tempfile::tempdir().unwrap();
        let (n, loads) = sample();
        write_networks(dir.path(), &n).unwrap();
        write_loads(dir.path(), &loads).unwrap();
        let back = read(dir.path(), Some(ContactsKept::All), 3, 2, 2)
            .unwrap()
            .unwrap();
        assert_eq!(back.networks, n);
        assert_eq!(back.loads, loads);
        assert_eq!(back.networks.state(2), &n.contacts[2..3]);
        assert!(back.networks.state(1).is_empty());
        assert!(read(tempfile::tempdir().unwrap().path(), None, 3, 2, 2)
            .unwrap()
            .is_none());
    }

    #[test]
    fn the_force_on_b_is_the_normal_and_the_tangent_a_quarter_turn_on() {
        let c = Contact {
            normal: [1.0, 0.0],
            normal_force: 2.0,
            tangential_force: 0.5,
            ..contact(0, 1, 0.0)
        };
        assert_eq!(c.force_on(1), [2.0, 0.5]);
        assert_eq!(c.force_on(0), [-2.0, -0.5]);
        assert_eq!(c.force_on(7), [0.0, 0.0]);
    }

    #[test]
    fn damaged_force_files_are_refused_naming_the_file_and_the_state() {
        let dir = tempfile::tempdir().unwrap();
        let (n, loads) = sample();
        write_networks(dir.path(), &n).unwrap();
        write_loads(dir.path(), &loads).unwrap();
        // A body beyond the discs of positions.npy: the run has one disc, not two.
        let err = read(dir.path(), None, 3, 1, 2).unwrap_err().to_string();
        assert!(
            err.contains(files::BODIES) && err.contains("state 0") && err.contains("body 1"),
            "{err}"
        );
        // A lid the run does not have.
        let err = read(dir.path(), None, 3, 2, 1).unwrap_err().to_string();
        assert!(err.contains(files::LOADS), "{err}");
        // Another number of states than positions.npy's.
        let err = read(dir.path(), None, 4, 2, 2).unwrap_err().to_string();
        assert!(err.contains(files::LOADS) && err.contains("4"), "{err}");
        // The forces cut short in the last state.
        let forces = dir.path().join(files::FORCES);
        let bytes = std::fs::read(&forces).unwrap();
        std::fs::write(&forces, &bytes[..bytes.len() - 6]).unwrap();
        let err = read(dir.path(), None, 3, 2, 2).unwrap_err().to_string();
        assert!(
            err.contains(files::FORCES) && err.contains("truncated") && err.contains("state 2"),
            "{err}"
        );
        // The load table cut short.
        write_networks(dir.path(), &n).unwrap();
        let csv = dir.path().join(files::LOADS);
        let text = std::fs::read_to_string(&csv).unwrap();
        let cut: Vec<&str> = text.lines().take(3).collect();
        std::fs::write(&csv, cut.join("\n")).unwrap();
        let err = read(dir.path(), None, 3, 2, 2).unwrap_err().to_string();
        assert!(
            err.contains(files::LOADS) && err.contains("truncated after state 1"),
            "{err}"
        );
    }
}
