# chromasweep: the two commands a newcomer needs are `make run` and `make test`.
#
#   make deps        install the Debian packages the build and tests need (only those missing)
#   make build       Release build into build/ (build/chromasweep)
#   make run         deps + build + the default example; prints where its results are
#   make test        deps + build + every test (ctest), with its summary
#   make bench       benchmarks, with the tables of docs/benchmarks.md
#   make bench-sweep the study's 4752 renders, their detectability and discriminability through the pipeline; the whole sweep's time, bytes and reruns (~60 min)
#   make bench-linearity  the same jobs (lightings 0-65) run four ways: where a sweep twice as long spends its extra (~30 min)
#   make asan        ASan + UBSan build in build-asan/, running the tests
#   make fuzz        the libFuzzer targets (manifests and plans; artifact decoders), FUZZ_SECONDS each (600), side by side
#   make deps-optional  scikit-image, scikit-learn, POV-Ray, Chromium and Slurm for the optional checks
#   make regen-ranges   recompute stages/colour/cube_ranges.inc over the whole 8-bit cube

SHELL := /bin/bash
BUILD ?= build
JOBS ?= $(shell nproc)
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

# Everything the build and the tests use, from Debian bookworm. OpenCV comes as
# its three modules, not the 200-package libopencv-dev (see cmake/FindOpenCVComponents.cmake).
DEPS := cmake make g++ pkg-config python3 \
	libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev \
	libembree-dev libtbb-dev nlohmann-json3-dev libcli11-dev libxxhash-dev libsqlite3-dev \
	libgtest-dev libgmock-dev libbenchmark-dev libpng-dev libzstd-dev
OPTIONAL_DEPS := python3-numpy python3-pil python3-skimage python3-sklearn python3-scipy python3-statsmodels povray chromium slurmctld slurmd slurm-client

define install_missing
	@missing=$$(for p in $(1); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q 'install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
		echo "Installing missing Debian packages:" $$missing; \
		$(SUDO) apt-get update -q && \
		DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q --no-install-recommends $$missing; \
	else \
		echo "All needed Debian packages are installed."; \
	fi
endef

.PHONY: deps deps-optional build run test bench bench-sweep bench-linearity asan fuzz regen-ranges clean

deps:
	$(call install_missing,$(DEPS))

deps-optional:
	$(call install_missing,$(OPTIONAL_DEPS))
	@# colorjs.io, culori and color-space, the colour-space references from npm (scripts/check_colorjs.py), pinned.
	@if command -v npm > /dev/null; then \
		mkdir -p $(BUILD)/npm && timeout 300 npm install --prefix $(BUILD)/npm --no-audit --no-fund --no-save colorjs.io@0.7.1 culori@4.0.2 color-space@3.1.0 > $(BUILD)/npm/install.log 2>&1 \
		&& echo "colorjs.io 0.7.1, culori 4.0.2 and color-space 3.1.0 in $(BUILD)/npm (the colour-space cross-check)" \
		|| echo "npm could not install colorjs.io, culori and color-space ($(BUILD)/npm/install.log): their cross-check will be skipped"; \
	else echo "no npm: the colorjs.io, culori and color-space cross-check will be skipped"; fi

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

build: $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j$(JOBS)

run: deps build
	@bash scripts/run_default.sh $(BUILD)

test: deps build
	cd $(BUILD) && ctest -j$(JOBS) --output-on-failure

bench: deps build
	@mkdir -p $(BUILD)/bench-results
	/usr/bin/python3 scripts/bench_colour_report.py $(BUILD) --json $(BUILD)/bench-results/colour_convert.json
	/usr/bin/python3 scripts/bench_pipeline_report.py $(BUILD)
	/usr/bin/python3 scripts/bench_render_report.py $(BUILD)
	/usr/bin/python3 scripts/bench_detectability_report.py $(BUILD)
	/usr/bin/python3 scripts/bench_silhouette_report.py $(BUILD)
	/usr/bin/python3 scripts/bench_cluster_report.py $(BUILD)
	/usr/bin/python3 scripts/bench_search_report.py $(BUILD)
	/usr/bin/python3 scripts/bench_rankings_report.py $(BUILD)
	/usr/bin/python3 scripts/bench_recommend_report.py $(BUILD)
	/usr/bin/python3 scripts/bench_learned_report.py $(BUILD)

# The study's 4752 renders through the pipeline, then their detectability, then their
# discriminability (about 25 minutes, a few GB
# in a temporary database under build/).
# REFERENCE=path/to/an/earlier/chromasweep adds its figures to the whole-sweep table, in the same command.
bench-sweep: deps build
	/usr/bin/python3 scripts/bench_render_report.py $(BUILD) --sweep
	/usr/bin/python3 scripts/bench_sweep_report.py $(BUILD) --work $(BUILD)/bench-sweep $(if $(REFERENCE),--reference $(REFERENCE))

bench-linearity: deps build
	/usr/bin/python3 scripts/bench_linearity.py $(BUILD) --work $(BUILD)/bench-linearity

asan: deps
	cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCHROMASWEEP_SANITIZE=ON -DCHROMASWEEP_BENCH=OFF
	cmake --build build-asan -j$(JOBS)
	cd build-asan && ASAN_OPTIONS=detect_leaks=1 LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp UBSAN_OPTIONS=print_stacktrace=1 ctest -j$(JOBS) --output-on-failure

FUZZ_SECONDS ?= 600
fuzz: deps
	$(call install_missing,clang-14 libclang-rt-14-dev)
	cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCHROMASWEEP_FUZZ=ON -DCHROMASWEEP_BENCH=OFF
	cmake --build build-fuzz -j$(JOBS) --target fuzz_manifest fuzz_artifacts
	bash scripts/fuzz.sh build-fuzz $(FUZZ_SECONDS)

regen-ranges: build
	cmake --build $(BUILD) --target regen-ranges

clean:
	rm -rf $(BUILD) build-asan build-fuzz
