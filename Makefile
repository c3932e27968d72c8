# Front door. `make` installs missing Debian packages, configures (Release) and builds build/matfit.
BUILD ?= build
PREFIX ?= /usr/local
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: all deps configure build test demo bench scaling bench-optimizers plots reproduce real-data export-roundtrip install-python clean

all: build

deps:
	scripts/install-deps.sh

configure: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DMATFIT_BUILD_TESTS=ON -DMATFIT_BUILD_BENCHMARKS=ON $(CMAKE_FLAGS)

build: configure
	cmake --build $(BUILD) -j$(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

# The Python module into Debian Python's site-packages under PREFIX (docs/python.md).
install-python: build
	cmake --install $(BUILD) --component python --prefix $(PREFIX)

demo: build
	$(BUILD)/matfit demo

bench: build
	$(BUILD)/bench/phong_benchmark --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
	$(BUILD)/bench/dipole_benchmark --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
	$(BUILD)/bench/plastic_benchmark --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
	$(BUILD)/bench/views_benchmark --benchmark_repetitions=3 --benchmark_report_aggregates_only=true

# The paper's Table 3, Figure 1 and Figure 2 (docs/reproduction.md), into reproduce-out/.
reproduce: build
	tools/reproduce.sh

# Figure 1 of a finished study: make plots STUDY=DIR
plots:
	/usr/bin/python3 tools/plot_study.py $(STUDY)

# Relighting validation on the real DiLiGenT photographs (docs/real-data.md), into relight-out/:
# on the folder's normal map, then on the sphere of the mask's silhouette (relight-out/sphere/); then
# a fit to each photograph in turn predicting the others (relight-out/each/, each-sphere/).
real-data: build
	MATFIT=$(BUILD)/matfit tools/relight.sh scenes/diligent-ball 052 relight-out
	MATFIT=$(BUILD)/matfit tools/relight.sh scenes/diligent-ball 052 relight-out/sphere 019,052,091 sphere
	MATFIT=$(BUILD)/matfit tools/relight_each.sh scenes/diligent-ball relight-out/each
	MATFIT=$(BUILD)/matfit tools/relight_each.sh scenes/diligent-ball relight-out/each-sphere sphere

# The export's round trip through Blender's Cycles (docs/export.md), into export-out/: needs
# blender (scripts/install-deps.sh --with-blender) and python3-matplotlib for the figure.
export-roundtrip: build
	tools/blender_roundtrip.sh $(BUILD)/matfit export-out 1024
	/usr/bin/python3 tools/plot_roundtrip.py export-out

# How a fit's cost grows with pixels, triangles, lights and views (docs/performance.md; about 1.5 min).
scaling: build
	/usr/bin/python3 tools/scaling.py $(BUILD)/matfit $(BUILD)/scaling $(ARGS)

# The optimisers head to head (docs/optimizers.md); the whole matrix takes hours on 2 cores:
# narrow it with ARGS, e.g. make bench-optimizers ARGS="--seeds 3 --cases marble-bunny".
bench-optimizers: build
	python3 tools/bench_optimizers.py $(ARGS)

clean:
	rm -rf $(BUILD)
