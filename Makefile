# airspring-id: every target creates the virtual environment it needs.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp

.PHONY: install browser test lint typecheck unit image-test bench figures serve clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	$(BIN)/python -c 'import fitting.kernels as k; k.compile_all()'  # fills the numba cache
	touch $(STAMP)

install: $(STAMP)

# Debian's Chromium for the browser tests of the web page (as root; skipped otherwise).
browser:
	bash scripts/install_chromium.sh

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

typecheck: $(STAMP)
	$(BIN)/mypy

unit: $(STAMP) browser
	$(BIN)/pytest

test: lint typecheck unit

# Builds the Dockerfile with buildah (no Docker engine needed) and runs the image;
# as root, since it may apt-get buildah and debootstrap (scripts/image_test.py).
image-test: $(STAMP)
	$(BIN)/python scripts/image_test.py

bench: $(STAMP)
	$(BIN)/python bench/bench_model.py
	$(BIN)/python bench/bench_fitting.py
	$(BIN)/python bench/bench_fitting.py --speed 50
	$(BIN)/python bench/bench_fitting.py --points
	$(BIN)/python bench/bench_dense.py
	$(BIN)/python bench/bench_load_cases.py
	$(BIN)/python bench/bench_load_band.py
	$(BIN)/python bench/bench_spectral.py
	$(BIN)/python bench/bench_diagnosis.py
	$(BIN)/python bench/bench_service.py
	$(BIN)/python bench/bench_cli.py
	$(BIN)/python bench/bench_store.py
	$(BIN)/python bench/bench_web.py

figures: $(STAMP) browser
	$(BIN)/python scripts/make_figures.py docs/figures
	$(BIN)/python scripts/page_screenshots.py docs/figures

serve: $(STAMP)
	$(BIN)/airspring serve --host 127.0.0.1 --port 8000

clean:
	rm -rf $(VENV) .mypy_cache .pytest_cache .ruff_cache .hypothesis build *.egg-info
