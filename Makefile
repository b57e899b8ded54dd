# Intaglio: every target does its own set-up on a fresh Debian machine that
# has Python 3.11 (and 3.13 for the second engine wheel).
#   make demo   build the extension, install it into a temporary Blender user
#               folder, run every available operation, write out/demo.{blend,ngc,png}
#   make test   the test suite (engine, cam, add-on), as CI runs it (derandomized)
#   make explore  the same with fresh random hypothesis examples
#   make dist   dist/intaglio-<version>.zip with cp311 and cp313 engine wheels
#               (manylinux_2_28, built with zig) and the manifold3d and shapely wheels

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
PYTEST_ARGS ?= -m "not slow" --durations=25

ENGINE_SOURCES := $(shell find native -path native/build -prune -o -type f \( -name '*.cpp' -o -name '*.hpp' -o -name 'CMakeLists.txt' -o -name 'pyproject.toml' -o -path 'native/toolchain/*' \) -print)
# The engine wheels load on every Linux with glibc 2.28 or later (RHEL/Rocky 8+,
# Debian 10+, Ubuntu 18.10+): zig's clang from PyPI targets glibc 2.28 and links
# libc++ statically (native/toolchain/), auditwheel checks the symbols and tags them.
MANYLINUX := manylinux_2_28_x86_64
ZIG = $(abspath $(VENV))/lib/python3.11/site-packages/ziglang/zig
ENGINE_WHEEL_CONFIG = -C cmake.define.CMAKE_TOOLCHAIN_FILE=$(CURDIR)/native/toolchain/zig-manylinux.cmake \
                      -C build-dir=build/zig-{wheel_tag}
