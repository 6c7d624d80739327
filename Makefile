# lumos: `make test` runs every test: the Rust workspace with cargo, then the Python package,
# built with maturin into a virtual environment (.venv) with pip. It needs cargo and python3.
.PHONY: test test-python test-browser build gallery bench lint

PYTHON ?= python3
VENV ?= .venv

build:
	cargo build --release

# The GPU back end's tests run on Mesa's lavapipe where there is no GPU
# (scripts/install-lavapipe.sh installs it when no Vulkan driver is there).
test:
	scripts/install-lavapipe.sh
	cargo test --workspace --locked
	$(MAKE) test-python
	$(MAKE) test-browser

# `pip install .` builds the extension (crates/lumos-py) with maturin; the tests compare renders
# with the CLI that `cargo test` built (target/debug/lumos; LUMOS_CLI=path to use another).
test-python: $(VENV)/bin/python
	$(VENV)/bin/python -m pip install --quiet --disable-pip-version-check ".[denoise,cluster]" pytest
	$(VENV)/bin/python -m pytest tests/python -q

# The studio (`lumos serve`) in headless Chromium: Debian's package (scripts/install-chromium.sh
# installs it when missing), driven by Playwright for Python pointed at it (no browser download).
# The CLI `cargo test` builds (optimised: the test profile) serves the studio and renders the
# references.
test-browser: $(VENV)/bin/python
	scripts/install-chromium.sh
	$(VENV)/bin/python -m pip install --quiet --disable-pip-version-check pytest numpy playwright html5lib
	cargo test --workspace --locked --no-run
	LUMOS_CLI=target/debug/lumos $(VENV)/bin/python -m pytest tests/browser -q

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)

lint:
	cargo clippy --workspace --all-targets -- -D warnings

# Renders every built-in scene to docs/gallery/<name>.png.
gallery: build
	mkdir -p docs/gallery/exposure-bracket
	for s in $$(./target/release/lumos scenes); do \
	  flags=""; \
	  ./target/release/lumos render $$s $$flags -o docs/gallery/$$s.png --quiet || exit 1; \
	done
	./target/release/lumos render scenes/textures/textured.json -o docs/gallery/textured.png --quiet
	./target/release/lumos render cornell-box --spectral --spp 1024 -o docs/gallery/cornell-box-spectral.png --quiet
	for e in -2 0 2; do for t in clamp reinhard aces agx pbr-neutral; do \
	  ./target/release/lumos render exposure-bracket --exposure $$e --tonemap $$t -o docs/gallery/exposure-bracket/$${t}_ev$$e.png --quiet || exit 1; \
	done; done
	./target/release/lumos render white-balance --white-balance none -o docs/gallery/white-balance-none.png --quiet
	./target/release/lumos plot builtin:wallpack -o docs/gallery/polar-wallpack.png --quiet
	./target/release/lumos plot tests/data/photometric/ledvance-fl-max-lum-900w-asym.ldt -o docs/gallery/polar-floodlight-asymmetric.png --quiet

bench:
	python3 bench/run.py
