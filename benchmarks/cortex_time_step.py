"""How far the cortex side by side is converged in Δt: the furrow radius, the largest
thickness and the wall time of `demos/cortex_side_by_side.py` at Δt = 0.02 (the anchor's
step) and 0.01, beside the anchor's run, from the CSVs those runs wrote.

Both runs were made with the same code in one window (1 core each, load ≈ 2–3):

    .venv/bin/python demos/cortex_side_by_side.py --out OUT_A           # Δt = 0.02
    .venv/bin/python demos/cortex_side_by_side.py --dt 0.01 --out OUT_B
    cp OUT_A/cortex_side_by_side.csv benchmarks/results/
    cp OUT_B/cortex_side_by_side.csv benchmarks/results/cortex_side_by_side_dt0.01.csv
    python benchmarks/cortex_time_step.py   # → benchmarks/results/cortex_time_step.{csv,png}

The CSV holds, for each run, the time at which the furrow radius reaches 0.3 R0, the radius
at t = 2, 4, 6, 8 and the largest thickness at t = 4, 6.
"""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from fenics_active.io import write_csv

RESULTS = pathlib.Path(__file__).parent / "results"
RUNS = {"Δt = 0.02": "cortex_side_by_side.csv", "Δt = 0.01": "cortex_side_by_side_dt0.01.csv"}
ANCHOR = "anchor_cortex_isotropic.csv"
STOP = 0.3


def table(name):
    lines = [line for line in (RESULTS / name).read_text().splitlines() if not line.startswith("#")]
    data = np.genfromtxt(lines, delimiter=",", names=True)
    return {k: np.atleast_1d(data[k]) for k in data.dtype.names}


def crossing(t, r):
    k = int(np.flatnonzero(r <= STOP)[0])
    return t[k - 1] + (STOP - r[k - 1]) * (t[k] - t[k - 1]) / (r[k] - r[k - 1])


def summary(label, t, r, thickness=None):
    row = {"run": label, "t_at_0.3R0": crossing(t, r)}
    row.update({f"radius_t{s}": float(np.interp(s, t, r)) for s in (2, 4, 6, 8)})
    if thickness is not None:
        row.update({f"thickness_max_t{s}": float(np.interp(s, t, thickness)) for s in (4, 6)})
    return row


def main():
    runs = {label: table(name) for label, name in RUNS.items()}
    anchor = table(ANCHOR)
    rows = [summary(k, d["time"], d["furrow_radius"], d["thickness_max"]) for k, d in runs.items()]
    rows.append(summary("active-viscous-shell, Δt = 0.02", anchor["t"], anchor["furrow_radius"]))
    write_csv(RESULTS / "cortex_time_step.csv", rows)
    fig, (ax_r, ax_T) = plt.subplots(1, 2, figsize=(11, 4))
    for label, d in runs.items():
        ax_r.plot(d["time"], d["furrow_radius"], label=f"fenics_active, {label}")
        ax_T.plot(d["time"], d["thickness_max"], label=f"fenics_active, {label}")
    ax_r.plot(anchor["t"], anchor["furrow_radius"], "--", label="active-viscous-shell, Δt = 0.02")
    ax_r.axhline(STOP, color="k", lw=0.6)
    ax_r.set(xlabel="time (μ/ζ_b)", ylabel="furrow radius / R0", title="the furrow closing")
    ax_T.set(xlabel="time (μ/ζ_b)", ylabel="largest thickness T", title="the largest thickness")
    for ax in (ax_r, ax_T):
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(RESULTS / "cortex_time_step.png", dpi=110)
    for row in rows:
        print(row)


if __name__ == "__main__":
    main()
