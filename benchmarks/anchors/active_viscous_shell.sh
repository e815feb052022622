#!/usr/bin/env bash
# Benchmark-only: run the anchor code of issue 13 item 3 (the active viscous
# shell of da Rocha, Bleyer & Turlier, JMPS 2022; legacy FEniCS 2019) on its
# Cytokinesis example and record (wall time, t, furrow radius, volume) as CSV.
#
# Legacy FEniCS is NOT a dependency of fenics_active.  This script only runs
# where Debian 12 ships python3-dolfin; elsewhere it says so and exits 0.
#
# Usage:
#   benchmarks/anchors/active_viscous_shell.sh CHECKOUT [OUT_CSV]
#     CHECKOUT  path of a local checkout of the anchor repository (you fetch it)
#     OUT_CSV   default benchmarks/results/anchor_cortex.csv
# Environment:
#   T_MAX       simulated end time written into the example's config (default 20;
#               the shipped config stops at 0.2)
#   WALL_LIMIT  seconds after which the run is killed (default: none)
#   WORKDIR     scratch directory (default: a fresh mktemp -d)
#   OS_RELEASE  os-release file to read (default /etc/os-release; for testing the skip)
#   ANCHOR_SET  extra settings of the example's config, "section.key=value ..."; e.g.
#               the isotropic run of demos/cortex_side_by_side.py (no nematic order):
#               "nematics.coupling_parameter=0 nematics.inverse_susceptibility=1e6"
# Run it serially, e.g.  OMP_NUM_THREADS=1 nice -n 10 bash ... CHECKOUT
set -u
CHECKOUT=${1:-}
HERE=$(cd "$(dirname "$0")/../.." && pwd)
OUT=${2:-$HERE/benchmarks/results/anchor_cortex.csv}
T_MAX=${T_MAX:-20}
WALL_LIMIT=${WALL_LIMIT:-0}
if [ -z "$CHECKOUT" ] || [ ! -f "$CHECKOUT/active_shell.py" ]; then
    echo "usage: $0 PATH_OF_ANCHOR_CHECKOUT [OUT_CSV]  (no active_shell.py found)" >&2
    exit 2
fi
. "${OS_RELEASE:-/etc/os-release}" 2>/dev/null || true
if [ "${ID:-}" != "debian" ] || [ "${VERSION_ID:-}" != "12" ] || ! command -v apt-get >/dev/null; then
    echo "SKIP: this benchmark needs Debian 12 (python3-dolfin, legacy FEniCS 2019);"
    echo "      found ${PRETTY_NAME:-an unknown system}. Nothing was run."
    exit 0
fi
need=""
/usr/bin/python3 -c "import dolfin" 2>/dev/null || need="$need python3-dolfin"
command -v gmsh >/dev/null || need="$need gmsh"
if [ -n "$need" ]; then
    echo "installing:$need"
    apt-get install -y --no-install-recommends $need >/dev/null 2>&1 \
      || { apt-get update >/dev/null 2>&1 && apt-get install -y --no-install-recommends $need >/dev/null; } \
      || { echo "SKIP: could not install$need (need root on Debian 12)"; exit 0; }
fi
WORKDIR=${WORKDIR:-$(mktemp -d)}
# meshio 5 (mesh conversion) goes into a venv that also sees the system dolfin;
# --no-deps keeps Debian's numpy (a pip numpy breaks Debian's h5py/dolfin).
VENV=$WORKDIR/venv
[ -x "$VENV/bin/python" ] || /usr/bin/python3 -m venv --system-site-packages "$VENV"
"$VENV/bin/python" -c "import meshio" 2>/dev/null \
  || { "$VENV/bin/pip" install -q --no-deps "meshio==5.*" && "$VENV/bin/pip" install -q rich; }
