# CTest registration of fenics_active's checks (there is nothing to compile).
#   ctest runs: the pytest suite in serial and under `mpirun -n 2`, every demo in its quick
#   mode under `mpirun -n 2`, and ruff. `make test` configures this and runs ctest.
cmake_minimum_required(VERSION 3.20)
project(fenics_active LANGUAGES NONE)
enable_testing()

set(PYTHON "${CMAKE_SOURCE_DIR}/.venv/bin/python" CACHE FILEPATH "Python of the project environment")
find_program(MPIEXEC NAMES mpirun mpiexec REQUIRED)
set(MPI_ENV
    OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
    OMPI_MCA_rmaps_base_oversubscribe=true PYTHONDONTWRITEBYTECODE=1)

# serial = one MPI rank per test; with pytest-xdist two such processes share the machine's
# two cores (a file's tests stay in one process, so its module fixtures are built once)
execute_process(COMMAND ${PYTHON} -c "import xdist" RESULT_VARIABLE NO_XDIST
                OUTPUT_QUIET ERROR_QUIET)
if(NO_XDIST EQUAL 0)
  set(PYTEST_WORKERS -n 2 --dist loadfile)
endif()
add_test(NAME pytest-serial
         COMMAND ${PYTHON} -m pytest -q --color=no --durations=15 ${PYTEST_WORKERS} tests
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
add_test(NAME pytest-mpi2
         COMMAND ${MPIEXEC} -n 2 ${PYTHON} -m pytest -q --color=no tests
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})

