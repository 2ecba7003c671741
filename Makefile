# The two commands a newcomer runs (README): `make demo` and `make test`.
# Each installs what it needs (scripts/install-deps), configures, builds, then runs.

BUILD     ?= build
TYPE      ?= RelWithDebInfo
JOBS      ?= $(shell nproc 2>/dev/null || echo 2)
DEMO_OUT  ?= demo-out
WERROR    ?= OFF
CMAKE_ARGS ?=

.PHONY: all deps configure build demo test sanitize fuzz lint bench clean python-install

all: build

deps:
	@scripts/install-deps

configure: deps
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=$(TYPE) -DKEYPOSE_WERROR=$(WERROR) $(CMAKE_ARGS) >/dev/null

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

demo: configure
	@cmake --build $(BUILD) -j $(JOBS) --target keypose_cli
	@$(BUILD)/keypose demo --out $(DEMO_OUT)

# The Python module into the active virtual environment, else the user site (docs/python.md).
# Offline: Debian's NumPy, so make the venv with `python3 -m venv --system-site-packages ENV`.
python-install: configure
	@JOBS=$(JOBS) scripts/install-python --build $(BUILD)

# ctest lists skipped tests without their reason: the scripts' "SKIPPED: <why>" lines follow.
test: build
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS)
	@grep -h '^SKIPPED:' $(BUILD)/Testing/Temporary/LastTest.log 2>/dev/null | sort -u || true

# The whole test suite under address + undefined-behaviour sanitizers.
sanitize:
	@LSAN_OPTIONS=suppressions=$(CURDIR)/tests/sanitizer/lsan.supp $(MAKE) --no-print-directory test BUILD=build-sanitize TYPE=Debug CMAKE_ARGS=-DKEYPOSE_SANITIZE=ON

# libFuzzer targets of every reader, 120 s each (docs/fuzzing.md); FUZZ_ARGS="--smoke" or
# FUZZ_ARGS="--time 600 c3d". Builds in build-fuzz with clang.
FUZZ_ARGS ?=
fuzz: deps
	@JOBS=$(JOBS) scripts/fuzz $(FUZZ_ARGS)

# clang-tidy over the library, the tool and the Python bindings; bugprone findings fail (STYLE.md).
# The other checks of .clang-tidy (readability, modernize, performance) are for editors:
# `clang-tidy -p build FILE`.
lint: configure
	@run-clang-tidy -p $(BUILD) -j $(JOBS) -quiet \
	  -checks='-*,bugprone-*,-bugprone-easily-swappable-parameters' \
	  '$(CURDIR)/(src|tools|python)/' > $(BUILD)/clang-tidy.log 2>&1 \
	  || { grep -E 'error:|warning:' $(BUILD)/clang-tidy.log; echo "lint: bugprone findings (full log: $(BUILD)/clang-tidy.log)"; exit 1; }
	@echo "lint: no bugprone findings"

# Google Benchmark programs and the side-by-side scripts (they print their ratios); report_load:
# time to open the report of a 10-minute, 120 Hz, 60-marker capture, and its player's frame rate.
# bench/e2e: every target of docs/performance.md beside its peer in one run (its table).
bench:
	@$(MAKE) --no-print-directory build BUILD=build-bench TYPE=Release CMAKE_ARGS="-DKEYPOSE_BUILD_BENCH=ON -DKEYPOSE_BUILD_TESTS=OFF"
	@build-bench/bench/stage_bench --benchmark_repetitions=3 --benchmark_report_aggregates_only
	@build-bench/bench/beat_bench --benchmark_repetitions=3 --benchmark_report_aggregates_only
	@build-bench/bench/motion_stage
	@bench/beats_vs_aubio --keypose build-bench/keypose
	@bench/report_load --keypose build-bench/keypose --generator build-bench/bench/report_load_data \
	  --work build-bench/report-load
	@bench/compare_vs_analyze --build build-bench
	@bench/e2e --build build-bench

clean:
	rm -rf $(BUILD) build-sanitize build-bench build-fuzz