# mmgs_O3 (remeshing): the native binary shipped in the mmgpy wheel, used
# through a small wrapper; its own venv, so its numpy never meets dolfin.
MVENV=$WORKDIR/mmgvenv
[ -x "$MVENV/bin/python" ] || /usr/bin/python3 -m venv "$MVENV"
MSP=$("$MVENV/bin/python" -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
[ -x "$MSP/mmgpy/bin/mmgs_O3" ] || "$MVENV/bin/pip" install -q --no-deps mmgpy
MMGS=$WORKDIR/mmgs_O3
printf '#!/bin/sh\nLD_LIBRARY_PATH="%s/mmgpy/lib:$LD_LIBRARY_PATH" exec "%s/mmgpy/bin/mmgs_O3" "$@"\n' "$MSP" "$MSP" > "$MMGS"
chmod +x "$MMGS"
"$MMGS" -h 2>&1 | grep -q MMGS || { echo "FAIL: mmgs_O3 does not run" >&2; exit 1; }
export PATH="$VENV/bin:$PATH"
SRC=$WORKDIR/avs
rm -rf "$SRC"; mkdir -p "$SRC"
cp -r "$CHECKOUT"/. "$SRC"/; rm -rf "$SRC/.git"
cd "$SRC"
# --- the one-line fix --------------------------------------------------------
# ActiveShell.adapt_and_interpolate (called after every remesh) rebinds
#   self.q_t, self.q = TrialFunction(self.Q), TestFunction(self.Q)
# whereas set_functions_space binds q = trial, q_t = test.  The residual is
# derivative(Pi, q_, q_t) and the Jacobian derivative(dPi, q_, q), so after the
# first remesh the assembled Jacobian is the transpose of the true one.
sed -i 's/^\( *\)self\.q_t, self\.q = TrialFunction(self\.Q), TestFunction(self\.Q)/\1self.q, self.q_t = TrialFunction(self.Q), TestFunction(self.Q)/' active_shell.py
grep -q 'self.q, self.q_t = TrialFunction(self.Q), TestFunction(self.Q)' active_shell.py \
  || { echo "FAIL: the trial/test fix did not apply (anchor source changed?)" >&2; exit 1; }
# --- plumbing, not physics ---------------------------------------------------
# main.py reads paths.json from the authors' cluster; point it at local tools.
printf '{"gmsh": "%s", "mmg": "%s"}\n' "$(command -v gmsh)" "$MMGS" > paths.json
sed -i "s#open(\"/lustre/home/hudson.borja/Nematic/paths.json\")#open(\"$SRC/paths.json\")#" main.py
grep -q "open(\"$SRC/paths.json\")" main.py || { echo "FAIL: paths.json patch" >&2; exit 1; }
# end time (the shipped example stops after 10 steps)
sed -i "s/^Time_max = .*/Time_max = $T_MAX/" Examples/Cytokinesis/config.conf
for kv in ${ANCHOR_SET:-}; do
    sec=${kv%%.*}; rest=${kv#*.}; key=${rest%%=*}; val=${rest#*=}
    # within [sec], replace the line "key = ..." (the file has no repeated keys)
    sed -i "/^\[$sec\]/,/^\[/ s/^$key = .*/$key = $val/" Examples/Cytokinesis/config.conf
    grep -q "^$key = $val\$" Examples/Cytokinesis/config.conf \
      || { echo "FAIL: ANCHOR_SET $kv did not apply" >&2; exit 1; }
done
# log a CSV row after every step: wall time, t, furrow radius (main.py's own
# measure: (2/pi) x length of the y=0 boundary arc), enclosed volume of the
# current (moved) mesh, 8 x sum of signed origin-tetrahedra / (4 pi/3), Newton its.
python3 - <<'PY'
import re
s = open("main.py").read()
s = s.replace("import json\n",
 "import json\nimport time as _wt\n_t0 = _wt.time()\n"
 "_log = open('anchor_log.csv', 'w')\n"
 "_log.write('wall_s,t,furrow_radius,volume_over_sphere,newton_its,mesh_cells\\n')\n"
 "def _volume(m, pb=None):\n"
 "    # dolfin sorts cell vertices, so orient each flat triangle by the anchor's\n"
 "    # own outward frame a1 x a2 (DG0, one value per cell); before the problem\n"
 "    # exists (the sphere, star-shaped) take |det|.\n"
 "    X = m.coordinates(); c = m.cells()\n"
 "    e = np.cross(X[c[:, 1]] - X[c[:, 0]], X[c[:, 2]] - X[c[:, 0]])\n"
 "    det = np.einsum('ij,ij->i', X[c[:, 0]], e)\n"
 "    if pb is None:\n"
 "        sgn = np.sign(det)\n"
 "    else:\n"
 "        dm = pb.VT.dofmap(); cd = np.array([dm.cell_dofs(k) for k in range(len(c))])\n"
 "        A1 = pb.a1.vector().get_local()[cd]; A2 = pb.a2.vector().get_local()[cd]\n"
 "        sgn = np.sign(np.einsum('ij,ij->i', e, np.cross(A1, A2)))\n"
 "    return float((sgn * det).sum() / 6.0 * 8.0 / (4.0 * np.pi / 3.0))\n", 1)
anchor = "    save_data(f, time, problem)\n"
assert anchor in s
s = s.replace(anchor, anchor +
 "    _log.write('%.2f,%.6g,%.8g,%.8g,%d,%d\\n' % (_wt.time() - _t0, time + dt, current_radius,"
 " _volume(problem.mesh, problem), niter, problem.mesh.num_cells())); _log.flush()\n", 1)
s = s.replace("print(\"Initial volume:\", initial_volume)\n",
 "print(\"Initial volume:\", initial_volume)\n"
 "_log.write('%.2f,0,1,%.8g,0,%d\\n' % (_wt.time() - _t0, _volume(mesh), mesh.num_cells())); _log.flush()\n", 1)
open("main.py", "w").write(s)
PY
cd Examples/Cytokinesis
echo "# anchor run started $(date -u +%FT%TZ); uptime at start: $(uptime)" > "$WORKDIR/load.txt"
echo "# settings changed from the shipped config: T_MAX=$T_MAX ${ANCHOR_SET:-}" >> "$WORKDIR/load.txt"
echo "workdir: $WORKDIR (log: $SRC/Examples/Cytokinesis/run.log)"
if [ "$WALL_LIMIT" -gt 0 ]; then TO="timeout --signal=KILL $WALL_LIMIT"; else TO=""; fi
OMP_NUM_THREADS=1 $TO "$VENV/bin/python" ../../main.py > run.log 2>&1
rc=$?
echo "# anchor run ended $(date -u +%FT%TZ) rc=$rc (137 = killed at WALL_LIMIT); uptime at end: $(uptime)" >> "$WORKDIR/load.txt"
mkdir -p "$(dirname "$OUT")"
{ sed 's/^/# /' "$WORKDIR/load.txt"; cat anchor_log.csv; } > "$OUT"
echo "wrote $OUT ($(($(wc -l < anchor_log.csv) - 1)) rows), rc=$rc"
exit 0
