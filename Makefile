# softgrasp: two commands do everything on a fresh machine (see README.md).
#   make reproduce   build .venv if missing, then rebuild the paper's results, figures and notebooks
#   make test        build .venv if missing, then lint and run the package, notebook and browser tests
#   make studies     the studies beyond the paper (capture maps, error budget, sweep, sensitivity)
#   make test-quick  the quick package tests, for day-to-day work
#   make lab         JupyterLab on the repository root (links to figures/ resolve)

PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
# Single-threaded BLAS keeps runs deterministic and leaves the cores to the workers.
export OMP_NUM_THREADS ?= 1
export OPENBLAS_NUM_THREADS ?= 1
export MKL_NUM_THREADS ?= 1
# Experiments and benchmarks plot off screen; the notebooks select the inline backend themselves
# (`%matplotlib inline`), so that their figures are stored in them.
HEADLESS := MPLBACKEND=Agg
# Jupyter refuses to run as root without --allow-root (containers, CI).
ALLOW_ROOT := $(if $(filter 0,$(shell id -u)),--allow-root,)
CHROMIUM ?= /usr/bin/chromium
# Parallel trials and notebooks: every core this process may use (nproc honours CPU affinity,
# and OMP_NUM_THREADS, which is why that is unset for it).
WORKERS ?= $(shell env -u OMP_NUM_THREADS -u OMP_THREAD_LIMIT nproc 2>/dev/null || getconf _NPROCESSORS_ONLN 2>/dev/null || echo 1)

.PHONY: reproduce reproduce-results reproduce-notebooks-without-results studies test test-quick lint test-package test-notebooks test-browser browser-deps lab venv system-deps bench clean-venv

# The paper's results (finished trials of unchanged code are kept, so a killed run resumes) and
# the figures drawn from stored benchmark data; beside them, on the cores the experiments' serial
# parts leave idle, the notebooks that read no results; then those that do. Every notebook runs in
# full mode and is written back only when its outputs changed.
reproduce: $(STAMP)
	$(MAKE) --no-print-directory -j2 WORKERS=$(WORKERS) reproduce-results reproduce-notebooks-without-results
	$(VENV)/bin/softgrasp notebooks --with-results --workers $(WORKERS)

reproduce-results: $(STAMP)
	$(HEADLESS) $(VENV)/bin/softgrasp reproduce --experiment all --workers $(WORKERS)
	$(HEADLESS) $(PY) benchmarks/bench_grasp.py --plot-only

reproduce-notebooks-without-results: $(STAMP)
	$(VENV)/bin/softgrasp notebooks --without-results --workers 1

# Beyond the paper: the insertion capture maps, the error budget, the noise sweep and the
# sensitivity study of the soft hand and of the arm (which compares with the rows of make
# reproduce), and the dual-arm study in the air; then notebooks 07, 08 and 09, which draw them.
studies: $(STAMP)
	$(HEADLESS) $(VENV)/bin/softgrasp reproduce --experiment studies --workers $(WORKERS)
	$(VENV)/bin/softgrasp notebooks notebooks/07_complete_system.ipynb notebooks/08_results.ipynb notebooks/09_inair_assembly.ipynb --workers $(WORKERS)

test: lint test-package test-notebooks test-browser

# ruff (pinned in environment.txt, configured in pyproject.toml): lint, and the formatter's layout.
lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

test-package: $(STAMP)
	$(HEADLESS) $(PY) -m pytest

# The package tests not marked slow: a couple of minutes, for day-to-day work.
test-quick: $(STAMP)
	$(HEADLESS) $(PY) -m pytest -m "not slow" -q

test-notebooks: $(STAMP)
	SOFTGRASP_QUICK=1 $(PY) -m pytest --nbval-lax --nbval-sanitize-with notebooks/sanitize.cfg notebooks

# Every numbered notebook opened in JupyterLab in headless Chromium (Playwright drives Debian's
# Chromium; screenshots in build/browser/). Skips, saying how to install Chromium, without it.
test-browser: $(STAMP) browser-deps
	SOFTGRASP_QUICK=1 $(PY) -m pytest --browser -rs tests/browser

# Debian's Chromium for the browser test: installed when root, else the test skips and says how.
browser-deps:
	@if [ ! -x "$(CHROMIUM)" ]; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "Installing Chromium (for the browser test)"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; \
	  else \
	    echo "The browser test needs Chromium; it skips without it. Install it with:"; \
	    echo "    sudo apt-get install -y chromium"; \
	  fi; \
	fi

# JupyterLab served from the repository root, so that the notebooks' links to figures/ resolve.
# The notebooks are trusted first: JupyterLab renders their saved widgets only in trusted notebooks.
lab: $(STAMP)
	$(VENV)/bin/jupyter trust notebooks/0*.ipynb
	$(VENV)/bin/jupyter lab $(ALLOW_ROOT) --ServerApp.root_dir=$(CURDIR) --LabApp.default_url=/lab/tree/notebooks

bench: $(STAMP)
	for b in benchmarks/bench_*.py; do $(HEADLESS) $(PY) $$b || exit 1; done

venv: $(STAMP)

# Open3D's Linux wheels link against libusb-1.0 (a system library, Debian package libusb-1.0-0).
system-deps:
	@if [ "$$(uname -s)" = Linux ] && ! (ldconfig -p 2>/dev/null | grep -q 'libusb-1.0.so.0'); then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "Installing libusb-1.0 (needed by Open3D)"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libusb-1.0-0; \
	  else \
	    echo "Open3D needs the system library libusb-1.0. Install it, then rerun make:"; \
	    echo "    sudo apt-get install -y libusb-1.0-0"; \
	    exit 1; \
	  fi; \
	fi

$(STAMP): environment.txt pyproject.toml | system-deps
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r environment.txt
	$(PY) -m pip install --quiet --no-deps -e .
	$(PY) -c "import open3d, pybullet, cv2, sklearn, softgrasp"
	touch $(STAMP)

clean-venv:
	rm -rf $(VENV)
