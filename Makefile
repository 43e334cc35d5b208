# The two quick-start commands (README): `make demo` and `make test`. Both install any missing
# Debian packages first, then configure and build with the CMake presets (Release).
BUILD := build/release
PORESIFT := $(BUILD)/apps/poresift/poresift
DEMO_OUT ?= demo

.PHONY: deps build demo test bench install clean

deps:
	@scripts/install-deps.sh

build: deps
	cmake --preset release
	cmake --build --preset release

# The main job on its built-in default: the paper's closed-form numbers beside ours, then the
# whole paper at reduced size (poresift reproduce --quick): figures and report in $(DEMO_OUT)/.
demo: build
	$(PORESIFT) threshold
	$(PORESIFT) reproduce --quick --out $(DEMO_OUT)

test: build
	ctest --preset release

# Each benchmark prints one line of JSON (bench/README.md). The 1M-sphere throat case and the
# LIGGGHTS comparison are run by hand: $(BUILD)/bench/bench_throats, bench/run_liggghts_settle.sh.
bench: build
	$(BUILD)/bench/bench_triad
	$(BUILD)/bench/bench_throats --quick
	$(BUILD)/bench/bench_dem_settle

# The CLI, library, headers, CMake package and the Python package (into Debian's python3: PREFIX/lib/python3.X/dist-packages).
install: build
	cmake --install $(BUILD)

clean:
	rm -rf build
