"""Kill a demo with SIGKILL mid-run, restart it from its checkpoint, compare with a run left
alone (CTest `demo-restart-*`).

    python scripts/kill_restart.py demos/apical_constriction_sheet.py --before 2 --after 1 \
        --key torque --column fold_angle --out build/demo-restart

1. the demo runs (``--quick``) to the end on ``--before`` ranks: the reference;
2. it runs again and is killed (SIGKILL to its process group) as soon as its first
   checkpoint is on disk, that is while it works on the next target (or, with
   ``--rows-past-checkpoint K``, once it has written K more CSV rows: a flow past its
   checkpoint);
3. it is restarted (``--restart``) on ``--after`` ranks and runs to the end.

Options this script does not know (e.g. ``--bending hhj``) go to every run of the demo.

Passes if the restarted run's CSV has the reference's rows and its ``--column`` agrees to
``--rtol``, and if the XDMF series it continued is complete: one time per CSV row (plus the
start, where the demo writes one) and every dataset it names present in the HDF5 file.
"""

from __future__ import annotations

import argparse
import csv
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import h5py


def run(cmd, **kwargs):
    return subprocess.Popen(cmd, start_new_session=True, **kwargs)


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def series_times(xdmf):
    """(times, datasets) of an XDMF file written by DOLFINx: the Time values and the
    'file.h5:/path' references of its DataItems."""
    root = ET.parse(xdmf).getroot()
    times = [float(t.get("Value")) for t in root.iter("Time")]
    data = [d.text.strip() for d in root.iter("DataItem") if d.get("Format") == "HDF"]
    return times, data


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("demo")
    parser.add_argument("--before", type=int, default=2)
    parser.add_argument("--after", type=int, default=2)
    parser.add_argument("--key", required=True, help="the CSV column of the ramp parameter")
    parser.add_argument("--column", required=True, help="the CSV column compared")
    parser.add_argument("--rtol", type=float, default=1e-12)
    parser.add_argument(
        "--rows-past-checkpoint",
        type=int,
        default=0,
        help="kill once the CSV has this many more rows",
    )
    parser.add_argument("--out", required=True)
    parser.add_argument("--mpiexec", default=os.environ.get("MPIEXEC", "mpirun"))
    args, passed = parser.parse_known_args()  # the rest goes to every run of the demo
    name = pathlib.Path(args.demo).stem
    tag = "".join(f"-{a.lstrip('-')}" for a in passed)
    out = pathlib.Path(args.out) / f"{name}{tag}-{args.before}-{args.after}"
    shutil.rmtree(out, ignore_errors=True)

    def demo(ranks, folder, *extra):
        cmd = [args.mpiexec, "-n", str(ranks), sys.executable, args.demo, "--quick", *passed]
        return [*cmd, "--out", str(out / folder), *extra]

    if run(demo(args.before, "straight")).wait() != 0:
        sys.exit("the uninterrupted run failed")
    killed = run(demo(args.before, "killed"))
    checkpoint = out / "killed" / "checkpoint.npz"
    while not checkpoint.exists() and killed.poll() is None:
        time.sleep(0.01)
    # a flow writes a row per step and a checkpoint every few steps: rows written after
    # the checkpoint must not reappear twice in the restarted run's CSV
    csv_path = out / "killed" / f"{name}.csv"
    if args.rows_past_checkpoint:
        target = len(rows(csv_path)) + args.rows_past_checkpoint
        while killed.poll() is None and len(rows(csv_path)) < target:
            time.sleep(0.01)
    if killed.poll() is not None:
        sys.exit("the run ended before it could be killed past its first checkpoint")
    os.killpg(killed.pid, signal.SIGKILL)
    killed.wait()
    done = len(rows(csv_path))
    print(f"killed with {done} target(s) done; restarting on {args.after} rank(s)")
    if run(demo(args.after, "killed", "--restart")).wait() != 0:
        sys.exit("the restarted run failed")

    reference, resumed = (rows(out / f / f"{name}.csv") for f in ("straight", "killed"))
    keys = [[float(r[args.key]) for r in t] for t in (reference, resumed)]
    if keys[0] != keys[1]:
        sys.exit(f"rows differ: {keys[0]} against {keys[1]}")
    worst = max(
        abs(float(b[args.column]) / float(a[args.column]) - 1)
        for a, b in zip(reference, resumed, strict=True)
    )
    print(f"{args.column}: largest relative difference {worst:.2e} (rtol {args.rtol:g})")
    times = {f: series_times(out / f / f"{name}.xdmf") for f in ("straight", "killed")}
    if times["straight"][0] != times["killed"][0]:
        sys.exit(f"series times differ: {times['straight'][0]} against {times['killed'][0]}")
    with h5py.File(out / "killed" / f"{name}.h5", "r") as h5:
        missing = [d for d in times["killed"][1] if d.split(":", 1)[1] not in h5]
    if missing:
        sys.exit(f"the series names datasets its HDF5 file does not have: {missing[:3]}")
    if worst > args.rtol:
        sys.exit("the restarted run does not reproduce the uninterrupted one")
    print("restart reproduces the uninterrupted run")


if __name__ == "__main__":
    main()
