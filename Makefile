# bumpbake: `make bake` bakes the bundled example, `make test` runs the whole test suite.
# Both install the Debian 12 packages they need first (apt-get as root, else through sudo).

CARGO ?= cargo
# Runtime: the Vulkan loader, lavapipe (Mesa's CPU Vulkan) and the Khronos validation layer.
# Build: shaderc/glslang/SPIRV-Tools static libraries and a C++ toolchain for libstdc++.
# Tests: OpenImageIO's oiiotool as an independent EXR/PNG reader.
PACKAGES := libvulkan1 mesa-vulkan-drivers vulkan-validationlayers \
            libshaderc-dev glslang-dev spirv-tools g++ zlib1g-dev openimageio-tools python3-pil python3-numpy libnvtt-bin \
            python3-venv

# The Python module's build and tests: Debian's Python 3 (the one Blender uses, with the numpy
# and Pillow above) in a virtual environment under target/, with maturin, pytest and the
# official OpenEXR bindings from PyPI.
PYTHON := /usr/bin/python3
VENV := target/venv
PY_TOOLS := maturin==1.16.0 pytest==9.2.0 OpenEXR==3.5.3
WHEEL_DIR := target/wheels

SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

# Ray queries (`bumpbake transfer`): lavapipe has VK_KHR_acceleration_structure and
# VK_KHR_ray_query from Mesa 24.1. Debian 12's own Mesa is 22.3, so there `make deps` takes
# mesa-vulkan-drivers from bookworm-backports (25.0.7), adding that source if it is missing.
MESA_MIN := 24.1

.PHONY: deps venv wheel blender-deps test-python bench-python lint bake test test-farm report stress bench bench-peers bench-batch bench-mesh bench-layers bench-decode bench-height bench-ao bench-codecs bench-transfer docs example pictures clean

