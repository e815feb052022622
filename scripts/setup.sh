#!/usr/bin/env bash
# One idempotent set-up step for fenics_active, run by `make demo` and `make test`.
#
#   Debian 13: Debian's python3-dolfinx (0.9.0) and companions.
#   Debian 12: DOLFINx 0.9.0 built from Debian's own source tarball against Debian 12's
#              PETSc 3.18, into a prefix outside the checkout keyed by version
#              ($FENICS_ACTIVE_PREFIX, default /opt/fenics-active/dolfinx-0.9.0), so that
#              every fresh clone reuses it. Debian 12's python3-dolfinx (0.5.2) is never used.
#   Both:      .venv at the checkout root on /usr/bin/python3 with system site packages,
#              the package installed editable with the dependencies of pyproject.toml.
#
# Each step is printed with its elapsed time; the first failing step is named and ends the run.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
DOLFINX_VERSION=0.9.0
PREFIX=${FENICS_ACTIVE_PREFIX:-/opt/fenics-active/dolfinx-${DOLFINX_VERSION}}
VENV="$ROOT/.venv"
T0=$SECONDS
export DEBIAN_FRONTEND=noninteractive

CURRENT_STEP="start"
trap 'echo "setup: FAILED in step \"$CURRENT_STEP\" (see the output above)" >&2' ERR
step() { CURRENT_STEP="$1"; printf '[setup %4ds] %s\n' "$((SECONDS - T0))" "$1"; }

need_root() {
    [ "$(id -u)" -eq 0 ] || { echo "setup: step \"$CURRENT_STEP\" needs root (apt-get); run as root or install: $*" >&2; exit 1; }
}

