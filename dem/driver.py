#!/usr/bin/env python3
"""The DEM yardstick's driver: runs the LAMMPS deck of `intruder export SCENE --lammps`
through the quasistatic withdrawal and writes an ordinary run folder (docs/dem.md).

    ENV/bin/python dem/driver.py EXPORT_DIR --out RUN_DIR [--steps N] [--force]

ENV is the pinned environment of dem/requirements.txt:

    python3 -m venv .venv-dem && .venv-dem/bin/pip install -r dem/requirements.txt

The loop, for k = 1 .. steps: the intruder's tip moves down by one step at constant speed
(over the export's move time), then LAMMPS runs in windows until the rule of rest holds (no
point of any disc or lid faster than the scene's sleep velocity in enough consecutive
windows to cover the sleep time) or until the scene's bound in simulated time, which records
the step as unsettled; the rest state is then recorded. State 0 is the exported state
settled by the same rule before the first step, and until every lid is held up by its weight
within LID_BALANCE.

The run folder is the one `intruder run` writes (positions.npy, radii.npy, lids.npy,
steps.csv, run.json, then run.ron last), lengths in d_g, so `intruder figures`, `snapshot`, `export --vtk`
and `RecordedRun::load` read it unchanged; steps.csv's `substeps` are DEM time steps.
Every file is written under a temporary name and renamed into place. A checkpoint
(LAMMPS's write_restart, with the states so far) is kept while the run goes, so that the
same command continues a killed run; a finished run is never overwritten without --force.
"""

import argparse
import fcntl
import json
import math
import os
import sys
import time

CHECKPOINT = "checkpoint.json"
# How far a lid's load may stray from its weight at the DEM's state 0: rapier's rest states
# hold a lid within 0.2% (median) to 1.2% (p90) of its weight at D = 2.5.
LID_BALANCE = 0.01
LOCK = ".lock"


def ensure_mpi_library_path():
    """The lammps wheel loads libmpi.so.12 from the environment's lib/: the dynamic
    loader only sees it if LD_LIBRARY_PATH names that folder when the process starts, so
    the driver starts itself again with it set."""
    lib = os.path.join(sys.prefix, "lib")
    if not os.path.exists(os.path.join(lib, "libmpi.so.12")):
        return
    paths = os.environ.get("LD_LIBRARY_PATH", "").split(":")
    if lib in paths:
        return
    os.environ["LD_LIBRARY_PATH"] = ":".join([lib] + [p for p in paths if p])
    os.execv(sys.executable, [sys.executable] + sys.argv)


def fail(message):
    print(f"error: {message}", file=sys.stderr)
    sys.exit(1)


