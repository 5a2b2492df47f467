# jamrod: make setup | build | decks | run-case CASE=... | sweep | test | mutants | bench | studies | tables | clean
SHELL := /bin/bash
# mpicxx brings MPI's include and link flags (make's built-in default CXX is g++).
ifeq ($(origin CXX),default)
CXX := mpicxx
endif
CXXFLAGS ?= -O2 -g -Wall -Wextra -Wno-unused-parameter -std=c++11 -DOMPI_SKIP_MPICXX -DMPICH_SKIP_MPICXX
LIGGGHTS_INC ?= /usr/include/liggghts
VENV := .venv
PY := $(VENV)/bin/python
CASE ?= 3d_half_jammed
NP ?= 1
J ?= 2

APT_PACKAGES := liggghts libliggghts-dev libopenmpi-dev openmpi-bin
SOURCES := $(wildcard src/*.cpp)
HEADERS := $(wildcard src/*.h)

.PHONY: setup apt venv build kernel-tests decks run-case sweep test mutants bench bench-peer-deps bench-tradeoff studies tables clean

setup: apt venv

# Debian's LIGGGHTS 3.8.0 and OpenMPI; --no-install-recommends keeps ParaView and a desktop out.
apt:
	@missing=""; for p in $(APT_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing:$$missing"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -q && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -q --no-install-recommends $$missing; \
	fi

$(VENV)/.installed: pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	touch $@

venv: $(VENV)/.installed

build: build/liggghts-jamrod

build/liggghts-jamrod: $(SOURCES) $(HEADERS) | apt
	@mkdir -p build
	$(CXX) $(CXXFLAGS) -isystem $(LIGGGHTS_INC) -Isrc $(SOURCES) -o $@ -lliggghts

# The pure kernels' test programs (tests/kernels/test_NAME.cpp -> build/test_NAME), plain g++ and no
# LIGGGHTS: tests/test_skin_kernels.py builds and runs them.
KERNEL_CXX ?= g++
KERNEL_CXXFLAGS ?= -O2 -g -Wall -Wextra -std=c++11
KERNEL_TESTS := $(patsubst tests/kernels/%.cpp,build/%,$(wildcard tests/kernels/test_*.cpp))

kernel-tests: $(KERNEL_TESTS)

build/test_%: tests/kernels/test_%.cpp $(wildcard tests/kernels/*.h) $(HEADERS)
	@mkdir -p build
	$(KERNEL_CXX) $(KERNEL_CXXFLAGS) -Isrc -Itests/kernels $< -o $@

decks: venv
	$(VENV)/bin/jamrod render --all

run-case: setup build
	$(VENV)/bin/jamrod run $(CASE) --np $(NP)

sweep: setup build
	$(VENV)/bin/jamrod sweep 3d_vacuum_sweep -j $(J)

test: setup build
	$(PY) -m pytest -q

# One-line changes to the plugin's physics, each rebuilt outside the tree and run against the tests that must
# catch it (tests/mutants.toml; one line a mutant: killed or SURVIVED). Not part of `make test`: it rebuilds a
# file per mutant. ONLY=name1,name2 runs those alone.
mutants: setup build
	nice -n 10 $(PY) tests/mutants.py tests/mutants.toml $(if $(ONLY),--only $(ONLY))

bench: setup build bench-peer-deps
	$(PY) bench/run_all.py

# LAMMPS for bench/bench_lammps_peer.py only, in its own venv (its MPICH mpiexec stays off .venv's PATH).
PEER_VENV := .venv-peer
LAMMPS_WHEEL ?= lammps[mpi]==2025.7.22.4.0
$(PEER_VENV)/.installed:
	python3 -m venv $(PEER_VENV)
	$(PEER_VENV)/bin/python -m pip install -q '$(LAMMPS_WHEEL)'
	touch $@

bench-peer-deps: $(PEER_VENV)/.installed

# The studies (studies/): each writes its results into results/ (and figures into docs/figures/);
# studies/tables.py then rebuilds the docs' tables from results/. Hours in all on 2 cores.
STUDIES := report_comparison membrane_study membrane_convergence membrane_timestep loading_study fast_preset_study \
           bag_probe_study bag_fast_study tradeoff tradeoff_ensemble
studies: setup build
	@for s in $(STUDIES); do echo "== studies/$$s.py"; $(PY) studies/$$s.py || exit 1; done
	$(PY) studies/tables.py --write

# The speed-accuracy study alone (~9 min): the study, its ensemble of references, the membrane time step.
bench-tradeoff: setup build
	$(PY) studies/tradeoff.py
	$(PY) studies/tradeoff_ensemble.py
	$(PY) studies/membrane_timestep.py

# The docs' tables from results/ (seconds; tests/test_results_tables.py checks they agree).
tables: venv
	$(PY) studies/tables.py --write

clean:
	rm -rf build runs bench/out
