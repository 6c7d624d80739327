# lumos: `make test` installs nothing beyond the Rust toolchain (rustup's cargo) and runs every test.
.PHONY: test build gallery bench lint

build:
	cargo build --release

test:
	cargo test --workspace --locked

lint:
	cargo clippy --workspace --all-targets -- -D warnings

# Renders every built-in scene to docs/gallery/<name>.png.
gallery: build
	mkdir -p docs/gallery
	for s in $$(./target/release/lumos scenes); do \
	  flags=""; \
	  ./target/release/lumos render $$s $$flags -o docs/gallery/$$s.png --quiet || exit 1; \
	done

bench:
	python3 bench/run.py