file(GLOB DEMOS RELATIVE ${CMAKE_SOURCE_DIR}/demos ${CMAKE_SOURCE_DIR}/demos/*.py)
foreach(demo ${DEMOS})
  get_filename_component(name ${demo} NAME_WE)
  add_test(NAME demo-${name}
           COMMAND ${MPIEXEC} -n 2 ${PYTHON} demos/${demo} --quick
                   --out ${CMAKE_BINARY_DIR}/demo-output/${name}
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
endforeach()

# the self-organised sphere from noise in the friction regime must make a ring (its
# quadrupole's ring-likeness, 0.976 measured at --quick; the viscous regime's spot: 0.028)
add_test(NAME demo-self_organised_constriction-noise
         COMMAND ${MPIEXEC} -n 2 ${PYTHON} demos/self_organised_constriction.py --quick
                 --seed noise --regime friction
                 --out ${CMAKE_BINARY_DIR}/demo-output/self_organised_constriction_noise
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(demo-self_organised_constriction-noise PROPERTIES FIXTURES_SETUP noise_ring)
add_test(NAME demo-self_organised_constriction-noise-is-a-ring
         COMMAND ${PYTHON} scripts/expect_row.py
                 ${CMAKE_BINARY_DIR}/demo-output/self_organised_constriction_noise/self_organised_constriction.csv
                 "ring_likeness>0.9" "regulator_max>1.5" "ring_radius<0.85"
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(demo-self_organised_constriction-noise-is-a-ring
                     PROPERTIES FIXTURES_REQUIRED noise_ring)

# a demo killed with SIGKILL mid-run and restarted from its checkpoint, on the same and on
# another number of ranks, against a run left alone (scripts/kill_restart.py)
foreach(ranks "2;2" "2;1" "1;2")
  list(GET ranks 0 before)
  list(GET ranks 1 after)
  add_test(NAME demo-restart-${before}-${after}
           COMMAND ${PYTHON} scripts/kill_restart.py demos/apical_constriction_sheet.py
                   --before ${before} --after ${after} --key torque --column fold_angle
                   --rtol 1e-12 --mpiexec ${MPIEXEC} --out ${CMAKE_BINARY_DIR}/demo-restart
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
endforeach()

# the same demo by the HHJ shell (`--bending hhj`), whole and killed and restarted: its
# checkpoint holds u by node and a restart recovers σ from it (measured: fold angle 2.3e-14
# from the uninterrupted run on 2 -> 1 ranks)
add_test(NAME demo-apical_constriction_sheet-hhj
         COMMAND ${MPIEXEC} -n 2 ${PYTHON} demos/apical_constriction_sheet.py --quick
                 --bending hhj --out ${CMAKE_BINARY_DIR}/demo-output/apical_constriction_sheet_hhj
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(demo-apical_constriction_sheet-hhj PROPERTIES FIXTURES_SETUP sheet_hhj)
# its fold at 1 rad against the exact hinge (measured 2.2e-5 on 20 x 1 P2 cells)
add_test(NAME demo-apical_constriction_sheet-hhj-fold
         COMMAND ${PYTHON} scripts/expect_row.py
                 ${CMAKE_BINARY_DIR}/demo-output/apical_constriction_sheet_hhj/apical_constriction_sheet.csv
                 "relative_error<1e-4"
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(demo-apical_constriction_sheet-hhj-fold PROPERTIES FIXTURES_REQUIRED sheet_hhj)
# the main demo by the HHJ shell (`--bending hhj`, P2, 30 µm cells to Δμ = 1)
add_test(NAME demo-ventral_furrow-hhj
         COMMAND ${MPIEXEC} -n 2 ${PYTHON} demos/ventral_furrow.py --quick --bending hhj
                 --out ${CMAKE_BINARY_DIR}/demo-output/ventral_furrow_hhj
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
foreach(ranks "2;1" "1;2")
  list(GET ranks 0 before)
  list(GET ranks 1 after)
  add_test(NAME demo-restart-hhj-${before}-${after}
           COMMAND ${PYTHON} scripts/kill_restart.py demos/apical_constriction_sheet.py
                   --before ${before} --after ${after} --key torque --column fold_angle
                   --rtol 1e-12 --mpiexec ${MPIEXEC} --out ${CMAKE_BINARY_DIR}/demo-restart
                   --bending hhj
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
endforeach()

# a flow (the self-organised ring: ALE, a transported regulator, its volume held) killed two
# steps past its checkpoint, restarted on the same and on another number of ranks: the rows
# written after the checkpoint must come back once, the series must hold each time once
# (measured: ring radius 1.6e-15 from the uninterrupted run on 2 -> 2 ranks, 6.2e-14 on 2 -> 1)
foreach(ranks "2;2" "2;1")
  list(GET ranks 0 before)
  list(GET ranks 1 after)
  add_test(NAME demo-restart-flow-${before}-${after}
           COMMAND ${PYTHON} scripts/kill_restart.py demos/self_organised_constriction.py
                   --before ${before} --after ${after} --key time --column ring_radius
                   --rows-past-checkpoint 2 --rtol 1e-12 --mpiexec ${MPIEXEC}
                   --out ${CMAKE_BINARY_DIR}/demo-restart
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
endforeach()

# the validation registry at the issue's tolerances, on two ranks, with its JSON record
add_test(NAME validate
         COMMAND ${MPIEXEC} -n 2 ${CMAKE_SOURCE_DIR}/.venv/bin/fenics-active validate
                 rollup-moment rollup-hhj active-hinge end-shear scordelis-lo slit-annular
                 flat-fluid-dispersion flat-elastic-dispersion cortex-ring cortex-octant helfrich-bending
                 thin-ring pinched-cylinder pinched-hemisphere snap-arch odd-viscosity chiral-flow
                 mechanochemical-flat normal-torque
                 stability-dispersion stability-active-sheet stability-buckling
                 --json ${CMAKE_BINARY_DIR}/validation.json
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})

# the elastic cases again with the plain (displacement) membrane strain instead of the
# default Regge interpolation (issue 9: every case passes with both methods)
add_test(NAME validate-plain
         COMMAND ${MPIEXEC} -n 2 ${CMAKE_SOURCE_DIR}/.venv/bin/fenics-active validate
                 --membrane plain
                 rollup-moment active-hinge end-shear scordelis-lo slit-annular
                 flat-elastic-dispersion pinched-cylinder pinched-hemisphere snap-arch normal-torque
                 --json ${CMAKE_BINARY_DIR}/validation-plain.json
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})

# the Hookean cases (with the active torque of active-hinge, the arc-length path of
# snap-arch, the buckling spectrum of stability-buckling and the normal torque H1 of
# normal-torque's two strips) again with the HHJ bending method (hhj_shell): every case HHJ
# can pose. pinched-cylinder runs on 24 x 24 by HHJ (it converges from above under point
# loads: 1.37 % at C0-IP's 16 x 16), thin-ring with the mixed bending measure (the covariant
# one is 2.5e-3 from the ring formula at R/t = 10). Left out: flat-elastic-dispersion, a flow
# (C0-IP only). slit-annular at its full 16 x 100 is in since the mixed Newton iteration
# (standard Newton diverged in its first load step)
set(HHJ_CASE_LIST rollup-moment active-hinge end-shear slit-annular scordelis-lo
    pinched-hemisphere pinched-cylinder thin-ring snap-arch stability-buckling normal-torque)
string(REPLACE ";" " " HHJ_CASES "${HHJ_CASE_LIST}")  # one string, for bash -c below
add_test(NAME validate-hhj
         COMMAND ${MPIEXEC} -n 2 ${CMAKE_SOURCE_DIR}/.venv/bin/fenics-active validate
                 --bending hhj ${HHJ_CASE_LIST}
                 --json ${CMAKE_BINARY_DIR}/validation-hhj.json
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})

# every case at its coarse level on 1, 2 and 3 ranks (3 oversubscribed): the records must
# agree to 1e-9 of their scale plus the value's round-off resolution where the case states
# one (`Record.resolution`): the one-step growth rates of flat-*-dispersion, whose smallest
# (sigma = 0.0126) the ranks move by 1.6e-9 of itself, as rounding the positions once more
# does (tests/test_viscous.py); the rest within 8.7e-10 (helfrich-bending, bit-identical
# when run again; the P3 pinched hemisphere 4.0e-10, which MUMPS' fill-reducing ordering
# alone moves by 2.9e-10 in serial); logs and JSON in build/ranks/
set(FA ${CMAKE_SOURCE_DIR}/.venv/bin/fenics-active)
set(RANKS_DIR ${CMAKE_BINARY_DIR}/ranks)
set(SPECTRA "stability-dispersion stability-active-sheet")  # one string: it goes into bash -c
add_test(NAME validate-ranks
         COMMAND bash -c "mkdir -p ${RANKS_DIR} && rm -f ${RANKS_DIR}/coarse-*.json && for n in 1 2 3; do ${MPIEXEC} -n $n ${FA} validate --level coarse --skip ${SPECTRA} --json ${RANKS_DIR}/coarse-$n.json > ${RANKS_DIR}/coarse-$n.log 2>&1; done; ${FA} compare --rtol 1e-9 ${RANKS_DIR}/coarse-1.json ${RANKS_DIR}/coarse-2.json ${RANKS_DIR}/coarse-3.json"
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
# eigenvalues of the flat strips (non-symmetric pencils) and the secant thresholds built on
# them, on 1, 2 and 3 ranks: to 1e-9 of their scale plus each value's round-off resolution
# (`stability.solve_pencil(..., resolution=True)`: the first-order change of σ under unit
# round-off in every entry of K and D). The stiff pencil resolves its slow rates coarsely:
# 1.1e-8 absolute on the coarse S2 strip, up to 5.6e-6 of a value's scale, and the ranks
# differ by at most 0.31 of it (1.1e-7 of the scale; compared at 1e-6 before it was measured)
add_test(NAME validate-ranks-spectra
         COMMAND bash -c "mkdir -p ${RANKS_DIR} && rm -f ${RANKS_DIR}/spectra-*.json && for n in 1 2 3; do ${MPIEXEC} -n $n ${FA} validate --level coarse ${SPECTRA} --json ${RANKS_DIR}/spectra-$n.json > ${RANKS_DIR}/spectra-$n.log 2>&1; done; ${FA} compare --rtol 1e-9 ${RANKS_DIR}/spectra-1.json ${RANKS_DIR}/spectra-2.json ${RANKS_DIR}/spectra-3.json"
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})

# the HHJ shell's cases (those of validate-hhj) at their coarse level on 1, 2 and 3 ranks,
# compared as above: its moments are unknowns of their own, factorised by MUMPS' LDLT
# wherever its Jacobian is symmetric (`hhj_shell`), so this is also that factorisation on
# three ranks; the same forms as validate-hhj
add_test(NAME validate-ranks-hhj
         COMMAND bash -c "mkdir -p ${RANKS_DIR} && rm -f ${RANKS_DIR}/hhj-*.json && for n in 1 2 3; do ${MPIEXEC} -n $n ${FA} validate --bending hhj --level coarse ${HHJ_CASES} --json ${RANKS_DIR}/hhj-$n.json > ${RANKS_DIR}/hhj-$n.log 2>&1; done; ${FA} compare --rtol 1e-9 ${RANKS_DIR}/hhj-1.json ${RANKS_DIR}/hhj-2.json ${RANKS_DIR}/hhj-3.json"
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})

add_test(NAME ruff COMMAND ${CMAKE_SOURCE_DIR}/.venv/bin/ruff check ${CMAKE_SOURCE_DIR})

get_property(ALL_TESTS DIRECTORY PROPERTY TESTS)
# generous: on a fresh machine the JIT cache is cold and the first pytest run compiles every form
set_tests_properties(${ALL_TESTS} PROPERTIES ENVIRONMENT "${MPI_ENV}" TIMEOUT 5400)