deps:
	@missing=$$(for p in $(PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q 'install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing:" $$missing; \
	  $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends $$missing; \
	fi
	@. /etc/os-release 2>/dev/null; have=$$(dpkg-query -W -f='$${Version}' mesa-vulkan-drivers 2>/dev/null); \
	if [ "$$VERSION_CODENAME" = bookworm ] && ! dpkg --compare-versions "$$have" ge $(MESA_MIN); then \
	  echo "installing mesa-vulkan-drivers from bookworm-backports (lavapipe with ray queries, for bumpbake transfer)"; \
	  grep -rqs bookworm-backports /etc/apt/sources.list /etc/apt/sources.list.d/ || \
	    printf 'Types: deb\nURIs: http://deb.debian.org/debian\nSuites: bookworm-backports\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' \
	    | $(SUDO) tee /etc/apt/sources.list.d/bumpbake-bookworm-backports.sources >/dev/null; \
	  $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends -t bookworm-backports mesa-vulkan-drivers; \
	fi
	@command -v $(CARGO) >/dev/null || { echo "cargo not found: install a Rust toolchain (1.85 or newer, e.g. with rustup)"; exit 1; }

$(VENV)/.tools: Makefile
	$(PYTHON) -m venv --system-site-packages $(VENV)
	$(VENV)/bin/pip install --quiet --disable-pip-version-check $(PY_TOOLS)
	touch $@

venv: deps $(VENV)/.tools

# The Python wheel (one abi3 wheel for CPython 3.9+) into target/wheels/, installed into the
# virtual environment; `pip install target/wheels/bumpbake-*.whl` installs it anywhere else.
wheel: venv
	rm -f $(WHEEL_DIR)/bumpbake-*.whl
	$(VENV)/bin/maturin build --release --locked --quiet -m python/Cargo.toml -o $(WHEEL_DIR)
	$(VENV)/bin/pip install --quiet --disable-pip-version-check --force-reinstall --no-deps $(WHEEL_DIR)/bumpbake-*.whl

# Debian's Blender (3.4, on the system Python), the Python tests' real client: installing it
# took 10 s here, so its test stays in `make test`.
blender-deps:
	@dpkg-query -W -f='$${Status}\n' blender 2>/dev/null | grep -q 'install ok installed' || { \
	  echo "installing: blender"; \
	  $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends blender; }

# The Python tests (python/tests: arrays, files, scenes, errors, threads, the pages' examples
# and the Blender add-on), against the CLI of `cargo build`.
test-python: wheel blender-deps
	$(CARGO) build --locked
	cd python/tests && BUMPBAKE_CLI=$(CURDIR)/target/debug/bumpbake ../../$(VENV)/bin/python -m pytest -q

# Bakes examples/height.png into out/height_n.exr, out/height_n.png and a lit preview, and into
# DDS/KTX2 textures with their mip chains and the roughness chain, then for
# the example cube mesh (examples/cube.obj) with a preview of the lit mesh, and with the weave
# detail (examples/weave.png, tiled 4×, masked by examples/weave_mask.png) layered over it.
bake: deps
	$(CARGO) build --release --locked
	mkdir -p out
	./target/release/bumpbake bake examples/height.png -o out/height_n.exr -o out/height_n.png \
	  --preview out/height_preview.png --strength 16 --timings
	./target/release/bumpbake bake examples/height.png -o out/height_n.dds -o out/height_n.ktx2 \
	  --roughness out/height_r.dds --strength 16
	./target/release/bumpbake bake examples/height.png --strength 16 --ao out/height_ao.png \
	  --curvature out/height_curvature.png --base-roughness 0.5 --pack out/height_orm.png=gltf --bits 8
	./target/release/bumpbake bake examples/height.png --mesh examples/cube.obj -o out/cube_n.png \
	  --preview out/cube_preview.png --strength 8 --timings
	./target/release/bumpbake bake examples/height.png --strength 16 \
	  --layer examples/weave.png,strength=6,uv_scale=4,mask=examples/weave_mask.png \
	  -o out/layered_n.png --preview out/layered_preview.png
	./target/release/bumpbake height out/height_n.png --strength 16 -o out/height_back.png \
	  --residual out/height_residual.exr --timings
	./target/release/bumpbake transfer examples/sphere.obj examples/sphere_high.ply -o out/sphere_transfer_n.png \
	  --size 1024x512 --samples 4 --misses out/sphere_transfer_misses.png \
	  --preview out/sphere_transfer_preview.png --view-from=-0.9,-0.5,0.4 --timings
	@echo "wrote out/height_n.exr, out/height_n.png, out/height_preview.png, out/height_n.dds, out/height_n.ktx2 and out/height_r.dds (BC5/BC4 with their mip chains), out/height_ao.png, out/height_curvature.png and out/height_orm.png (AO, curvature, the packed glTF ORM), out/cube_n.png and out/cube_preview.png, out/layered_n.png and out/layered_preview.png (the weave layered over the map), out/height_back.png with out/height_residual.exr (the height integrated back from out/height_n.png), and out/sphere_transfer_n.png with its misses and preview (examples/sphere_high.ply baked into examples/sphere.obj by ray queries)"

# The habits CI checks: rustfmt (rustfmt.toml), clippy with every warning an error (every
# target, then the library alone with the default features, as a user's build compiles it
# without the tests' internals, and without them), the library's docs without a broken link,
# and that the library alone needs none of the command line's crates.
lint: deps
	$(CARGO) fmt --all --check
	$(CARGO) clippy --locked --all-targets -- -D warnings
	$(CARGO) clippy --locked --lib -- -D warnings
	$(CARGO) clippy --locked --lib --no-default-features -- -D warnings
	$(CARGO) clippy --locked -p bumpbake-python -- -D warnings
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --locked --no-deps --lib
	@# The public API stays small: rustdoc's all-items page lists at most 100 items.
	@n=$$(grep -o 'href="[^"#]*\.html"' target/doc/bumpbake/all.html | grep -v -e static.files -e index.html | sort -u | wc -l); \
	  echo "lint: the library's public API has $$n items (at most 100)"; [ $$n -le 100 ]
	@# The library without the binary's feature links none of the command line's crates.
	@! $(CARGO) tree --locked -e normal --no-default-features | grep -E ' (clap|indicatif|plotters|signal-hook) v' \
	  || { echo "lint: the library pulls in a command-line crate without the cli feature"; exit 1; }

# The whole suite: the Rust tests on lavapipe, the Python module's, then the farm test on a
# one-node Slurm cluster.
test: deps
	$(CARGO) test --locked
	$(MAKE) test-python
	bash tests/farm/run.sh

# The farm test alone (installs slurm-wlm and munge if missing; needs root).
test-farm: deps
	bash tests/farm/run.sh

# Regenerates docs/report/ (table on stdout, CSV, JSON, the README's chart).
report: deps
	$(CARGO) build --release --locked
	./target/release/bumpbake report --out docs/report

# The numerical stability suite as a table; exits 1 if any check fails.
stress: deps
	$(CARGO) build --release --locked
	./target/release/bumpbake report --stress --out docs/report

# The benchmark: per-stage times by size, roofline, compression levels, start-up, and other
# bakers on the same input; writes bench/results.json and bench/results.md. BENCH_ARGS passes
# more options, e.g. BENCH_ARGS="--sizes 1024,4096,8192,16384,32768".
bench: deps bench-peers
	$(CARGO) build --release --locked
	./target/release/bumpbake bench --out bench $(BENCH_ARGS)

# The other bakers the benchmark compares against: Debian's nvcompress (libnvtt-bin) and GEGL,
# and normal-heights from crates.io into bench/tools. A failed install only skips that peer.
PEER_PACKAGES := libnvtt-bin gegl
bench-peers:
	@missing=$$(for p in $(PEER_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q 'install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing:" $$missing; \
	  $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends $$missing \
	    || echo "bench: could not install $$missing; those peers are skipped"; \
	fi
	@test -x bench/tools/bin/normal-heights || $(CARGO) install --quiet --locked normal-heights --root bench/tools \
	  || echo "bench: could not install normal-heights; it is skipped"

# Batch benchmark: 200 maps of 512² through one `bumpbake batch` against a `bumpbake bake` loop.
bench-batch: deps
	bash bench/batch.sh

# Mesh bakes by stage and triangle count (bench/mesh.json and bench/mesh.md).
bench-mesh: deps
	$(CARGO) build --release --locked
	./target/release/bumpbake bench --mesh --sizes 4096 --out bench $(BENCH_ARGS)

# What each added layer costs (bench/layers.json and bench/layers.md).
bench-layers: deps
	$(CARGO) build --release --locked
	./target/release/bumpbake bench --layers --sizes 2048 --repeats 7 --out bench $(BENCH_ARGS)

# Decode-bound bakes against Pillow decoding the same file (bench/decode.json and decode.md).
bench-height: deps
	$(CARGO) build --release --locked
	./target/release/bumpbake bench --height --sizes 1024,4096,8192 --out bench $(BENCH_ARGS)

bench-decode: deps
	$(CARGO) build --release --locked
	./target/release/bumpbake bench --decode --sizes 4096,8192 --repeats 5 --out bench $(BENCH_ARGS)

# OpenEXR writes and reads against the OpenEXR library (the Python module's OpenEXR bindings in
# target/venv), then the PNG codec table (bench/codecs.json and codecs.md).
bench-codecs: venv
	$(CARGO) build --release --locked
	./target/release/bumpbake bench --codecs --sizes 4096 --out bench $(BENCH_ARGS)

# High poly to low poly against Blender 3.4's Cycles bake of the same pair (bench/transfer.json,
# transfer.md): installs Blender first (make blender-deps).
bench-transfer: deps blender-deps
	$(CARGO) build --release --locked
	./target/release/bumpbake bench --transfer --sizes 2048 --samples 4 --repeats 3 --out bench $(BENCH_ARGS)

# AO per radius and slice count, and curvature, against the plain bake (bench/ao.json, ao.md).
bench-ao: deps
	$(CARGO) build --release --locked
	./target/release/bumpbake bench --ao --sizes 512 --repeats 3 --out bench $(BENCH_ARGS)

# The Python module against the CLI and the library (bench/python.json and bench/python.md).
bench-python: wheel
	$(CARGO) build --release --locked --bins --examples
	$(VENV)/bin/python bench/python.py

# Writes the generated blocks of README.md and docs/ from the files the benchmark and the report
# wrote (bench/*.md, docs/report/*.md, their JSON); tests/docs.rs fails when they are stale.
docs:
	python3 docs/tables.py

# Regenerates the bundled example height map and the layer example (weave and mask).
example:
	$(CARGO) run --example make_example
	$(CARGO) run --example make_layers
	$(CARGO) run --example make_meshes

# Redraws the README's mip-chain pictures (docs/mips_*.png) from make bake's textures.
pictures: bake
	$(CARGO) run --release --locked --example make_mip_pictures -- out/height_n.dds out/height_r.dds docs
	cp out/layered_preview.png docs/layers_preview.png

# Redraws docs/transfer.md's scanned pair (docs/transfer_scan.png, transfer_scan_maps.png): Blender
# makes the pair (bench/make_scan.py), bumpbake bakes its maps, Blender renders both meshes.
pictures-scan: deps blender-deps venv
	$(CARGO) build --release --locked
	mkdir -p out/scan
	blender -b --factory-startup -noaudio --python-exit-code 1 -P bench/make_scan.py -- \
	  out/scan/low.obj out/scan/high.glb 2048 out/scan/cycles.exr 1024 0.02 out/scan/scan.blend
	./target/release/bumpbake transfer out/scan/low.obj out/scan/high.glb -o out/scan/n.png --size 1024 --samples 4 \
	  --ray-front 0.0748 --ray-back 0.0748 --bits 8 --albedo out/scan/albedo.png --color out/scan/color.png \
	  --material-id out/scan/mid.png --uv-islands out/scan/islands.png
	blender -b out/scan/scan.blend --python-exit-code 1 -P docs/scan_pictures.py -- \
	  $(CURDIR)/out/scan/albedo.png $(CURDIR)/out/scan/n.png $(CURDIR)/docs/transfer_scan.png
	$(VENV)/bin/python docs/scan_pictures.py --sheet out/scan docs/transfer_scan_maps.png

clean:
	$(CARGO) clean
	rm -rf out
