# Intaglio: every target does its own set-up on a fresh Debian machine that
# has Python 3.11 (and 3.13 for the second engine wheel).
#   make demo   build the extension, install it into a temporary Blender user
#               folder, run every available operation, write out/demo.{blend,ngc,png}
#   make test   the test suite (engine, cam, add-on), as CI runs it (derandomized)
#   make explore  the same with fresh random hypothesis examples
#   make dist   dist/intaglio-<version>.zip with cp311 and cp313 engine wheels

SHELL := /bin/bash
VERSION := 0.1.0
VENV := .venv
PY := $(VENV)/bin/python
# A Python of the given minor version: on PATH, or under pyenv.
find_python = $(shell command -v python$(1) 2>/dev/null | grep -v shims || \
                ls -d $${PYENV_ROOT:-$$HOME/.pyenv}/versions/$(1).*/bin/python$(1) 2>/dev/null | tail -1 || \
                command -v python$(1))
PY311 ?= $(call find_python,3.11)
PY313 ?= $(call find_python,3.13)
PYTEST_ARGS ?= -m "not slow"

ENGINE_SOURCES := $(shell find native -path native/build -prune -o -type f \( -name '*.cpp' -o -name '*.hpp' -o -name 'CMakeLists.txt' -o -name 'pyproject.toml' \) -print)
WHEEL311 := wheels/intaglio_native-$(VERSION)-cp311-cp311-linux_x86_64.whl
WHEEL313 := wheels/intaglio_native-$(VERSION)-cp313-cp313-linux_x86_64.whl
ZIP := dist/intaglio-$(VERSION).zip
BLENDER_EXT = $(PY) $(shell ls -d $(VENV)/lib/python3.11/site-packages/bpy/*/scripts/addons_core/bl_pkg/cli/blender_ext.py 2>/dev/null | head -1)

.PHONY: demo test explore dist venv engine debian-packages grbl-validator bench clean

venv: $(VENV)/.stamp
$(VENV)/.stamp: requirements-dev.txt
	@test -n "$(PY311)" || { echo "error: Python 3.11 not found (install it or set PY311=/path/to/python3.11)"; exit 1; }
	$(PY311) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements-dev.txt
	touch $@

# Debian packages the tests use: LinuxCNC's rs274 interpreter checks our G-code.
debian-packages:
	@if ! command -v rs274 >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = 0 ]; then apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq linuxcnc-uspace; \
	  else echo "note: rs274 missing; run 'sudo apt-get install linuxcnc-uspace' for the G-code tests"; fi; \
	fi

# grbl 1.1's own G-code parser (grbl-sim's gvalidate) for tests/cam/test_gcode_grbl.py,
# built once into a cache outside the checkout (the script skips a finished build).
GRBL_TOOLS ?= ../shared/tools/grbl
grbl-validator:
	@test -x $(GRBL_TOOLS)/build-gvalidate || { echo "error: $(GRBL_TOOLS)/build-gvalidate not found (shared/ beside the checkout, or set GRBL_TOOLS)"; exit 1; }
	$(GRBL_TOOLS)/build-gvalidate $${XDG_CACHE_HOME:-$$HOME/.cache}/grbl-gvalidate

# The cp311 engine wheel, built incrementally, installed into build/pyengine for the
# tests (kept out of the venv so the demo can prove the zip's own wheel is used).
engine: $(WHEEL311)
$(WHEEL311): $(VENV)/.stamp $(ENGINE_SOURCES)
	mkdir -p wheels build
	$(PY) -m pip wheel --quiet --no-build-isolation --no-deps -w wheels ./native
	rm -rf build/pyengine
	$(PY) -m pip install --quiet --no-deps --target build/pyengine $@
	touch $@

$(WHEEL313): $(ENGINE_SOURCES)
	@test -n "$(PY313)" || { echo "error: Python 3.13 not found (set PY313=/path/to/python3.13)"; exit 1; }
	test -x build/venv313/bin/python || $(PY313) -m venv build/venv313
	build/venv313/bin/python -m pip install --quiet scikit-build-core pybind11 numpy
	build/venv313/bin/python -m pip wheel --quiet --no-build-isolation --no-deps -w wheels ./native
	touch $@

test: venv engine dist debian-packages grbl-validator
	$(PY) -m pytest $(PYTEST_ARGS)

# Property tests with fresh random examples (the suite itself is derandomized):
# for development; keep what it finds as @example or fixture regressions.
explore: venv engine dist debian-packages grbl-validator
	INTAGLIO_HYPOTHESIS=explore $(PY) -m pytest $(PYTEST_ARGS)

dist: $(ZIP)
$(ZIP): $(WHEEL311) $(WHEEL313) blender_manifest.toml $(shell git ls-files '*.py' 2>/dev/null)
	mkdir -p dist
	rm -f $@
	$(BLENDER_EXT) build --source-dir . --output-filepath $@
	$(BLENDER_EXT) validate $@
	@echo "built $@"

demo: $(ZIP)
	mkdir -p out
	$(PY) examples/demo.py --zip $(ZIP) --out out

bench: venv engine
	for b in bench/bench_*.py; do PYTHONPATH=build/pyengine:build/pkgroot $(PY) $$b || exit 1; done

clean:
	rm -rf build dist wheels out native/build
