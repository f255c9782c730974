"""How much of its friction each contact uses at rest, from the contact files of ensembles.

For each class of contact (disc-disc, disc-side wall, disc-floor, the intruder's bar, its
round tip) in state 0, in the middle state and in the last state of every run: the median
of |f_t| / (mu f_n) (0: no friction, 1: at the Coulomb limit) and the share of contacts
below 0.01 of the limit, with mu the contact's coefficient as the engine has it (rapier:
the mean of the two surfaces'; the DEM: `wall_friction` against a wall, the floor or the
intruder). For the bar (the intruder's contacts below the centre of its cap) also its
horizontal load, the vertical force of its friction on the intruder over every state (+ up:
the discs hold the intruder up), and the shares of its contacts at the limit and holding
the intruder up. And how far the discs are from balance when their friction forces are
left out: the median of |net force| / weight over the discs of a state. Means over runs,
with their standard errors (over the runs that have such contacts).

    .venv-dem/bin/python studies/friction-at-rest/friction_at_rest.py R4000/d2.5 DEM/d2.5
"""

import csv
import json
import sys
from pathlib import Path

import numpy as np

FLOOR, LEFT, RIGHT, INTRUDER = -1, -2, -3, -4


def run_numbers(run: Path) -> dict[str, float]:
    info = json.loads((run / "run.json").read_text())
    scene, material = info["scene"], info["scene"]["material"]
    dem = isinstance(info.get("source"), dict) and "Dem" in info["source"]
    cap_centre = scene["intruder"]["width"] / 2
    with open(run / "steps.csv", newline="") as f:
        tip_y = np.array([float(r["tip_y"]) for r in csv.DictReader(f)])
    offsets = np.load(run / "contact_offsets.npy")
    bodies = np.load(run / "contact_bodies.npy")
    points = np.load(run / "contact_points.npy")
    normals = np.load(run / "contact_normals.npy")
    f_n, f_t = np.load(run / "contact_forces.npy").T.astype(np.float64)
    states = len(offsets) - 1
    state = np.repeat(np.arange(states), np.diff(offsets))

    between_discs = (bodies >= 0).all(axis=1)
    lid = (bodies <= -5).any(axis=1)
    # rapier gives a contact the mean of its two surfaces' coefficients; the DEM gives one
    # with a wall, the floor or the intruder the material's wall_friction.
    against_surface = 0.5 * (material["friction"] + material["wall_friction"])
    if dem:
        against_surface = material["wall_friction"]
    mu = np.where(between_discs | lid, material["friction"], against_surface)
    used = np.abs(f_t) / (mu * np.maximum(f_n, 1e-12))
    on_intruder = (bodies == INTRUDER).any(axis=1)
    bar = on_intruder & (points[:, 1] < tip_y[state] - cap_centre)
    classes = {
        "disc-disc": between_discs,
        "side walls": ((bodies == LEFT) | (bodies == RIGHT)).any(axis=1),
        "floor": (bodies == FLOOR).any(axis=1),
        "bar": bar,
        "tip": on_intruder & ~bar,
    }
    out = {}
    for name, k in [("state 0", 0), ("middle", states // 2), ("last", states - 1)]:
        for cls, sel in classes.items():
            u = used[sel & (state == k)]
            out[f"{cls}, {name}: median share of the limit used"] = np.median(u) if len(u) else np.nan
            out[f"{cls}, {name}: share of contacts below 0.01 of it"] = (u < 0.01).mean() if len(u) else np.nan

    # How far each disc is from balance with its contacts' normal forces alone: 0 where
    # friction is not needed to hold it.
    weight = (2 * np.load(run / "radii.npy").astype(np.float64)) ** 2  # m_g g
    tangents = np.stack([-normals[:, 1], normals[:, 0]], axis=1)
    for name, k in [("state 0", 0), ("middle", states // 2), ("last", states - 1)]:
        for label, friction in [("every force", 1.0), ("normal forces alone", 0.0)]:
            rows = slice(offsets[k], offsets[k + 1])
            push = f_n[rows, None] * normals[rows] + friction * f_t[rows, None] * tangents[rows]
            net = np.zeros((len(weight), 2))
            net[:, 1] = -weight
            for side, sign in [(1, 1.0), (0, -1.0)]:
                disc = bodies[rows, side] >= 0
                np.add.at(net, bodies[rows, side][disc], sign * push[disc])
            out[f"balance with {label}, {name}: median residual / weight"] = np.median(
                np.linalg.norm(net, axis=1) / weight
            )

    n, fn, ft = normals[bar], f_n[bar], f_t[bar]
    t = np.stack([-n[:, 1], n[:, 0]], axis=1)
    # a pushes b with f_n n + f_t t; the force on the intruder is minus that where it is b.
    sign = np.where(bodies[bar, 0] == INTRUDER, -1.0, 1.0)[:, None]
    normal_part, friction_part = fn[:, None] * n * sign, ft[:, None] * t * sign
    out["bar: horizontal load (m_g g)"] = np.abs(normal_part[:, 0] + friction_part[:, 0]).sum() / states
    out["bar: friction on the intruder, + up (m_g g)"] = (normal_part[:, 1] + friction_part[:, 1]).sum() / states
    out["bar: median share of the limit used, every state"] = np.median(used[bar])
    out["bar: share of contacts at the limit (0.999), every state"] = (used[bar] >= 0.999).mean()
    out["bar: share of contacts holding the intruder up"] = (friction_part[:, 1] > 0).mean()
    return out


for root in map(Path, sys.argv[1:]):
    runs = sorted(p for p in root.iterdir() if (p / "contact_offsets.npy").exists())
    rows = [run_numbers(r) for r in runs]
    print(f"{root} ({len(runs)} run{'' if len(runs) == 1 else 's'})")
    for key in rows[0]:
        a = np.array([r[key] for r in rows])
        a = a[np.isfinite(a)]  # a run whose tip touches no disc in that state has none
        err = a.std(ddof=1) / np.sqrt(len(a)) if len(a) > 1 else float("nan")
        missing = len(rows) - len(a)
        without = f" ({missing} run{'' if missing == 1 else 's'} without such contacts)" if len(a) < len(rows) else ""
        print(f"  {key:66s} {a.mean() if len(a) else np.nan:9.4g} ± {err:.2g}{without}")
