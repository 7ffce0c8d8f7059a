# volvis: the two quickstart commands are `make demo` and `make test`.
#
# Both create a virtual environment in .venv (unless one is already active),
# install volvis into it with its test extras, and then do their job.

PYTHON ?= python3
ifdef VIRTUAL_ENV
ENV_DIR := $(VIRTUAL_ENV)
else
ENV_DIR := .venv
endif
PY := $(ENV_DIR)/bin/python
STAMP := $(ENV_DIR)/.volvis-installed
export MPLBACKEND := Agg
export PYVISTA_OFF_SCREEN := true

.PHONY: install demo test browser-test lessons release bench emulate-hub clean clean-cache

install: $(STAMP)

$(PY):
	$(PYTHON) -m venv $(ENV_DIR)

$(STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[test]"
	@# compile the kernels once (numba caches them on disk), two topics at a time
	$(PY) -m volvis_ref.warmup --jobs 2
	@touch $@

## demo: run every lesson headless into build/lessons/*.html and grade the example submissions
demo: $(STAMP)
	$(PY) tools/demo.py

## test: everything .ci/run runs (ruff, unit tests, attack catalogue, lessons through nbval, doctests)
test: $(STAMP)
	$(ENV_DIR)/bin/ruff check --no-cache .
	$(PY) -m pytest -n 2 --dist loadfile tests lessons --nbval-lax
	$(PY) -m pytest -q -p no:cacheprovider --doctest-modules volvis_ref

## browser-test: two lessons in JupyterLab in headless Chromium (Debian's chromium package):
## run all cells, drag a slider, the picture changes, no console errors; screenshots in BROWSER_SHOTS
## (`make browser-test BROWSER_SHOTS=docs` refreshes the committed docs/browser-*.png)
BROWSER_SHOTS ?= build/browser
browser-test: $(STAMP)
	$(PY) -m pip install --quiet -e ".[test,browser]"
	$(PY) tools/browser_test.py --screenshots $(BROWSER_SHOTS)

## release: record the outputs nbval compares, then regenerate lessons/student/ from lessons/source/
release: $(STAMP)
	$(PY) tools/record_outputs.py lessons/source/*.ipynb
	$(ENV_DIR)/bin/volvis-release lessons/source/*.ipynb --out lessons/student/

## bench: the benchmark tables (ours vs the anchors), written to benchmarks/RESULTS.md
bench: $(STAMP)
	@# Open3D (an anchor only) needs libusb; install it where we are root on Debian
	@if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null && ! ldconfig -p | grep -q libusb-1.0; then \
		apt-get update -qq && apt-get install -y -qq libusb-1.0-0 >/dev/null; fi
	$(PY) -m pip install --quiet -e ".[test,bench]"
	$(PY) -m benchmarks --write

## emulate-hub: as root, build the course image without Docker (install, warm-up, read-only) and
## check, as an unprivileged student, that the lessons run and no kernel compiles (several minutes)
emulate-hub:
	$(PYTHON) tools/emulate_hub.py

clean:
	rm -rf build .pytest_cache

## clean-cache: drop the compiled kernels kept next to the sources (numba does not notice an edited
## inline helper such as volvis_ref/_stencil.py; the next call, or the warm-up, recompiles)
clean-cache:
	find volvis_ref -name '*.nbi' -delete -o -name '*.nbc' -delete
