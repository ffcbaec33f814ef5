# crash_pipeline: one plain entry point. `make run` and `make test` set everything up themselves
# (a .venv with the pinned ROS 2 wheels, the msg_defs interfaces built into it, this package
# installed) and are fast when already set up: each step leaves a stamp in .venv.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
BAG    ?= bags/pole_35kmh
OUT    ?= out

MSG_SRC := $(wildcard msg_defs/msg/*.msg) msg_defs/CMakeLists.txt msg_defs/package.xml
PKG_SRC := setup.py setup.cfg package.xml $(wildcard crash_pipeline/core/native/*.c crash_pipeline/core/native/*.h)

.PHONY: run test setup lint bench clean distclean

run: setup
	$(VENV)/bin/crash-pipeline replay $(BAG) --out $(OUT)/$(notdir $(BAG))

# Lint first (ruff, config in ruff.toml), then the suite on two workers (pytest-xdist), each
# test file on one (module fixtures run once). One BLAS thread: see crash_pipeline/__init__.py
# (pytest imports numpy before the package).
test: setup
	$(VENV)/bin/ruff check .
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(PY) -m pytest -n 2 --dist loadfile $(PYTEST_ARGS)

setup: $(VENV)/.pkg-installed

lint: setup
	$(VENV)/bin/ruff check .

bench: setup
	for b in benchmarks/bench_*.py; do echo "== $$b"; OPENBLAS_NUM_THREADS=1 $(PY) $$b || exit 1; done

$(VENV)/.deps-installed: requirements.txt scripts/fix_ros_wheels.py
	@$(PYTHON) -c 'import sys; assert sys.version_info[:2] == (3, 11), \
	  "the ROS 2 PyPI wheels are cp311: need Python 3.11, got " + sys.version.split()[0]'
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	touch $(VENV)/COLCON_IGNORE  # colcon must not take the wheels' package.xml files for sources
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.txt
	$(PY) scripts/fix_ros_wheels.py $(VENV)
	touch $@

# msg_defs is an ament_cmake interface package; installed into the venv prefix it needs no
# environment variables at run time (docs/ros2_wheels.md, defect 2: the prefix paths at build time).
$(VENV)/.msgs-built: $(VENV)/.deps-installed $(MSG_SRC)
	rm -rf build/msg_defs && mkdir -p build/msg_defs
	cd build/msg_defs && PATH="$(abspath $(VENV))/bin:$$PATH" \
	  AMENT_PREFIX_PATH="$(abspath $(VENV))" CMAKE_PREFIX_PATH="$(abspath $(VENV))" \
	  cmake $(abspath msg_defs) -DCMAKE_INSTALL_PREFIX="$(abspath $(VENV))" \
	    -DPython3_EXECUTABLE="$(abspath $(PY))" -DBUILD_TESTING=OFF \
	    -DCMAKE_BUILD_TYPE=Release > cmake-configure.log 2>&1 \
	  || { tail -30 cmake-configure.log; exit 1; }
	cd build/msg_defs && $(MAKE) --no-print-directory -j2 install > cmake-build.log 2>&1 \
	  || { tail -30 cmake-build.log; exit 1; }
	touch $@

$(VENV)/.pkg-installed: $(VENV)/.msgs-built $(PKG_SRC)
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	touch $@

clean:
	rm -rf build install log out

distclean: clean
	rm -rf $(VENV)
