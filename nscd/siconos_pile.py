"""The oracle of the contact-dynamics engine: a small pile of frictional discs in a box,
stepped by Siconos (INRIA) from a given state 0 with the same method as
`src/contact_dynamics` — Moreau-Jean theta-method, rigid discs, Signorini and Coulomb at
each contact with restitution 0 (`NewtonImpactFrictionNSL`), the 2D frictional contact
problem of each time step solved by NSGS — so that its positions, impulses and rest can be
compared with the engine's (tests/suite/siconos.rs, docs/contact-dynamics.md).

Usage (Debian's `python3-siconos`, importable by /usr/bin/python3):

    /usr/bin/python3 nscd/siconos_pile.py IN.json OUT.json

IN.json holds the pile: `radii` and `positions` (`[x, y]`, d_g) of the discs, optional
`velocities` (`[vx, vy, omega]`), `half_width` (the side walls stand at `x = +-half_width`,
the floor at `y = 0`), `mu` (one Coulomb coefficient for every contact), `gravity` (d_g/s^2),
`dt` (s), `theta`, `steps`, `tolerance` and `max_iterations` of NSGS. Masses are `pi r^2`
(unit areal density) and inertias `m r^2 / 2`, as the engine's tests have them.

OUT.json: the final `positions` and `velocities`, and per time step the largest speed of
a disc's point, the total impulse of the boundaries on the discs (`[x, y]`, from the
discs' change of momentum less gravity's impulse, so it needs no sign convention of the
contact frames), the floor's normal impulse, the active contacts and the NSGS iterations.

Contact detection is done here, once per time step, on a uniform grid: a pair enters the
problem as an interaction when its gap is below an alert distance (plus two time steps of
the fastest disc) and leaves it when its gap exceeds twice that; Siconos's Moreau-Jean
then activates the interactions whose gap predicted half a step ahead is closed, as the
engine does.
"""

import json
import math
import sys

import numpy as np
import siconos.kernel as sk
import siconos.numerics as sn
from siconos.mechanics.collision.bodies import Disk, DiskDiskR


