"""The dispersion relations S1 and S2 and the critical activities of the flat active sheet,
as computed by `fenics_active.stability` (the records of the registry cases
stability-dispersion and stability-active-sheet) against the formulas.

    fenics-active validate stability-dispersion stability-active-sheet --json records.json
    python benchmarks/stability_spectra.py records.json

writes benchmarks/results/stability_spectra.{csv,png} (the CSV: every computed point with its
formula value). `make test` writes build/validation.json, the default input.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from fenics_active.io import write_csv
from fenics_active.validation.stability import REGIMES, _threshold
from fenics_active.validation.viscous import elastic_rate, fluid_rate

RESULTS = pathlib.Path(__file__).parent / "results"
POINT = re.compile(r"(fluid|elastic) sigma (\S+) q=(\S+)")


def points(records):
    """{(kind, regime): [(q, computed, formula)]} and [(q, Δμ*, formula)]."""
    rates, thresholds = {}, []
    for r in records:
        if r["case"] == "stability-dispersion" and (m := POINT.fullmatch(r["quantity"])):
            rates.setdefault((m[1], m[2]), []).append((float(m[3]), r["value"], r["reference"]))
        elif r["case"] == "stability-active-sheet" and r["quantity"].startswith("threshold"):
            q = float(r["quantity"].split("=")[1])
            thresholds.append((q, r["value"], r["reference"]))
    return rates, thresholds


def chart(rates, thresholds, path):
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4))
    formulas = {"fluid": fluid_rate, "elastic": elastic_rate}
    titles = {"fluid": "S1: viscous active membrane", "elastic": "S2: elastic sheet, friction"}
    for ax, kind in zip(axes[:2], ("fluid", "elastic"), strict=True):
        for (name, dmu), colour in zip(REGIMES[kind], ("C0", "C3", "C2"), strict=True):
            got = sorted(rates.get((kind, name), []))
            if not got:
                continue
            q = np.linspace(min(p[0] for p in got), max(p[0] for p in got), 300)
            sigma = formulas[kind](q, dmu)
            ax.plot(q, np.sign(sigma) * np.log10(1 + np.abs(sigma)), color=colour, lw=1)
            qs, values = np.array([p[0] for p in got]), np.array([p[1] for p in got])
            ax.plot(
                qs,
                np.sign(values) * np.log10(1 + np.abs(values)),
                "o",
                color=colour,
                ms=4,
                label=f"{name} (Δμ = {dmu:g})",
            )
        ax.axhline(0, color="grey", lw=0.5)
        ax.set(xlabel="wavenumber q", ylabel="sign(σ) log₁₀(1 + |σ|)", title=titles[kind])
        ax.legend(fontsize=8, title="lines: formula, dots: eigenvalues", title_fontsize=8)
    ax = axes[2]
    q = np.linspace(0.15, 4.2, 400)
    star = np.array([_threshold(x) for x in q])
    star[np.abs(star) > 4] = np.nan  # the pole at q_c = 0.95
    ax.plot(q, star, color="k", lw=1, label="formula root")
    if thresholds:
        t = np.array(sorted(thresholds))
        ax.plot(t[:, 0], t[:, 1], "o", color="C1", ms=4, label="σ = 0 of each mode's eigenvalue")
    ax.axhline(0, color="grey", lw=0.5)
    ax.set(
        xlabel="wavenumber q",
        ylabel="critical activity Δμ*",
        ylim=(-1.2, 3.5),
        title="S2: activity at which each mode turns unstable",
    )
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("json", nargs="?", default="build/validation.json")
    args = parser.parse_args(argv)
    records = json.loads(pathlib.Path(args.json).read_text())
    rates, thresholds = points(records)
    if not rates and not thresholds:
        raise SystemExit(f"{args.json}: no stability-dispersion or stability-active-sheet records")
    rows = [
        dict(kind=k, regime=n, q=q, computed=v, formula=f)
        for (k, n), got in sorted(rates.items())
        for q, v, f in got
    ]
    rows += [
        dict(kind="elastic", regime="threshold", q=q, computed=v, formula=f)
        for q, v, f in thresholds
    ]
    RESULTS.mkdir(exist_ok=True)
    write_csv(RESULTS / "stability_spectra.csv", rows)
    chart(rates, thresholds, RESULTS / "stability_spectra.png")
    print(f"wrote {RESULTS / 'stability_spectra.csv'} and .png ({len(rows)} points)")


if __name__ == "__main__":
    main()