def write_atomic(path, write):
    """Writes `path` whole or not at all: `write(file)` fills a temporary file beside it,
    which is flushed to disk and renamed over the final name."""
    folder = os.path.dirname(os.path.abspath(path))
    tmp = os.path.join(folder, f".{os.path.basename(path)}.{os.getpid()}.partial")
    try:
        with open(tmp, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def write_text(path, text):
    write_atomic(path, lambda f: f.write(text.encode()))


def ron_float(x):
    """A float as RON (and Rust) reads it back."""
    x = float(x)
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(x)


class Overlaps:
    """Overlaps of a state at rest, measured as the project measures them
    (src/sim/contacts.rs): between discs, and of each disc with the walls, the floor
    outside the slot, the intruder and the lids; the largest and the mean over the
    overlapping contacts, d_g. A lid is the DEM's: its row of particles, whose rounded
    ends a box would not have."""

    def __init__(self, p):
        self.half_width = p["half_width"]
        self.floor_y = p["floor_y"]
        self.width = p["intruder_width"]
        self.lid_x = p["lid_x_ranges"]
        self.r_l = p["lid_particle_radius"]
        # Each lid's row: first centre's x, spacing and count, as the export laid it.
        self.rows = []
        for (x0, x1), (a, b) in zip(p["lid_x_ranges"], p["lid_ids"]):
            n = b - a + 1
            if n == 1:
                self.rows.append(((x0 + x1) / 2, 0.0, 1))
            else:
                self.rows.append((x0 + self.r_l, (x1 - x0 - 2 * self.r_l) / (n - 1), n))

    def __call__(self, np, pos, radii, tip_y, lid_bottoms):
        values = []
        # Disc pairs: sorted along x, neighbour k places on is compared while any pair
        # of the offset is within reach.
        order = np.argsort(pos[:, 0])
        xs, rs = pos[order], radii[order]
        reach = 2.0 * radii.max()
        for k in range(1, len(xs)):
            dx = xs[k:, 0] - xs[:-k, 0]
            near = dx < reach
            if not near.any():
                break
            dist = np.hypot(dx[near], xs[k:, 1][near] - xs[:-k, 1][near])
            o = rs[k:][near] + rs[:-k][near] - dist
            values.append(o[o > 0])
        x, y = pos[:, 0].astype(np.float64), pos[:, 1].astype(np.float64)
        r = radii.astype(np.float64)
        o = np.maximum(r - (self.half_width - x), r - (self.half_width + x))
        outside_slot = np.abs(x) > self.width / 2
        o = np.maximum(o, np.where(outside_slot, r - (y - self.floor_y), -np.inf))
        a = self.width / 2
        cy = tip_y - a
        d = np.where(y >= cy, np.hypot(x, y - cy) - a, np.abs(x) - a)
        o = np.maximum(o, r - d)
        for (first, spacing, n), b in zip(self.rows, lid_bottoms):
            cy = float(b) + self.r_l
            nearest = np.clip(np.round((x - first) / (spacing or 1.0)), 0, n - 1)
            for dj in range(-3, 4):
                cx = first + np.clip(nearest + dj, 0, n - 1) * spacing
                o = np.maximum(o, r + self.r_l - np.hypot(x - cx, y - cy))
        values.append(o[o > 0])
        v = np.concatenate(values) if values else np.zeros(0)
        if len(v) == 0:
            return 0.0, 0.0
        return float(v.max()), float(v.mean())


class Dem:
    """The LAMMPS instance of one run and the quantities the loop reads from it."""

    def __init__(self, export, p, restart=None, tip_y=0.0):
        from lammps import lammps

        self.np = __import__("numpy")
        self.p = p
        self.lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
        cwd = os.getcwd()
        # The deck names its files relative to the export folder.
        os.chdir(export)
        try:
            if restart is None:
                self.lmp.file(p["deck"])
            else:
                self.lmp.command("atom_modify map array")
                self.lmp.command(f"read_restart {restart}")
                self.lmp.file(p["model"])
        finally:
            os.chdir(cwd)
        self.set_tip(tip_y, tip_y, 0)
        # The deck sorted the band with the tip at its start; a resumed run's tip is lower.
        self.sort_intruder_band()
        self.discs = p["discs"]
        self.lid_first = [a for a, _ in p["lid_ids"]]
        self.window_time = p["window"] * p["dt"]
        self.weights = None

    def version(self):
        return str(self.lmp.version())

    def timestep(self):
        return int(self.lmp.extract_global("ntimestep"))

    def set_tip(self, start, end, start_step):
        """The tip goes from `start` to `end` at constant speed over the export's move
        time from time step `start_step` on, then stays (the region's displacement)."""
        n = self.p["move_steps"]
        self.lmp.command(
            f'variable tip_y equal "{start!r}+({end - start!r})*'
            f'ternary(step-{start_step}<{n},(step-{start_step})/{n},1)"'
        )

    def renew_bands(self):
        """The discs tested against the floor and the intruder: those within the margin
        of their reach. A disc faster than the margin per window could slip through, so
        the run stops rather than go on."""
        fastest = self.lmp.extract_compute("fastest_point", 0, 0)
        if fastest * self.window_time > self.p["band_margin"] / 2:
            raise RuntimeError(
                f"a disc moves at {fastest:.1f} d_g/s, fast enough to cross the bands' margin "
                f"({self.p['band_margin']} d_g) in one window: the pile is not quasistatic"
            )
        for group, region in (("near_floor", "floor_band"), ("near_intruder", "intruder_band")):
            self.lmp.command(f"group {group} clear")
            self.lmp.command(f"group {group} region {region}")
        self.sort_intruder_band()

    def sort_intruder_band(self):
        """The bar's fix takes the discs of the intruder's band whose centre lies below the
        tip's centre, the tip's fix the others (the deck's comment on the intruder)."""
        for group, how in (("below_tip", "region below_tip"),
                           ("near_bar", "intersect near_intruder below_tip"),
                           ("near_tip", "subtract near_intruder near_bar")):
            self.lmp.command(f"group {group} clear")
            self.lmp.command(f"group {group} {how}")

    def settle(self, max_steps, moving_until, lids_balanced=False):
        """Runs windows until the rule of rest holds or `max_steps` time steps have passed.
        Windows before `moving_until` (a time step: the end of the tip's move) do not
        count towards rest. With `lids_balanced`, rest also needs every lid to be held up
        by its weight within LID_BALANCE: the exported pile sinks into its DEM overlaps at
        once, and its lids ride it down and bounce on it with a period longer than the
        sleep time at speeds below the sleep velocity, so the speed rule alone can stop at
        a turning point where they are held by 0.87 to 1.14 of their weight (docs/dem.md).
        Returns (time steps, settled, centre speed at the end)."""
        p = self.p
        still = 0
        taken = 0
        while True:
            self.lmp.command(f"run {p['window']} pre no post no")
            taken += p["window"]
            self.renew_bands()
            moving = self.lmp.extract_fix("rest", 0, 0)
            if moving == 0 and self.timestep() >= moving_until:
                still += 1
            else:
                still = 0
            if still >= p["windows_needed"] and (not lids_balanced or self.lids_at_rest()):
                return taken, True, self.lmp.extract_compute("fastest_centre", 0, 0)
            if taken >= max_steps:
                return taken, False, self.lmp.extract_compute("fastest_centre", 0, 0)

    def lid_weights(self):
        """Each lid's weight in units of a small disc's (the discs share one density, so a
        small disc is the lightest disc)."""
        np = self.np
        ids = np.array(self.lmp.numpy.extract_atom("id"), dtype=np.int64)
        m = np.array(self.lmp.numpy.extract_atom("rmass"))[: len(ids)]
        small = m[(ids >= 1) & (ids <= self.discs)].min()
        return [m[(ids >= a) & (ids <= b)].sum() / small for a, b in self.p["lid_ids"]]

    def lids_at_rest(self):
        """Whether the network holds every lid up by its weight within LID_BALANCE."""
        if not self.p["lid_ids"]:
            return True
        if self.weights is None:
            self.weights = self.lid_weights()
        p = self.p
        row = loads(self.np, 0, self.network(), len(self.weights), -p["intruder_width"] / 2,
                    p["friction"], p["wall_friction"])
        held = row[-len(self.weights):]
        return all(abs(h / w - 1) <= LID_BALANCE for h, w in zip(held, self.weights))

    def state(self):
        """Disc centres (f32, the population's order) and lid bottoms (f32), d_g."""
        np = self.np
        ids = np.array(self.lmp.numpy.extract_atom("id"), dtype=np.int64)
        x = np.array(self.lmp.numpy.extract_atom("x"))
        pos = np.empty((ids.max() + 1, 2))
        pos[ids] = x[: len(ids), :2]
        discs = pos[1 : self.discs + 1].astype(np.float32)
        r_l = self.p["lid_particle_radius"]
        lids = np.array([pos[i, 1] - r_l for i in self.lid_first], dtype=np.float32)
        return discs, lids

    def radii(self):
        np = self.np
        ids = np.array(self.lmp.numpy.extract_atom("id"), dtype=np.int64)
        r = np.array(self.lmp.numpy.extract_atom("radius"))
        out = np.empty(ids.max() + 1)
        out[ids] = r[: len(ids)]
        return out[1 : self.discs + 1].astype(np.float32)

    def write_restart(self, path):
        self.lmp.command(f"write_restart {path}")

    def network(self):
        """The contact network of the state at rest, as the project's force files hold it
        (src/output/contacts.rs): arrays `bodies` (i32, two bodies a contact: a disc's
        index, or FLOOR -1, LEFT_WALL -2, RIGHT_WALL -3, INTRUDER -4, lid k -5-k),
        `points` (the contact point), `normals` (unit, from a towards b) and `forces` (the
        normal force, positive apart, and the tangential force on b along (-n_y, n_x)),
        forces in units of a small disc's weight.

        Between two particles: LAMMPS's pair/local (the offset x_i - x_j, the normal
        force, the tangential force on i including its dashpot and the Coulomb cap, which
        is what the pair style applies) with property/local's atom ids, row for row; the
        contact point is midway through the overlap. Against a wall, the floor or the
        intruder: each wall fix's per-atom contacts (the whole force of the wall on the
        disc, and the contact point on the wall), split along the normal from the contact
        point to the disc's centre. A row is a contact only while the disc overlaps the
        surface, so a disc that left a fix's band is never counted from an old row."""
        np = self.np
        from lammps import LMP_STYLE_ATOM, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY

        lmp = self.lmp
        w = self.p["weight_unit"]
        nlocal = int(lmp.extract_global("nlocal"))
        ids = np.array(lmp.numpy.extract_atom("id"), dtype=np.int64)[:nlocal]
        x = np.array(lmp.numpy.extract_atom("x"))[:nlocal, :2]
        r = np.array(lmp.numpy.extract_atom("radius"))[:nlocal]
        top = int(ids.max()) + 1
        pos, rad = np.zeros((top, 2)), np.zeros(top)
        pos[ids], rad[ids] = x, r
        body = np.full(top, -999, dtype=np.int64)
        body[1 : self.discs + 1] = np.arange(self.discs)
        for k, (a, b) in enumerate(self.p["lid_ids"]):
            body[a : b + 1] = -5 - k
        parts = []

        atoms = lmp.numpy.extract_compute("contact_atoms", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
        values = lmp.numpy.extract_compute("contact_forces", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
        if atoms is not None and values is not None and len(atoms):
            atoms = np.asarray(atoms).reshape(-1, 2).astype(np.int64)
            values = np.asarray(values).reshape(-1, 5)
            i, j = atoms[:, 0], atoms[:, 1]
            d = values[:, 0:2]
            dist = np.hypot(d[:, 0], d[:, 1])
            n = d / dist[:, None]
            t = np.stack([-n[:, 1], n[:, 0]], axis=1)
            f_n = values[:, 2] / w
            f_t = (values[:, 3] * t[:, 0] + values[:, 4] * t[:, 1]) / w
            overlap = rad[i] + rad[j] - dist
            point = pos[j] + n * (rad[j] - overlap / 2)[:, None]
            parts.append((np.stack([body[j], body[i]], axis=1), point, n, np.stack([f_n, f_t], axis=1)))

        # The intruder's two fixes: a disc counts with the one whose part of the surface its
        # centre faces (below the tip's centre: the bar), as the bands sorted it.
        centre = float(lmp.extract_variable("tip_y")) - self.p["intruder_width"] / 2
        below = x[:, 1] <= centre
        walls = (("walls", None, True), ("floor", -1, True), ("intruder_bar", -4, below),
                 ("intruder_tip", -4, ~below))
        for fix, wall, faces in walls:
            a = lmp.numpy.extract_fix(fix, LMP_STYLE_ATOM, LMP_TYPE_ARRAY)
            if a is None:
                continue
            a = np.asarray(a)[:nlocal]
            cp = a[:, 4:6]
            off = x - cp
            dist = np.hypot(off[:, 0], off[:, 1])
            touching = (a[:, 0] > 0) & (dist < r) & (dist > 0) & (ids <= self.discs) & faces
            if not touching.any():
                continue
            a, cp, off, dist = a[touching], cp[touching], off[touching], dist[touching]
            n = off / dist[:, None]
            t = np.stack([-n[:, 1], n[:, 0]], axis=1)
            f = a[:, 1:3] / w
            f_n = (f * n).sum(axis=1)
            f_t = (f * t).sum(axis=1)
            if wall is None:
                walls_of = np.where(cp[:, 0] < 0, -2, -3)
            else:
                walls_of = np.full(len(cp), wall)
            parts.append((np.stack([walls_of, body[ids[touching]]], axis=1), cp, n,
                          np.stack([f_n, f_t], axis=1)))

        if not parts:
            empty = np.zeros((0, 2))
            return (empty.astype(np.int32), empty.astype(np.float32),
                    empty.astype(np.float32), empty.astype(np.float32))
        return (np.concatenate([q[0] for q in parts]).astype(np.int32),
                np.concatenate([q[1] for q in parts]).astype(np.float32),
                np.concatenate([q[2] for q in parts]).astype(np.float32),
                np.concatenate([q[3] for q in parts]).astype(np.float32))


def load_parameters(export):
    path = os.path.join(export, "dem.json")
    try:
        with open(path) as f:
            p = json.load(f)
    except FileNotFoundError:
        fail(f"{path}: missing; make the export with `intruder export SCENE --lammps --out {export}`")
    except json.JSONDecodeError as e:
        fail(f"{path}: not the parameters of an export ({e})")
    if p.get("format") != 2:
        fail(f"{path}: format {p.get('format')}, this driver reads format 2; export again")
    return p


def export_fingerprint(export, p):
    """What a checkpoint must match: the export's files, byte for byte."""
    import hashlib

    h = hashlib.sha256()
    for name in ("dem.json", p["deck"], p["model"], "data.lammps", p["scene"], p["settings"]):
        with open(os.path.join(export, name), "rb") as f:
            h.update(f.read())
    return h.hexdigest()


def lock(out):
    """The operating system's lock on RUN/.lock, as `intruder run` takes it: a second
    writer of the folder is refused, and the lock dies with the process."""
    f = open(os.path.join(out, LOCK), "a+")
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        f.seek(0)
        holder = f.read().strip() or "unknown"
        fail(f"{out}: another process ({holder}) is writing this run folder")
    f.truncate(0)
    f.write(f"process {os.getpid()}\n")
    f.flush()
    return f


STEP_COLUMNS = [
    "step", "tip_y", "substeps", "sim_time", "wall_time", "avalanche_size", "settled",
    "max_overlap", "mean_overlap", "rest_speed",
]


def steps_csv(rows):
    lines = [",".join(STEP_COLUMNS)]
    for r in rows:
        lines.append(
            ",".join(
                "true" if r[c] is True else "false" if r[c] is False else
                (ron_float(r[c]) if isinstance(r[c], float) else str(r[c]))
                for c in STEP_COLUMNS
            )
        )
    return "\n".join(lines) + "\n"


LOAD_COLUMNS = [
    "step", "contacts", "at_coulomb_limit", "intruder_fx", "intruder_fy", "tip_fx", "tip_fy",
    "floor_normal", "floor_friction", "left_wall_normal", "left_wall_friction",
    "right_wall_normal", "right_wall_friction",
]

# A contact is at the Coulomb limit when |f_t| >= AT_LIMIT mu f_n (analysis::forces::AT_LIMIT).
AT_LIMIT = 0.999


def loads(np, step, network, lids, cap_centre_y, friction, wall_friction):
    """One row of forces.csv (output::contacts::Loads, made as analysis::forces::loads
    makes it): what the pile exerts on each support and what holds each lid up, m_g g.
    The DEM's Coulomb coefficients are its own: `friction` between particles (discs and
    lid particles), `wall_friction` against the walls, the floor and the intruder."""
    bodies, points, normals, forces = network
    n, (f_n, f_t) = normals.astype(np.float64), forces.astype(np.float64).T
    t = np.stack([-n[:, 1], n[:, 0]], axis=1)
    on_b = f_n[:, None] * n + f_t[:, None] * t
    a, b = bodies[:, 0], bodies[:, 1]
    mu = np.where((a >= 0) & ((b >= 0) | (b <= -5)) | (b >= 0) & (a <= -5), friction, wall_friction)
    limit = mu * f_n
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(limit > 0, np.abs(f_t) / limit, np.where(f_t == 0, 0.0, np.inf))
    share = float((ratio >= AT_LIMIT).mean()) if len(ratio) else 0.0

    def on(body_id):
        """The force on `body_id` of each contact it is in, and the contacts' points."""
        as_b, as_a = b == body_id, a == body_id
        return np.concatenate([on_b[as_b], -on_b[as_a]]), np.concatenate([points[as_b], points[as_a]])

    f, p = on(-4)
    intruder = f.sum(axis=0) if len(f) else np.zeros(2)
    tip = f[p[:, 1] >= cap_centre_y].sum(axis=0) if len(f) else np.zeros(2)
    f, _ = on(-1)
    floor = np.array([-f[:, 1].sum(), f[:, 0].sum()])
    f, _ = on(-2)
    left = np.array([-f[:, 0].sum(), -f[:, 1].sum()])
    f, _ = on(-3)
    right = np.array([f[:, 0].sum(), -f[:, 1].sum()])
    lid = [float(on(-5 - k)[0][:, 1].sum()) for k in range(lids)]
    return [step, len(bodies), share, *map(float, intruder), *map(float, tip), *map(float, floor),
            *map(float, left), *map(float, right), *lid]


def loads_csv(rows, lids):
    lines = [",".join(LOAD_COLUMNS + [f"lid_{k}" for k in range(lids)])]
    for r in rows:
        lines.append(",".join([str(r[0]), str(r[1])] + [repr(float(v)) for v in r[2:]]))
    return "\n".join(lines) + "\n"


def write_networks(np, out, networks):
    """contact_{bodies,points,normals,forces}.npy, then contact_offsets.npy (last: a folder
    with offsets has every array), the layout of src/output/contacts.rs."""
    offsets = np.zeros(len(networks) + 1, dtype=np.int64)
    offsets[1:] = np.cumsum([len(n[0]) for n in networks])
    for name, k, dtype in (("bodies", 0, np.int32), ("points", 1, np.float32),
                           ("normals", 2, np.float32), ("forces", 3, np.float32)):
        data = np.concatenate([n[k] for n in networks]).astype(dtype).reshape(-1, 2)
        write_atomic(os.path.join(out, f"contact_{name}.npy"), lambda f, d=data: np.save(f, d))
    write_atomic(os.path.join(out, "contact_offsets.npy"), lambda f: np.save(f, offsets))


def median(values):
    v = sorted(values)
    if not v:
        return 0.0
    n = len(v)
    return float(v[n // 2]) if n % 2 else (v[n // 2 - 1] + v[n // 2]) / 2.0


def run_totals(rows, withdrawal_wall_time):
    """The `totals` of run.ron and run.json (RunInfo's Totals in src/output/run_folder.rs)."""
    steps = rows[1:]
    substeps = sum(r["substeps"] for r in steps)
    wall = sum(r["wall_time"] for r in steps)
    return {
        "packing_wall_time": float(rows[0]["wall_time"]),
        "packing_substeps": int(rows[0]["substeps"]),
        "packing_settled": bool(rows[0]["settled"]),
        "withdrawal_wall_time": float(withdrawal_wall_time),
        "withdrawal_substeps": int(substeps),
        "unsettled_steps": sum(1 for r in steps if not r["settled"]),
        "median_step_wall_time": float(median(r["wall_time"] for r in steps)),
        "max_step_wall_time": float(max([r["wall_time"] for r in steps], default=0.0)),
        "median_step_substeps": float(median(r["substeps"] for r in steps)),
        "wall_time_per_substep": float(wall / substeps if substeps else 0.0),
        "max_overlap": float(max(r["max_overlap"] for r in rows)),
    }


def ron_value(v):
    """A number or flag of the totals as RON writes it."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return ron_float(v)
    return str(v)


def json_value(v):
    """JSON has no NaN or infinity: serde_json writes them as null, and so does this."""
    return None if isinstance(v, float) and not math.isfinite(v) else v


def run_ron(export, p, totals, states, discs, version):
    """run.ron: the scene and the model's settings as `intruder export` wrote them."""
    with open(os.path.join(export, p["scene"])) as f:
        scene = f.read().strip()
    with open(os.path.join(export, p["settings"])) as f:
        settings = f.read().strip()
    indent = lambda text: text.replace("\n", "\n    ")
    body = ",\n        ".join(f"{k}: {ron_value(v)}" for k, v in totals.items())
    return (
        "(\n"
        f"    scene: {indent(scene)},\n"
        f"    intruder_version: {json.dumps(p['intruder_version'])},\n"
        f"    rapier2d_version: \"none (DEM: LAMMPS)\",\n"
        f"    states: {states},\n"
        f"    discs: {discs},\n"
        f"    totals: (\n        {body},\n    ),\n"
        f"    source: Dem(\n        engine: \"LAMMPS\",\n        version: {json.dumps(version)},\n"
        f"        settings: {indent(indent(settings))},\n    ),\n"
        ")\n"
    )


def run_json(export, p, totals, states, discs, version):
    """run.json: the same record as run.ron, as serde_json writes a RunInfo."""
    with open(os.path.join(export, p["scene_json"])) as f:
        scene = json.load(f)
    with open(os.path.join(export, p["settings_json"])) as f:
        settings = json.load(f)
    record = {
        "scene": scene,
        "intruder_version": p["intruder_version"],
        "rapier2d_version": "none (DEM: LAMMPS)",
        "states": states,
        "discs": discs,
        "totals": {k: json_value(v) for k, v in totals.items()},
        "source": {"Dem": {"engine": "LAMMPS", "version": version, "settings": settings}},
    }
    return json.dumps(record, indent=2) + "\n"


def main():
    parser = argparse.ArgumentParser(
        description="Run the LAMMPS deck of `intruder export SCENE --lammps` through the "
        "quasistatic withdrawal into a run folder."
    )
    parser.add_argument("export", help="the folder that `intruder export --lammps` wrote")
    parser.add_argument("--out", required=True, help="the run folder to write")
    parser.add_argument("--steps", type=int, help="number of steps (default: the scene's)")
    parser.add_argument("--force", action="store_true", help="overwrite a finished run")
    parser.add_argument(
        "--checkpoint-interval", type=float, default=60.0,
        help="least wall-clock time between checkpoints, s (0: after every step)",
    )
    parser.add_argument("--quiet", action="store_true", help="no line per step")
    parser.add_argument(
        "--stop-after", type=int, metavar="K",
        help="(for tests) write a checkpoint at state K and stop with exit status 3, "
        "leaving what a run killed there leaves",
    )
    args = parser.parse_args()
    ensure_mpi_library_path()
    try:
        import numpy as np
        import lammps  # noqa: F401
    except ImportError as e:
        fail(
            f"{e}; the driver needs the pinned environment: python3 -m venv .venv-dem && "
            ".venv-dem/bin/pip install -r dem/requirements.txt, then run it with "
            ".venv-dem/bin/python"
        )
    export = os.path.abspath(args.export)
    out = os.path.abspath(args.out)
    p = load_parameters(export)
    steps = p["steps"] if args.steps is None else args.steps
    if steps < 0:
        fail(f"--steps {steps}: must be 0 or more")
    os.makedirs(out, exist_ok=True)
    held = lock(out)
    run_file = os.path.join(out, "run.ron")
    if os.path.exists(run_file):
        if not args.force:
            fail(f"{out}: a finished run is already there; pass --force to overwrite it, or --out to write elsewhere")
        # The old record goes first, so a crash now cannot leave a mix that looks finished.
        os.remove(run_file)
        if os.path.exists(os.path.join(out, "run.json")):
            os.remove(os.path.join(out, "run.json"))
    if args.force:
        remove_checkpoint(out)
    fingerprint = export_fingerprint(export, p)
    say = (lambda *a: None) if args.quiet else (lambda *a: print(*a, file=sys.stderr, flush=True))
    measure = Overlaps(p)
    dt, step_len = p["dt"], p["step"]

    ckpt = read_checkpoint(out, fingerprint, steps)
    if ckpt is None:
        dem = Dem(export, p)
        radii = dem.radii()
        t0 = time.time()
        n, settled, speed = dem.settle(p["max_state0_steps"], 0, lids_balanced=True)
        pos, lids = dem.state()
        mx, mean = measure(np, pos, radii, 0.0, lids)
        networks = [dem.network()]
        rows = [dict(step=0, tip_y=0.0, substeps=n, sim_time=n * dt, wall_time=time.time() - t0,
                     avalanche_size=0, settled=settled, max_overlap=mx, mean_overlap=mean,
                     rest_speed=float(speed))]
        states, lid_states = [pos], [lids]
        withdrawal_wall = 0.0
        say(f"state 0: {n} time steps, {rows[0]['wall_time']:.1f} s{'' if settled else ', UNSETTLED'}; "
            f"largest overlap {mx:.4f} d_g")
    else:
        k = len(ckpt["rows"]) - 1
        tip = ckpt["rows"][-1]["tip_y"]
        dem = Dem(export, p, restart=ckpt["restart"], tip_y=tip)
        radii = dem.radii()
        rows, states, lid_states = ckpt["rows"], list(ckpt["positions"]), list(ckpt["lids"])
        networks = ckpt["networks"]
        withdrawal_wall = ckpt["withdrawal_wall_time"]
        say(f"resumed from state {k} ({ckpt['restart']})")
    version = dem.version()
    last_checkpoint = time.time()
    started = time.time()
    for k in range(len(rows), steps + 1):
        t0 = time.time()
        start_tip, tip = -(k - 1) * step_len, -k * step_len
        s0 = dem.timestep()
        dem.set_tip(start_tip, tip, s0)
        n, settled, speed = dem.settle(
            p["max_step_steps"], s0 + p["move_steps"]
        )
        pos, lids = dem.state()
        moved = np.hypot(*(pos.astype(np.float64) - states[-1].astype(np.float64)).T)
        n_a = int((moved > step_len).sum())
        mx, mean = measure(np, pos, radii, tip, lids)
        rows.append(dict(step=k, tip_y=tip, substeps=n, sim_time=n * dt, wall_time=time.time() - t0,
                         avalanche_size=n_a, settled=settled, max_overlap=mx, mean_overlap=mean,
                         rest_speed=float(speed)))
        states.append(pos)
        lid_states.append(lids)
        networks.append(dem.network())
        say(f"step {k}/{steps}: N_A {n_a}, {n} time steps, {rows[-1]['wall_time']:.1f} s"
            f"{'' if settled else ', UNSETTLED'}")
        stop = args.stop_after == k
        if k < steps and (stop or time.time() - last_checkpoint >= args.checkpoint_interval):
            write_checkpoint(out, dem, fingerprint, steps, rows, states, lid_states, networks,
                             withdrawal_wall + time.time() - started)
            last_checkpoint = time.time()
        if stop:
            say(f"stopped after state {k}, as asked")
            sys.exit(3)
    withdrawal_wall += time.time() - started
    pos_all = np.stack(states).astype(np.float32)
    write_atomic(os.path.join(out, "positions.npy"), lambda f: np.save(f, pos_all))
    write_atomic(os.path.join(out, "radii.npy"), lambda f: np.save(f, radii.astype(np.float32)))
    lids_all = np.stack(lid_states).astype(np.float32).reshape(len(states), len(p["lid_ids"]))
    write_atomic(os.path.join(out, "lids.npy"), lambda f: np.save(f, lids_all))
    write_text(os.path.join(out, "steps.csv"), steps_csv(rows))
    write_networks(np, out, networks)
    half = p["intruder_width"] / 2
    load_rows = [loads(np, k, networks[k], len(p["lid_ids"]), rows[k]["tip_y"] - half,
                       p["friction"], p["wall_friction"]) for k in range(len(rows))]
    write_text(os.path.join(out, "forces.csv"), loads_csv(load_rows, len(p["lid_ids"])))
    totals = run_totals(rows, withdrawal_wall)
    record = (export, p, totals, len(rows), len(radii), version)
    write_text(os.path.join(out, "run.json"), run_json(*record))
    write_text(run_file, run_ron(*record))
    remove_checkpoint(out)
    unsettled = sum(1 for r in rows[1:] if not r["settled"])
    print(f"{out}: {len(rows) - 1} steps, {sum(r['substeps'] for r in rows[1:])} time steps, "
          f"{withdrawal_wall:.1f} s; {unsettled} unsettled; largest overlap "
          f"{max(r['max_overlap'] for r in rows):.4f} d_g")
    held.close()
    if unsettled or not rows[0]["settled"]:
        sys.exit(2)


def checkpoint_files(out, k):
    return (os.path.join(out, f"checkpoint-{k}.restart"), os.path.join(out, f"checkpoint-{k}.npz"))


def write_checkpoint(out, dem, fingerprint, steps, rows, states, lid_states, networks, wall):
    """The LAMMPS restart and the states so far under names of their own, then
    checkpoint.json naming them (renamed into place), then the older ones go."""
    import numpy as np

    k = len(rows) - 1
    restart, arrays = checkpoint_files(out, k)
    tmp = restart + ".partial"
    dem.write_restart(tmp)
    os.replace(tmp, restart)
    counts = np.array([len(n[0]) for n in networks], dtype=np.int64)
    joined = {f"network_{k}": np.concatenate([n[i] for n in networks]).reshape(-1, 2)
              for i, k in enumerate(("bodies", "points", "normals", "forces"))}
    write_atomic(arrays, lambda f: np.savez(f, positions=np.stack(states), lids=np.stack(lid_states),
                                            network_counts=counts, **joined))
    record = dict(fingerprint=fingerprint, steps=steps, state=k, restart=os.path.basename(restart),
                  arrays=os.path.basename(arrays), rows=rows, withdrawal_wall_time=wall)
    write_text(os.path.join(out, CHECKPOINT), json.dumps(record))
    for name in os.listdir(out):
        if name.startswith("checkpoint-") and name not in (record["restart"], record["arrays"]):
            os.remove(os.path.join(out, name))


def read_checkpoint(out, fingerprint, steps):
    """The checkpoint of this export, or None; one of another export is refused."""
    import numpy as np

    path = os.path.join(out, CHECKPOINT)
    if not os.path.exists(path):
        return None
    try:
        with open(path) as f:
            c = json.load(f)
        arrays = np.load(os.path.join(out, c["arrays"]))
        c["positions"] = [a for a in arrays["positions"]]
        c["lids"] = [a for a in arrays["lids"]]
        ends = np.concatenate([[0], np.cumsum(arrays["network_counts"])])
        parts = [arrays[f"network_{k}"] for k in ("bodies", "points", "normals", "forces")]
        c["networks"] = [tuple(q[ends[s]:ends[s + 1]] for q in parts) for s in range(len(ends) - 1)]
        c["restart"] = os.path.join(out, c["restart"])
    except (OSError, ValueError, KeyError) as e:
        fail(f"{path}: unreadable checkpoint ({e}); remove it to start the run afresh")
    if c["fingerprint"] != fingerprint:
        fail(f"{path}: belongs to a run of another export; use another --out, or --force to start afresh")
    if c["steps"] != steps:
        fail(f"{path}: a run of {c['steps']} steps; resume it with --steps {c['steps']}, or --force to start afresh")
    return c


def remove_checkpoint(out):
    for name in os.listdir(out):
        if name == CHECKPOINT or name.startswith("checkpoint-"):
            os.remove(os.path.join(out, name))


if __name__ == "__main__":
    try:
        main()
    except KeyboardInterrupt:
        fail("interrupted; run the same command again to continue from the last checkpoint")
    except Exception as e:  # LAMMPS reports its errors as plain exceptions
        if type(e).__module__.startswith("lammps") or type(e) in (Exception, RuntimeError):
            fail(f"{e}".strip())
        raise