apt_install() {  # install the Debian packages of "$@" that are missing, and nothing else
    local missing=()
    for p in "$@"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
    done
    [ ${#missing[@]} -eq 0 ] && { echo "  all ${#} Debian packages present"; return 0; }
    need_root "${missing[@]}"
    echo "  installing: ${missing[*]}"
    apt-get update -q
    apt-get install -y -q --no-install-recommends "${missing[@]}"
}

debian_mirror() {  # the machine's own Debian mirror, for the trixie deb-src entry
    local uri
    uri=$(grep -rhoE '^(URIs:|deb)[[:space:]]+[^[:space:]]+' /etc/apt/sources.list /etc/apt/sources.list.d/*.sources /etc/apt/sources.list.d/*.list 2>/dev/null \
          | awk '{print $2}' | grep -v security | grep -E '/debian/?$' | head -n 1 || true)
    if [ -z "$uri" ]; then  # no host name is written into the project: the machine names it
        echo "setup: no Debian mirror in /etc/apt/sources.list or /etc/apt/sources.list.d;" >&2
        echo "       add this machine's Debian mirror there (a deb or URIs: line) and rerun" >&2
        exit 1
    fi
    echo "$uri"
}

# ---------------------------------------------------------------------------------------
step "detect platform"
[ -r /etc/os-release ] || { echo "setup: no /etc/os-release; this set-up is for Debian 12 and 13" >&2; exit 1; }
. /etc/os-release
DEBIAN=${VERSION_ID:-}
if [ "${ID:-}" != debian ] || { [ "$DEBIAN" != 12 ] && [ "$DEBIAN" != 13 ]; }; then
    echo "setup: found ${PRETTY_NAME:-unknown OS}; this set-up supports Debian 12 and 13." >&2
    echo "       Elsewhere install DOLFINx $DOLFINX_VERSION (conda-forge or the dolfinx/dolfinx:v$DOLFINX_VERSION image) and run: pip install -e .[dev]" >&2
    exit 1
fi
echo "  Debian $DEBIAN ($(cat /etc/debian_version)), $(nproc) cores"

# SLEPc (fenics_active.stability) and scipy (fenics_active.inference) come from Debian:
# slepc4py is built against Debian's PETSc, and libslepc-real-dev provides the /usr/lib/slepc
# link through which python3-slepc4py finds its module. libopenblas0-serial becomes the
# system's BLAS/LAPACK (Debian's alternatives; otherwise the reference netlib BLAS): MUMPS'
# factorisation of a 7,743-dof shell Jacobian took 0.90 s with netlib, 0.29 s with it;
# single-threaded, so MPI ranks do not oversubscribe the cores
COMMON=(make cmake git gcc g++ python3-dev python3-venv python3-pip python3-numpy python3-mpi4py
        python3-petsc4py python3-slepc4py libslepc-real-dev python3-scipy python3-gmsh
        libopenblas0-serial openmpi-bin libosmesa6 libgl1 libxrender1 ca-certificates)
if [ "$DEBIAN" = 13 ]; then
    step "Debian packages (python3-dolfinx $DOLFINX_VERSION)"
    apt_install "${COMMON[@]}" python3-dolfinx python3-h5py
else
    step "Debian packages (build dependencies of DOLFINx $DOLFINX_VERSION)"
    apt_install "${COMMON[@]}" pkg-config libpetsc-real-dev libhdf5-mpi-dev libboost-dev \
        libboost-timer-dev libpugixml-dev libspdlog-dev libptscotch-dev python3-h5py xz-utils
    if [ -f "$PREFIX/.complete" ]; then
        step "DOLFINx $DOLFINX_VERSION in $PREFIX (present)"
    else
        step "build DOLFINx $DOLFINX_VERSION into $PREFIX (several minutes, once per machine)"
        MIRROR=$(debian_mirror)  # an assignment, so that set -e stops on a missing mirror
        "$ROOT/scripts/build_dolfinx_debian12.sh" "$PREFIX" "$DOLFINX_VERSION" "$MIRROR"
    fi
fi

# ---------------------------------------------------------------------------------------
step "project environment $VENV"
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c 'import sys; sys.exit(sys.base_prefix != "/usr")' 2>/dev/null; then
    rm -rf "$VENV"
    /usr/bin/python3 -m venv --system-site-packages "$VENV"
fi
SITE=$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
if [ "$DEBIAN" = 12 ]; then  # the DOLFINx prefix joins the project environment through a .pth
    "$PREFIX/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])' > "$SITE/fenics_active_dolfinx.pth"
fi

step "install fenics_active (editable) and its Python dependencies"
STAMP="$VENV/.fenics_active_installed"
KEY=$(cat "$ROOT/pyproject.toml" | sha256sum | cut -c1-16)
if [ "$(cat "$STAMP" 2>/dev/null)" != "$KEY" ] || ! "$VENV/bin/python" -c 'import fenics_active' 2>/dev/null; then
    # numpy, mpi4py and petsc4py are Debian's and compiled against each other: pin numpy
    # so that no PyPI package (matplotlib, ...) replaces it with an incompatible release
    /usr/bin/python3 -c 'import numpy; print(f"numpy=={numpy.__version__}")' > "$VENV/constraints.txt"
    "$VENV/bin/python" -m pip install -q -c "$VENV/constraints.txt" -e "$ROOT[dev]" --config-settings editable_mode=compat
    echo "$KEY" > "$STAMP"
else
    echo "  up to date"
fi

step "check the FEniCSx stack"
"$VENV/bin/python" - "$DOLFINX_VERSION" <<'PY'
import sys
import basix, dolfinx, ffcx, ufl
want = sys.argv[1]
print(f"  dolfinx {dolfinx.__version__}, basix {basix.__version__}, ffcx {ffcx.__version__}, "
      f"ufl {ufl.__version__}, petsc4py {__import__('petsc4py').__version__}, "
      f"mpi4py {__import__('mpi4py').__version__}, gmsh {__import__('gmsh').__version__}, "
      f"slepc4py {__import__('slepc4py').__version__}, scipy {__import__('scipy').__version__}")
if dolfinx.__version__ != want:
    sys.exit(f"setup: dolfinx {dolfinx.__version__} found, {want} needed")
PY
step "done"
