"""The ``fenics-active`` command: ``fenics-active validate [CASE ...] [--json FILE]``,
``fenics-active compare A.json B.json ...`` (the same records from runs on different rank
counts must agree), and ``fenics-active report A.json ... --out docs/validation.md`` (one
page with every record and the benchmark charts)."""

from __future__ import annotations

import argparse
import dataclasses
import pathlib
import sys

from mpi4py import MPI


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="fenics-active", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    val = sub.add_parser("validate", help="run validation cases with known answers")
    val.add_argument("cases", nargs="*", help="case names (default: all)")
    val.add_argument("--json", help="write the records to this JSON file")
    val.add_argument("--level", default="full", choices=("full", "coarse"))
    val.add_argument("--list", action="store_true", help="list the cases and stop")
    val.add_argument("--skip", nargs="+", default=(), metavar="CASE", help="cases left out")
    val.add_argument(
        "--membrane",
        default=None,
        choices=("plain", "regge"),
        help="membrane discretisation of the problems that do not choose one "
        "(default: the package's, regge for elastic membranes)",
    )
    val.add_argument(
        "--bending",
        default=None,
        choices=("c0ip", "hhj"),
        help="bending discretisation of the Hookean shell cases that do not choose one "
        "(default c0ip; hhj: moments in the HHJ space, `fenics_active.hhj_shell`)",
    )
    cmp = sub.add_parser(
        "compare", help="check that validation records (JSON) from different runs agree"
    )
    cmp.add_argument("files", nargs="+", help="JSON files of `validate --json`")
    cmp.add_argument("--rtol", type=float, default=1e-9)
    stab = sub.add_parser(
        "stability", help="eigenvalues and leading modes of a stability problem (SLEPc)"
    )
    stab.add_argument("scene", help="fluid-strip, elastic-strip or cylinder")
    stab.add_argument("--modes", type=int, default=6, help="how many eigenvalues")
    stab.add_argument("--target", type=float, default=None, help="shift (default: the scene's)")
    stab.add_argument("--dmu", type=float, default=None, help="activity of the strips")
    stab.add_argument("--out", default="output/stability", help="folder for modes.xdmf/png, CSV")
    rep = sub.add_parser("report", help="write validation records and charts as one page")
    rep.add_argument("files", nargs="+", help="JSON files of `validate --json`")
    rep.add_argument("--out", default="docs/validation.md")
    rep.add_argument("--charts", default="benchmarks/results", help="folder of PNG charts")
    args, _ = parser.parse_known_args(argv)  # unknown arguments are PETSc options
    if args.command == "report":
        from fenics_active.validation import report

        command = " ".join(["fenics-active report", *args.files, "--out", args.out])
        if MPI.COMM_WORLD.rank == 0:
            report.write(args.files, args.out, args.charts, command)
        return 0
    if args.command == "stability":
        return _stability(args)
    if args.command == "compare":
        from fenics_active.validation import compare

        return compare(args.files, args.rtol, print)

    from fenics_active import io, validation
    from fenics_active.solvers import root_print

    comm = MPI.COMM_WORLD
    say = root_print(comm)
    if args.list:
        say("\n".join(sorted(validation.load_cases())))
        return 0
    known = validation.load_cases()
    unknown = [n for n in [*args.cases, *args.skip] if n not in known]
    if unknown:  # before any case runs
        say(f"fenics-active validate: unknown case(s) {unknown}; known: {sorted(known)}")
        return 2
    names = [n for n in args.cases or sorted(known) if n not in args.skip]
    try:  # a case's refusal of its input (e.g. --bending hhj on a flow), not a KeyError of a bug
        records = validation.run(
            names, args.level, log=say, membrane=args.membrane, bending=args.bending
        )
    except ValueError as e:
        say(f"fenics-active validate: {e}")
        return 2
    say(validation.table(records))
    if args.json:
        io.write_json(args.json, [dataclasses.asdict(r) for r in records], comm)
    failed = [r for r in records if not r.passed]
    say(f"{len(records) - len(failed)} passed, {len(failed)} failed")
    return 1 if failed else 0


def _stability(args) -> int:
    """`fenics-active stability SCENE`: the eigenvalues (table and CSV) and the leading
    modes (XDMF, one time step per mode) of `validation.stability.scene_spectrum`."""
    from fenics_active import io, stability
    from fenics_active.solvers import root_print
    from fenics_active.validation.stability import SCENES, scene_spectrum

    say = root_print(MPI.COMM_WORLD)
    if args.scene not in SCENES or args.modes < 1:
        say(f"fenics-active stability: scene one of {', '.join(SCENES)}, --modes >= 1")
        return 2
    out = pathlib.Path(args.out)
    io.prepare_folder(out / "modes.xdmf", MPI.COMM_WORLD)
    V, spectrum, what = scene_spectrum(args.scene, args.modes, args.target, args.dmu)
    rows = [
        {"mode": i, "real": v.real, "imag": v.imag, "relative_residual": r}
        for i, (v, r) in enumerate(zip(spectrum.values, spectrum.residuals, strict=True))
    ]
    stability.write_modes(out / "modes.xdmf", spectrum, V, count=len(rows))
    stability.picture(out / "modes.png", spectrum, V, count=min(3, len(rows)), what=what)
    io.write_csv(out / "eigenvalues.csv", rows)
    say(f"{args.scene}: {what}; {spectrum.line()}")
    for row in rows:
        say(f"  mode {row['mode']}: {row['real']:.8g} {row['imag']:+.2g}i")
    say(f"modes written to {out / 'modes.xdmf'} (one time step per mode) and modes.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