WHEEL311 := wheels/intaglio_native-$(VERSION)-cp311-cp311-$(MANYLINUX).whl
WHEEL313 := wheels/intaglio_native-$(VERSION)-cp313-cp313-$(MANYLINUX).whl
# manifold3d (the Exact simulation's booleans) is bundled too; keep it equal to
# requirements-dev.txt's pin and blender_manifest.toml's wheel names.
MANIFOLD3D_VERSION := 4.0.0
manifold3d_wheel = wheels/manifold3d-$(MANIFOLD3D_VERSION)-cp$(1)-cp$(1)-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl
M3D311 := $(call manifold3d_wheel,311)
M3D313 := $(call manifold3d_wheel,313)
# shapely (GEOS: the union of overlapping letters, cam/fill.py) likewise.
SHAPELY_VERSION := 2.2.0
shapely_wheel = wheels/shapely-$(SHAPELY_VERSION)-cp$(1)-cp$(1)-manylinux_2_24_x86_64.manylinux_2_28_x86_64.whl
SHP311 := $(call shapely_wheel,311)
SHP313 := $(call shapely_wheel,313)
PYPI_WHEELS := $(M3D311) $(M3D313) $(SHP311) $(SHP313)
ZIP := dist/intaglio-$(VERSION).zip
BLENDER_EXT = $(PY) $(shell ls -d $(VENV)/lib/python3.11/site-packages/bpy/*/scripts/addons_core/bl_pkg/cli/blender_ext.py 2>/dev/null | head -1)

.PHONY: demo test explore dist venv engine debian-packages grbl-validator bench clean clean-envs

# bpy wheels (350-430 MB each) are kept in a wheelhouse outside the checkout, shared
# by fresh clones and the clean-environment tier (pip's own cache may not keep them).
WHEELHOUSE := $${XDG_CACHE_HOME:-$$HOME/.cache}/intaglio/wheelhouse
venv: $(VENV)/.stamp
$(VENV)/.stamp: requirements-dev.txt
	@test -n "$(PY311)" || { echo "error: Python 3.11 not found (install it or set PY311=/path/to/python3.11)"; exit 1; }
	$(PY311) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip download --quiet --no-deps -d $(WHEELHOUSE) $$(grep -E '^bpy==' requirements-dev.txt)
	$(PY) -m pip install --quiet --find-links $(WHEELHOUSE) -r requirements-dev.txt
	touch $@

# Debian packages the tests use: LinuxCNC's rs274 interpreter checks our G-code (it needs
# only linuxcnc-uspace's Depends; its Recommends, a real-time kernel, firmware, Qt and GUI
# modules, docs, are for running a machine); the fonts are the lettering tests' script,
# brush, italic and heavy serif faces (tests/addon/test_lettering_fonts.py), and the Hershey
# fonts become the single-line TrueType font the engraving tests build.
DEBIAN_PACKAGES := linuxcnc-uspace fonts-dancingscript fonts-kaushanscript fonts-freefont-ttf fonts-kristi \
                   hershey-fonts-data
debian-packages:
	@missing=$$(for p in $(DEBIAN_PACKAGES); do dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing; \
	  else echo "note: missing Debian packages for the tests; run 'sudo apt-get install --no-install-recommends" $$missing"'"; fi; \
	fi

# grbl 1.1's own G-code parser (grbl-sim's gvalidate) for tests/cam/test_gcode_grbl.py,
# built once into a cache outside the checkout (the script skips a finished build). Its
# sources are in shared/ beside the checkout, or beside the repository it was cloned from.
ORIGIN := $(shell git config --get remote.origin.url 2>/dev/null)
GRBL_TOOLS ?= $(firstword $(wildcard ../shared/tools/grbl $(ORIGIN)/../shared/tools/grbl) ../shared/tools/grbl)
grbl-validator:
	@test -x $(GRBL_TOOLS)/build-gvalidate || { echo "error: $(GRBL_TOOLS)/build-gvalidate not found (shared/ beside the checkout or its origin, or set GRBL_TOOLS)"; exit 1; }
	$(GRBL_TOOLS)/build-gvalidate $${XDG_CACHE_HOME:-$$HOME/.cache}/grbl-gvalidate

# An engine wheel with the given Python ($(1)) and ABI tag ($(2)): built with zig
# (incrementally, in native/build/zig-<tag>), then `auditwheel repair --only-plat`
# fails unless its symbols allow $(MANYLINUX), and writes it to wheels/ so tagged.
define engine_wheel
	mkdir -p wheels build/rawwheels
	rm -f build/rawwheels/intaglio_native-$(VERSION)-$(2)-*.whl
	ZIG=$(ZIG) $(1) -m pip wheel --quiet --no-build-isolation --no-deps -w build/rawwheels $(ENGINE_WHEEL_CONFIG) $(3) ./native
	PATH=$(abspath $(VENV))/bin:$$PATH $(PY) -m auditwheel repair --plat $(MANYLINUX) --only-plat -w wheels \
	  build/rawwheels/intaglio_native-$(VERSION)-$(2)-linux_x86_64.whl
	touch $@
endef

# The cp311 engine wheel, built incrementally, installed into build/pyengine for the
# tests (kept out of the venv so the demo can prove the zip's own wheel is used).
engine: $(WHEEL311)
$(WHEEL311): $(VENV)/.stamp $(ENGINE_SOURCES)
	$(call engine_wheel,$(PY),cp311-cp311)
	rm -rf build/pyengine
	$(PY) -m pip install --quiet --no-deps --target build/pyengine $@

# The cp313 wheel links the cp311 build's engine archive (no Python in it, same zig
# toolchain and flags): only the bindings are compiled again.
CORE_ARCHIVE := $(CURDIR)/native/build/zig-cp311-cp311-linux_x86_64/libintaglio_core.a
$(WHEEL313): $(WHEEL311)
	@test -n "$(PY313)" || { echo "error: Python 3.13 not found (set PY313=/path/to/python3.13)"; exit 1; }
	test -x build/venv313/bin/python || $(PY313) -m venv build/venv313
	build/venv313/bin/python -m pip install --quiet scikit-build-core pybind11 numpy
	$(call engine_wheel,build/venv313/bin/python,cp313-cp313,-C cmake.define.INTAGLIO_CORE_ARCHIVE=$(CORE_ARCHIVE))

# manifold3d's and shapely's own manylinux wheels from PyPI, one per Python ABI.
$(M3D311) $(SHP311): WHEEL_PYTHON := 3.11
$(M3D313) $(SHP313): WHEEL_PYTHON := 3.13
$(M3D311) $(M3D313): WHEEL_REQUIREMENT := manifold3d==$(MANIFOLD3D_VERSION)
$(SHP311) $(SHP313): WHEEL_REQUIREMENT := shapely==$(SHAPELY_VERSION)
$(PYPI_WHEELS): | $(VENV)/.stamp
	$(PY) -m pip download --quiet --only-binary=:all: --no-deps --platform manylinux_2_28_x86_64 \
	  --python-version $(WHEEL_PYTHON) -d wheels $(WHEEL_REQUIREMENT)
	@test -f $@ || { echo "error: PyPI's $(WHEEL_REQUIREMENT) wheel for $(WHEEL_PYTHON) is not $@"; exit 1; }

# The suite includes the clean-environment tier (tests/clean_env): the zip in bpy
# 4.2 LTS, 5.0 and the newest bpy, in venvs cached under $(CLEAN_ENVS) (the first
# run downloads bpy; `make clean-envs` removes the venvs and the wheelhouse).
CLEAN_ENVS := $${XDG_CACHE_HOME:-$$HOME/.cache}/intaglio/envs
test: venv engine dist debian-packages grbl-validator
	INTAGLIO_PYTHON3_11="$(PY311)" INTAGLIO_PYTHON3_13="$(PY313)" $(PY) -m pytest $(PYTEST_ARGS)

# Property tests with fresh random examples (the suite itself is derandomized):
# for development; keep what it finds as @example or fixture regressions.
explore: venv engine dist debian-packages grbl-validator
	INTAGLIO_HYPOTHESIS=explore INTAGLIO_PYTHON3_11="$(PY311)" INTAGLIO_PYTHON3_13="$(PY313)" $(PY) -m pytest $(PYTEST_ARGS)

dist: $(ZIP)
$(ZIP): $(WHEEL311) $(WHEEL313) $(PYPI_WHEELS) blender_manifest.toml $(shell git ls-files '*.py' 2>/dev/null)
	mkdir -p dist
	rm -f $@ $(filter-out $(WHEEL311) $(WHEEL313) $(PYPI_WHEELS),$(wildcard wheels/*.whl))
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

clean-envs:
	rm -rf $(CLEAN_ENVS) $(WHEELHOUSE)
