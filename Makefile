# softgrasp: two commands do everything on a fresh machine.
#   make reproduce   build .venv if missing, then rebuild every result and figure
#   make test        build .venv if missing, then run the package tests, the notebook tests and the
#                    browser test (JupyterLab in headless Chromium)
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

.PHONY: reproduce test lint test-package test-notebooks test-browser browser-deps lab venv system-deps bench clean-venv

# Experiments first (resumable: finished trials in data/results/ are kept), then the figures drawn
# from stored benchmark data, then every notebook in full mode (they read data/results/).
# The noise sweep (beyond the paper, 400 trials) and the soft hand's sensitivity study (720) are not
# part of `all`: each runs as its own command after it.
# A notebook cell that runs over 15 minutes (in full mode the longest takes a few) stops its
# notebook instead of hanging the run, and that notebook runs once more; a second failure fails
# the run with the cell named. Twice (0.8.0 and 0.9.0), notebook 02, run beside another, sat with
# an idle kernel waiting for a reply that never came; alone, and in a parallel rerun, it took
# half a minute. The cause is not known.
NB_EXECUTE := env SOFTGRASP_QUICK=0 $(VENV)/bin/jupyter nbconvert --to notebook --execute \
  --inplace --ExecutePreprocessor.timeout=900
reproduce: $(STAMP)
	$(HEADLESS) $(VENV)/bin/softgrasp reproduce --experiment all --workers 2
	$(HEADLESS) $(VENV)/bin/softgrasp reproduce --experiment sweep --workers 2
	$(HEADLESS) $(VENV)/bin/softgrasp reproduce --experiment sensitivity --workers 2
	$(HEADLESS) $(PY) benchmarks/bench_grasp.py --plot-only
	ls notebooks/0*.ipynb | xargs -P 2 -I{} sh -c \
	  '$(NB_EXECUTE) {} || { echo "{} failed: running it once more"; $(NB_EXECUTE) {}; }'

test: lint test-package test-notebooks test-browser

# ruff (pinned in environment.txt, configured in pyproject.toml): lint, and the formatter's layout.
lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

test-package: $(STAMP)
	$(HEADLESS) $(PY) -m pytest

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
