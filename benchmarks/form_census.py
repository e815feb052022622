"""Where a cold test run's compilation goes: every form and Expression, who builds it, what it
costs (issue 10, the cold ``make test``).

Run any command with ``FENICS_ACTIVE_FORM_LOG=<file>`` set and `compat` appends one line per
module FFCx is asked for (rank 0): its name, "compiled" or "loaded", the build's seconds,
the size of its C and who asked (the pytest test, else the command line). With an empty JIT
cache the seconds of the "compiled" lines are the cold cost of each form. This script
reads such a log and writes, per builder (a test, or a CTest command):

- ``compiled``: the modules it compiled first, their C [MB] and seconds;
- ``used``: the modules it used in all, and ``exclusive_mb``: the C of those no other
  builder uses (what removing or merging the builder would save);

to ``benchmarks/results/form_census.csv`` and the 30 dearest builders to ``form_census.png``.

    FENICS_ACTIVE_FORM_LOG=/tmp/forms.log make test   # with ~/.cache/fenics emptied: cold
    .venv/bin/python benchmarks/form_census.py /tmp/forms.log
"""

import argparse
import collections
import csv
import os
import pathlib
import re

OUT = pathlib.Path(__file__).parent / "results"


def builder(who: str) -> str:
    """A short name: the test id, or the command without paths and output options."""
    if "::" in who:
        return who.removeprefix("tests/")
    words = [w for w in who.split() if not w.startswith("/") or w.endswith(".py")]
    words = [re.sub(r".*/(demos|benchmarks|scripts)/", r"\1/", w) for w in words]
    text = " ".join(w for w in words if w not in ("--out", "--json"))
    return text[:110]


def read(path):
    """(module, kind, seconds, bytes, builder) per line of a census log."""
    rows = []
    with open(path) as log:
        for line in log:
            module, kind, seconds, size, who = line.rstrip("\n").split("\t", 4)
            rows.append((module, kind, float(seconds), int(size), builder(who)))
    return rows


def census(rows):
    """Per builder: modules it compiled first (count, MB, s), used, exclusive MB."""
    size, users, first = {}, collections.defaultdict(set), {}
    compile_s = collections.defaultdict(float)
    for module, kind, seconds, nbytes, who in rows:
        size[module] = max(size.get(module, 0), nbytes)
        users[module].add(who)
        if kind == "compiled":
            compile_s[module] += seconds
        first.setdefault(module, who)
    table = collections.defaultdict(lambda: collections.Counter())
    for module, who in first.items():
        table[who]["compiled"] += int(module in compile_s)
        table[who]["compiled_mb"] += size[module] / 1e6 if module in compile_s else 0.0
        table[who]["compile_s"] += compile_s.get(module, 0.0)
    for module, whos in users.items():
        for who in whos:
            table[who]["used"] += 1
        if len(whos) == 1:
            table[next(iter(whos))]["exclusive_mb"] += size[module] / 1e6
    return table, size, compile_s


def write(table, size, compile_s):
    OUT.mkdir(exist_ok=True)
    keys = ("compiled", "compiled_mb", "compile_s", "used", "exclusive_mb")
    order = sorted(table, key=lambda w: (-table[w]["compile_s"], -table[w]["exclusive_mb"], w))
    with open(OUT / "form_census.csv", "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(("builder", *keys))
        for who in order:
            out.writerow((who, *(round(table[who][k], 3) for k in keys)))
    total_s = sum(compile_s.values())
    total_mb = sum(size[m] for m in compile_s) / 1e6
    print(
        f"{len(size)} modules ({sum(size.values()) / 1e6:.0f} MB of C); compiled here: "
        f"{len(compile_s)}, {total_mb:.0f} MB, {total_s:.0f} s on rank 0 of their builders"
    )
    for who in order[:15]:
        row = table[who]
        print(
            f"{row['compile_s']:7.0f} s {row['compiled_mb']:6.1f} MB "
            f"({row['compiled']:3d} compiled, {row['exclusive_mb']:5.1f} MB exclusive)  {who}"
        )
    plot(table, order[:30], total_s, total_mb)


def plot(table, order, total_s, total_mb):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    y = np.arange(len(order))[::-1]
    fig, (a, b) = plt.subplots(1, 2, figsize=(14, 0.3 * len(order) + 2), sharey=True)
    a.barh(y, [table[w]["compile_s"] for w in order])
    a.set_xlabel("compiled first here [s, cold]")
    a.set_yticks(y, [w[:70] for w in order], fontsize=7)
    b.barh(y + 0.2, [table[w]["compiled_mb"] for w in order], 0.4, label="compiled here")
    b.barh(y - 0.2, [table[w]["exclusive_mb"] for w in order], 0.4, label="used by it alone")
    b.set_xlabel("generated C [MB]")
    b.legend()
    fig.suptitle(
        f"where the compilation goes: {total_s / 60:.0f} min of compiler time, "
        f"{total_mb:.0f} MB of C ({os.cpu_count()} cores)"
    )
    fig.tight_layout()
    fig.savefig(OUT / "form_census.png", dpi=110)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("logs", nargs="+", help="FENICS_ACTIVE_FORM_LOG files")
    args = parser.parse_args()
    rows = [row for path in args.logs for row in read(path)]
    write(*census(rows))


if __name__ == "__main__":
    main()