def main(path_in, path_out):
    with open(path_in) as f:
        spec = json.load(f)
    radii = [float(r) for r in spec["radii"]]
    n = len(radii)
    pos0 = spec["positions"]
    vel0 = spec.get("velocities") or [[0.0, 0.0, 0.0]] * n
    half_width = float(spec["half_width"])
    mu = float(spec["mu"])
    g = float(spec["gravity"])
    h = float(spec["dt"])
    theta = float(spec["theta"])
    steps = int(spec["steps"])
    alert0 = float(spec.get("alert", 0.05))

    nsds = sk.NonSmoothDynamicalSystem(0.0, steps * h)
    discs = []
    mass = []
    for i in range(n):
        r = radii[i]
        m = math.pi * r * r
        d = Disk(
            r,
            m,
            np.array([pos0[i][0], pos0[i][1], 0.0]),
            np.array([float(v) for v in vel0[i]]),
        )
        d.setFExtPtr(np.array([0.0, -m * g, 0.0]))
        nsds.insertDynamicalSystem(d)
        discs.append(d)
        mass.append(m)
    mass = np.array(mass)
    law = sk.NewtonImpactFrictionNSL(0.0, 0.0, mu, 2)

    osi = sk.MoreauJeanOSI(theta)
    osnspb = sk.FrictionContact(2)
    so = osnspb.numericsSolverOptions()
    so.iparam[sn.SICONOS_IPARAM_MAX_ITER] = int(spec["max_iterations"])
    so.dparam[sn.SICONOS_DPARAM_TOL] = float(spec["tolerance"])
    sim = sk.TimeStepping(nsds, sk.TimeDiscretisation(0.0, h), osi, osnspb)

    # The boundaries as linear relations y = H q + b on a disc's (x, y, theta): the gap and
    # the slip of its contact point. (Siconos's DiskPlanR measured the gap to the origin
    # rather than to the plane in the probe, so the planes are written out.)
    def plane(name, r):
        if name == "floor":
            return [[0.0, 1.0, 0.0], [1.0, 0.0, r]], [-r, 0.0]
        if name == "left":
            return [[1.0, 0.0, 0.0], [0.0, 1.0, -r]], [half_width - r, 0.0]
        return [[-1.0, 0.0, 0.0], [0.0, 1.0, r]], [half_width - r, 0.0]

    def plane_gap(name, x, y, r):
        if name == "floor":
            return y - r
        if name == "left":
            return x + half_width - r
        return half_width - x - r

    planes = ("floor", "left", "right")
    live = {}  # key -> Interaction

    def state():
        q = np.array([[d.q()[0], d.q()[1]] for d in discs])
        v = np.array([[d.velocity()[0], d.velocity()[1], d.velocity()[2]] for d in discs])
        return q, v

    def update_interactions(q, v):
        vmax = float(np.max(np.hypot(v[:, 0], v[:, 1]))) if n else 0.0
        alert = alert0 + 2.0 * h * vmax
        keep_below = 2.0 * alert
        wanted = {}
        rmax = max(radii)
        size = 2.0 * rmax + keep_below
        cells = {}
        for i in range(n):
            c = (int(math.floor(q[i, 0] / size)), int(math.floor(q[i, 1] / size)))
            cells.setdefault(c, []).append(i)
        for i in range(n):
            cx = int(math.floor(q[i, 0] / size))
            cy = int(math.floor(q[i, 1] / size))
            for gx in (cx - 1, cx, cx + 1):
                for gy in (cy - 1, cy, cy + 1):
                    for j in cells.get((gx, gy), ()):
                        if j <= i:
                            continue
                        gap = math.hypot(q[j, 0] - q[i, 0], q[j, 1] - q[i, 1]) - radii[i] - radii[j]
                        wanted[(i, j)] = gap
            for name in planes:
                wanted[(i, name)] = plane_gap(name, q[i, 0], q[i, 1], radii[i])
        for key, gap in wanted.items():
            present = key in live
            if not present and gap < alert:
                i, other = key
                if isinstance(other, str):
                    H, b = plane(other, radii[i])
                    rel = sk.LagrangianLinearTIR(np.array(H), np.array(b))
                    inter = sk.Interaction(law, rel)
                    sim.link(inter, discs[i])
                else:
                    inter = sk.Interaction(law, DiskDiskR(radii[i], radii[other]))
                    sim.link(inter, discs[i], discs[other])
                live[key] = inter
            elif present and gap > keep_below:
                sim.unlink(live.pop(key))
        for key in [k for k in live if k not in wanted]:
            sim.unlink(live.pop(key))

    rows = []
    q, v = state()
    for _ in range(steps):
        update_interactions(q, v)
        v_before = v
        sim.computeOneStep()
        sim.nextStep()
        q, v = state()
        # Boundaries' impulse on the discs = change of momentum less gravity's impulse.
        dp = (mass[:, None] * (v[:, :2] - v_before[:, :2])).sum(axis=0)
        dp[1] += mass.sum() * g * h
        floor_rn = 0.0
        active = 0
        for key, inter in live.items():
            lam = inter.lambda_(1)
            if lam[0] != 0.0 or lam[1] != 0.0:
                active += 1
                if key[1] == "floor":
                    floor_rn += float(lam[0])
        speed = np.hypot(v[:, 0], v[:, 1]) + np.abs(v[:, 2]) * np.array(radii)
        residual = float(so.dparam[sn.SICONOS_DPARAM_RESIDU])
        rows.append(
            {
                "max_point_speed": float(speed.max()) if n else 0.0,
                "boundary_impulse": [float(dp[0]), float(dp[1])],
                "floor_normal_impulse": floor_rn,
                "active": active,
                "iterations": int(so.iparam[sn.SICONOS_IPARAM_ITER_DONE]),
                # No contact problem solved: no residual (JSON has no infinity).
                "error": residual if math.isfinite(residual) else None,
            }
        )
    out = {
        "engine": "siconos",
        "positions": q.tolist(),
        "velocities": v.tolist(),
        "weight_impulse": float(mass.sum() * g * h),
        "steps": rows,
    }
    with open(path_out, "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: siconos_pile.py IN.json OUT.json")
    main(sys.argv[1], sys.argv[2])
