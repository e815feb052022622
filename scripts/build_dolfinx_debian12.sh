#!/usr/bin/env bash
# Build DOLFINx (C++ and Python) from Debian 13's source tarball on Debian 12, against
# Debian 12's PETSc 3.18, HDF5, Boost, pugixml, spdlog and PT-Scotch, with basix, FFCx and
# UFL from PyPI. Usage: build_dolfinx_debian12.sh PREFIX VERSION MIRROR
# The prefix is a venv (on /usr/bin/python3, with system site packages) that also holds the
# C++ library; it is marked complete only when everything built and imports.
set -euo pipefail
PREFIX=$1 VERSION=$2 MIRROR=$3
T0=$SECONDS
CURRENT_STEP="start"
trap 'echo "setup: FAILED in step \"$CURRENT_STEP\" of the DOLFINx build (see above)" >&2' ERR
step() { CURRENT_STEP="$1"; printf '[setup: build DOLFINx %4ds] %s\n' "$((SECONDS - T0))" "$1"; }

WORK="$PREFIX.build"
rm -rf "$PREFIX" "$WORK"
mkdir -p "$WORK"

step "fetch fenics-dolfinx_$VERSION.orig.tar.gz (trixie deb-src on $MIRROR)"
LIST=/etc/apt/sources.list.d/fenics-active-trixie-src.list
echo "deb-src $MIRROR trixie main" > "$LIST"
apt-get update -q -o Dir::Etc::sourcelist="$LIST" -o Dir::Etc::sourceparts="-" -o APT::Get::List-Cleanup="0"
# the .dsc may be refused while the tarball arrives: the tarball is what counts
(cd "$WORK" && apt-get source --download-only -q "fenics-dolfinx" || true)
rm -f "$LIST"
TARBALL="$WORK/fenics-dolfinx_$VERSION.orig.tar.gz"
[ -f "$TARBALL" ] || { echo "setup: $TARBALL was not fetched (is trixie's fenics-dolfinx still $VERSION?)" >&2; exit 1; }
mkdir -p "$WORK/src" && tar -xzf "$TARBALL" -C "$WORK/src" --strip-components=1

step "Python build environment in $PREFIX (basix, FFCx, UFL from PyPI)"
/usr/bin/python3 -m venv --system-site-packages "$PREFIX"
"$PREFIX/bin/python" -m pip install -q "fenics-basix==$VERSION" "fenics-ffcx==$VERSION" \
    "fenics-ufl==2024.2.0" "nanobind==2.4.0" "scikit-build-core[pyproject]" setuptools wheel
BASIX_DIR=$("$PREFIX/bin/python" -c 'import basix, os; print(os.path.join(os.path.dirname(basix.__file__), "lib", "cmake", "basix"))')

step "C++ library (cmake, $(nproc) jobs)"
cmake -S "$WORK/src/cpp" -B "$WORK/build-cpp" -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_INSTALL_PREFIX="$PREFIX" -DBasix_DIR="$BASIX_DIR" -DPython3_EXECUTABLE="$PREFIX/bin/python" \
    -DDOLFINX_ENABLE_SCOTCH=ON -DDOLFINX_ENABLE_PARMETIS=OFF -DDOLFINX_ENABLE_KAHIP=OFF \
    -DDOLFINX_ENABLE_ADIOS2=OFF -DDOLFINX_ENABLE_SLEPC=OFF -DBUILD_TESTING=OFF > "$WORK/cmake-cpp.log"
cmake --build "$WORK/build-cpp" -j "$(nproc)" > "$WORK/build-cpp.log" 2>&1 || { tail -40 "$WORK/build-cpp.log"; false; }
cmake --install "$WORK/build-cpp" > /dev/null

step "patch: Debian names PETSc's library libpetsc_real.so"
# dolfinx/utils.py loads PETSC_DIR/PETSC_ARCH/lib/libpetsc.so at import; Debian 13 patches
# the same place in its own package.
UTILS="$WORK/src/python/dolfinx/utils.py"
LINE='os.path.join(petsc_dir, petsc_arch, "lib", "libpetsc.so"),'
grep -qF "$LINE" "$UTILS" || { echo "setup: utils.py no longer names libpetsc.so; review the patch" >&2; exit 1; }
sed -i "s|^\( *\)${LINE}|&\n\1${LINE/libpetsc.so/libpetsc_real.so}|" "$UTILS"
grep -q libpetsc_real.so "$UTILS"

step "Python bindings (pip, no build isolation)"
CMAKE_PREFIX_PATH="$PREFIX" CMAKE_BUILD_PARALLEL_LEVEL="$(nproc)" \
    "$PREFIX/bin/python" -m pip install -q --no-build-isolation "$WORK/src/python" > "$WORK/build-python.log" 2>&1 \
    || { tail -40 "$WORK/build-python.log"; false; }

step "check import"
(cd / && "$PREFIX/bin/python" -c "import dolfinx; assert dolfinx.__version__ == '$VERSION', dolfinx.__version__; print('  dolfinx', dolfinx.__version__, 'from', dolfinx.__file__)")
touch "$PREFIX/.complete"
rm -rf "$WORK"
step "done"
