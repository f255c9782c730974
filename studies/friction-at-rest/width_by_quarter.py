"""gamma_0 of the kinematic model over parts of the withdrawal, from the position files.

The field of each window of steps a..b is the vertical displacement of each disc from
state a to state b, attributed to its position in state a, with y from the tip's height in
state a; ensemble means on 1 d_g bins, the fit region of `intruder figures`' `whole`
(every bin with 1 <= y <= 25). The model is linear in gamma_0, so for each D_p on a grid
gamma_0 is the least-squares projection, and the best pair is kept. Errors: jackknife over
runs. A second implementation of the fit: over the whole run it should give what `intruder
figures` gives.

    .venv-dem/bin/python studies/friction-at-rest/width_by_quarter.py 2.5 DEM/d2.5 R4000/d2.5
"""

import csv
import math
import sys
from pathlib import Path

import numpy as np

erf = np.frompyfunc(math.erf, 1, 1)
X, Y = np.meshgrid(np.arange(60) - 30 + 0.5, np.arange(30) + 0.5, indexing="ij")


def run_field(run: Path, a: int, b: int):
    sums, counts = np.zeros(X.shape), np.zeros(X.shape)
    p = np.load(run / "positions.npy", mmap_mode="r")
    with open(run / "steps.csv", newline="") as f:
        tip_y = np.array([float(r["tip_y"]) for r in csv.DictReader(f)])
    x, y, dy = p[a, :, 0], p[a, :, 1] - tip_y[a], p[b, :, 1] - p[a, :, 1]
    ix, iy = np.floor(x + 30).astype(int), np.floor(y).astype(int)
    ok = (ix >= 0) & (ix < X.shape[0]) & (iy >= 0) & (iy < X.shape[1]) & np.isfinite(dy)
    np.add.at(sums, (ix[ok], iy[ok]), dy[ok])
    np.add.at(counts, (ix[ok], iy[ok]), 1)
    return sums, counts


def fit_gamma_0(sums, counts, width: float) -> float:
    m = (counts > 0) & (Y >= 1) & (Y <= 25)
    x, y, d = X[m], Y[m], sums[m] / counts[m]
    best = (np.inf, np.nan)
    for d_p in np.arange(0.5, 15, 0.05):
        s = 2 * np.sqrt(d_p * y)
        g = -0.5 * (erf((x + width / 2) / s) - erf((x - width / 2) / s)).astype(float)
        gamma_0 = (g @ d) / (g @ g)
        residual = ((d - gamma_0 * g) ** 2).sum()
        if residual < best[0]:
            best = (residual, gamma_0)
    return best[1]


width, roots = float(sys.argv[1]), sys.argv[2:]
results = {}
for root in roots:
    runs = sorted(p for p in Path(root).iterdir() if (p / "positions.npy").exists())
    steps = min(len(np.load(r / "positions.npy", mmap_mode="r")) for r in runs) - 1
    q = steps // 4
    windows = [(0, steps)] + [(i * q, (i + 1) * q) for i in range(4)]
    for w in windows:
        fields = [run_field(r, *w) for r in runs]
        sums, counts = sum(f[0] for f in fields), sum(f[1] for f in fields)
        value, n = fit_gamma_0(sums, counts, width), len(fields)
        jack = np.array(
            [fit_gamma_0(sums - f[0], counts - f[1], width) for f in fields]
        )
        error = math.sqrt((n - 1) / n * ((jack - jack.mean()) ** 2).sum())
        results[(root, w)] = (value, error)
        print(f"{root} ({n} runs), steps {w[0]}..{w[1]}: gamma_0 = {value:.2f} ± {error:.2f} d_g")
if len(roots) == 2:
    for w in windows:
        (a, sa), (b, sb) = results[(roots[1], w)], results[(roots[0], w)]
        print(f"steps {w[0]}..{w[1]}: {roots[1]} / {roots[0]} = {a / b:.3f} ± {a / b * math.hypot(sa / a, sb / b):.3f}")
