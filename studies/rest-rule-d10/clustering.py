"""Whether the large avalanches at D = 10 come in bursts because of the threshold of N_A,
the rule of rest, or the flow itself.

For each ensemble folder given (run folders below it), from positions.npy alone:

- N_A(k; c): the discs that moved farther than c between rest states k-1 and k, for the
  study's c = one step (0.0625 d_g; checked against steps.csv's avalanche_size) and for
  2, 4 and 8 steps. A count of the fluctuations of a steady creep falls away as c grows;
  bursts of real rearrangements keep their large displacements;
- the share of steps above the ensemble's mean N_A(c), and of those the share followed by
  another such step in the same run, against the same sizes shuffled within each run and
  within each quarter of each run (2000 shuffles each, fixed seed; p: the share of
  shuffles at least as clustered);
- the mean displacement of the discs above the tip per step (|x| < D/2 + 2, y > 0), and
  the step's N_A(1 step) against it.

    .venv-dem/bin/python studies/rest-rule-d10/clustering.py ENS/d10 STRICT/d10
"""

import csv
import json
import sys
from pathlib import Path

import numpy as np

STEP = 0.0625
FACTORS = (1, 2, 4, 8)
SHUFFLES = 2000


def runs_of(folder: Path):
    return sorted(p.parent for p in folder.glob("*/run.json"))


def sizes(run: Path, factor: int):
    pos = np.load(run / "positions.npy").astype(np.float64)
    moved = np.linalg.norm(pos[1:] - pos[:-1], axis=2)
    return (moved > factor * STEP).sum(axis=1)


def recorded_sizes(run: Path):
    with open(run / "steps.csv", newline="") as f:
        return np.array([int(r["avalanche_size"]) for r in csv.DictReader(f)][1:])


def followed(events):
    """Of the steps with an event, the share whose next step (same run) has one too."""
    n = sum(e[:-1].sum() for e in events)
    k = sum((e[:-1] & e[1:]).sum() for e in events)
    return k / n if n else float("nan")


def shuffled(series, threshold, quarters, rng):
    out = []
    for _ in range(SHUFFLES):
        events = []
        for s in series:
            s = s.copy()
            if quarters:
                for part in np.array_split(np.arange(len(s)), 4):
                    s[part] = rng.permutation(s[part])
            else:
                s = rng.permutation(s)
            events.append(s > threshold)
        out.append(followed(events))
    return np.array(out)


def creep(run: Path, width: float):
    pos = np.load(run / "positions.npy").astype(np.float64)
    with open(run / "steps.csv", newline="") as f:
        tip = np.array([float(r["tip_y"]) for r in csv.DictReader(f)])
    above = (np.abs(pos[:-1, :, 0]) < width / 2 + 2) & (pos[:-1, :, 1] > tip[:-1, None])
    step_disp = np.linalg.norm(pos[1:] - pos[:-1], axis=2)
    return np.array([d[a].mean() for d, a in zip(step_disp, above)])


def main():
    rng = np.random.default_rng(7)
    for folder in map(Path, sys.argv[1:]):
        runs = runs_of(folder)
        info = json.loads((runs[0] / "run.json").read_text())
        width = info["scene"]["intruder"]["width"]
        solver = info["scene"]["solver"]
        print(
            f"{folder}: {len(runs)} runs, D = {width}, rest below "
            f"{solver['sleep_velocity']} d_g/s for {solver['sleep_time']} s"
        )
        same = all(np.array_equal(sizes(r, 1), recorded_sizes(r)) for r in runs)
        print(f"  N_A(1 step) from positions equals steps.csv's in every run: {same}")
        for factor in FACTORS:
            series = [sizes(r, factor) for r in runs]
            pooled = np.concatenate(series)
            threshold = pooled.mean()
            events = [s > threshold for s in series]
            rate = np.mean(np.concatenate(events))
            seen = followed(events)
            line = (
                f"  c = {factor} step{'s' if factor > 1 else ' '}: <N_A> {threshold:6.2f}, "
                f"share above {rate:.3f}, followed by another {seen:.3f}"
            )
            for quarters in (False, True):
                null = shuffled(series, threshold, quarters, rng)
                p = (np.sum(null >= seen) + 1) / (len(null) + 1)
                line += f"; shuffled {'in quarters' if quarters else 'in runs'} {null.mean():.3f} (p {p:.4f})"
            print(line)
        c = np.concatenate([creep(r, width) for r in runs])
        n = np.concatenate([sizes(r, 1) for r in runs])
        big = n > n.mean()
        print(
            f"  mean displacement above the tip per step {c.mean():.4f} d_g "
            f"(median {np.median(c):.4f}); in steps above <N_A> {c[big].mean():.4f}, "
            f"in the others {c[~big].mean():.4f}"
        )


if __name__ == "__main__":
    main()
