# The two commands of the README: `make demo` and `make test`. Both run the set-up first
# (scripts/setup.sh: idempotent, seconds when everything is in place).
SHELL := /bin/bash
PYTHON := .venv/bin/python
NP ?= 2
# Open MPI refuses root without these; sessions and CI run as root.
export OMPI_ALLOW_RUN_AS_ROOT := 1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM := 1
export OMPI_MCA_rmaps_base_oversubscribe := true

.PHONY: setup demo pictures test lint clean

setup:
	@bash scripts/setup.sh

demo: setup
	mpirun -n $(NP) $(PYTHON) demos/ventral_furrow.py

# the README gallery: three demos in full, their composite pictures copied into docs/
pictures: setup
	mpirun -n $(NP) $(PYTHON) demos/ventral_furrow.py
	mpirun -n $(NP) $(PYTHON) demos/cortex_cytokinesis.py
	mpirun -n $(NP) $(PYTHON) demos/self_organised_constriction.py
	cp output/ventral_furrow/ventral_furrow.png output/cortex_cytokinesis/cortex_cytokinesis.png \
	   output/self_organised_constriction/self_organised_constriction.png docs/

# the whole CTest matrix: pytest in serial and on 2 ranks, every demo in quick mode, ruff
test: setup
	@cmake -S . -B build -DPYTHON=$(CURDIR)/$(PYTHON) > build.log 2>&1 || { cat build.log; exit 1; }
	ctest --test-dir build --output-on-failure --timeout 2400

lint:
	.venv/bin/ruff check .

clean:
	rm -rf build build.log output
