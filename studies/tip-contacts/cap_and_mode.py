"""The maximum of the avalanche-size distribution against the discs touching the tip's cap.

The study notes that at D = 10 the distribution of N_A has a maximum near the number of
discs in contact with the tip. For each ensemble folder given (run folders below it):

- the discs touching the cap: in each rest state, the distinct discs with a contact on the
  intruder (body -4 in contact_bodies.npy) whose contact point lies above the cap's centre
  (y > tip_y - D/2); the median over the states of each run, then the mean over runs with
  its standard error;
- the same from the positions alone (discs within 0.02 d_g of the cap), the check;
- the mode of N_A: the maximum of the probability of N_A > 0 per whole number in
  logarithmic bins (5 per decade, each bin's share over the whole numbers it holds, as
  `intruder figures` draws the waits), pooled over runs, and the bin's range; its spread
  from 1000 bootstrap resamples of the runs (the 16th and 84th percentiles of the mode);
- the same for N_A >= 2, since a single disc counted (N_A = 1) can dominate the first bin.

    .venv-dem/bin/python studies/tip-contacts/cap_and_mode.py /work/runs/ens/d10 /work/runs/ens/d7.5
"""

import csv
import json
import sys
from pathlib import Path

import numpy as np

BINS_PER_DECADE = 5
RESAMPLES = 1000


def runs_of(folder: Path):
    return sorted(p.parent for p in folder.glob("*/run.json"))


def cap_discs(run: Path, width: float):
    offsets = np.load(run / "contact_offsets.npy")
    bodies = np.load(run / "contact_bodies.npy")
    points = np.load(run / "contact_points.npy")
    with open(run / "steps.csv", newline="") as f:
        tip_y = np.array([float(r["tip_y"]) for r in csv.DictReader(f)])
    counts = []
    for k in range(len(offsets) - 1):
        lo, hi = offsets[k], offsets[k + 1]
        if hi <= lo:
            continue
        b, p = bodies[lo:hi], points[lo:hi]
        on_intruder = (b[:, 0] == -4) | (b[:, 1] == -4)
        above = p[:, 1] > tip_y[k] - width / 2
        sel = on_intruder & above
        discs = np.where(b[sel, 0] == -4, b[sel, 1], b[sel, 0])
        counts.append(len(np.unique(discs)))
    return counts


def cap_discs_by_gap(run: Path, width: float, gap: float = 0.02):
    """The second way: discs whose surface lies within `gap` d_g of the cap, centre above the
    cap's centre, from the positions alone."""
    p = np.load(run / "positions.npy", mmap_mode="r")
    r = np.load(run / "radii.npy")
    with open(run / "steps.csv", newline="") as f:
        tip_y = np.array([float(row["tip_y"]) for row in csv.DictReader(f)])
    counts = []
    for k in range(p.shape[0]):
        cy = tip_y[k] - width / 2
        x, y = p[k, :, 0], p[k, :, 1]
        d = np.hypot(x, y - cy) - r - width / 2
        counts.append(int(np.count_nonzero((d < gap) & (y > cy))))
    return counts


def sizes_of(run: Path):
    with open(run / "steps.csv", newline="") as f:
        return [int(r["avalanche_size"]) for r in csv.DictReader(f)][1:]


def edges_up_to(largest: int):
    edges, j = [1], 1
    while edges[-1] <= largest:
        e = int(np.ceil(10 ** (j / BINS_PER_DECADE)))
        if e > edges[-1]:
            edges.append(e)
        j += 1
    return edges


def mode(sizes, smallest: int):
    kept = np.array([s for s in sizes if s >= smallest])
    if len(kept) == 0:
        return None
    edges = edges_up_to(int(kept.max()))
    best = None
    for lo, hi in zip(edges[:-1], edges[1:]):
        if hi <= smallest:
            continue
        lo = max(lo, smallest)
        n = np.count_nonzero((kept >= lo) & (kept < hi))
        p = n / (len(kept) * (hi - lo))
        if best is None or p > best[0]:
            best = (p, lo, hi - 1)
    return best


def main(folders):
    rng = np.random.default_rng(1)
    out = {}
    for folder in map(Path, folders):
        runs = runs_of(folder)
        if not runs:
            print(f"{folder}: no finished run")
            continue
        info = json.loads((runs[0] / "run.json").read_text())
        width = float(info["scene"]["intruder"]["width"])
        medians = [float(np.median(cap_discs(r, width))) for r in runs]
        by_gap = [float(np.median(cap_discs_by_gap(r, width))) for r in runs]
        sizes = [sizes_of(r) for r in runs]
        line = {
            "runs": len(runs),
            "cap_discs_median_mean": float(np.mean(medians)),
            "cap_discs_error": float(np.std(medians, ddof=1) / np.sqrt(len(medians)))
            if len(medians) > 1
            else float("nan"),
            "cap_discs_by_gap_median_mean": float(np.mean(by_gap)),
        }
        for smallest in (1, 2):
            m = mode([s for r in sizes for s in r], smallest)
            boot = []
            for _ in range(RESAMPLES):
                pick = rng.integers(0, len(runs), len(runs))
                b = mode([s for i in pick for s in sizes[i]], smallest)
                if b is not None:
                    boot.append(np.sqrt(b[1] * b[2]))
            line[f"mode_from_{smallest}"] = {
                "bin": [m[1], m[2]],
                "probability": m[0],
                "bootstrap_16_84": [float(np.percentile(boot, 16)), float(np.percentile(boot, 84))],
            }
        out[str(folder)] = line
        print(
            f"D = {width:g}: {len(runs)} runs; discs touching the cap (median per state) "
            f"{line['cap_discs_median_mean']:.1f} ± {line['cap_discs_error']:.1f} "
            f"(within 0.02 d_g of it: {line['cap_discs_by_gap_median_mean']:.1f}); "
            f"mode of N_A >= 1 in {line['mode_from_1']['bin']} "
            f"(bootstrap 16-84%: {line['mode_from_1']['bootstrap_16_84'][0]:.1f}-"
            f"{line['mode_from_1']['bootstrap_16_84'][1]:.1f}), "
            f"of N_A >= 2 in {line['mode_from_2']['bin']} "
            f"({line['mode_from_2']['bootstrap_16_84'][0]:.1f}-"
            f"{line['mode_from_2']['bootstrap_16_84'][1]:.1f})"
        )
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main(sys.argv[1:])
