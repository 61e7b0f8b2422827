# tools/bench/bench.mk - `make bench`: Axcam vs OpenCV fisheye timings.
#
# Included at the end of the top-level Makefile (uses its STATIC_LIB, CC, CXX,
# OPT, CSTD, SAN/SANFLAGS). Builds build/bench/axcam_bench from
# tools/bench/bench.cpp (C++17, OpenCV via pkg-config opencv4) and
# tests/support/fixtures.c (the fixture cameras), linked with $(STATIC_LIB),
# then runs it. OpenCV is a dependency of the benchmark only; the runtime
# library never sees it.
#
#   make bench                       build and run (about 10-20 s)
#   make bench BENCH_ARGS="--points 262144 --reps 25"
#   make bench-build                 build only
#   make bench-calibrate             only the calibration benchmark
#                                    (tools/bench/bench_calibrate.cpp, see below)
#   make bench-detect                only the chart detection benchmark
#                                    (tools/bench/bench_detect.cpp, see below)
#   make bench-capture               only the capture loop benchmark
#                                    (tools/bench/bench_capture.cpp, see below)
#   make bench-rig                   only Axcam's rig calibration against mrcal's
#                                    (tools/bench/rig_vs_mrcal.py, see below)
#
# Timings are printed, never checked: the target succeeds whatever the numbers.
# SAN=1 builds go to build/bench-san (and measure the sanitizers, not the code).

BENCH_DIR      := build/bench$(if $(filter 1,$(SAN)),-san,)
BENCH_BIN      := $(BENCH_DIR)/axcam_bench
BENCH_SRC      := tools/bench/bench.cpp
BENCH_FIXTURES := tests/support/fixtures.c
BENCH_ARGS     ?=
BENCH_CAL_BIN  := $(BENCH_DIR)/axcam_bench_calibrate
BENCH_CAL_SRC  := tools/bench/bench_calibrate.cpp
BENCH_DET_BIN  := $(BENCH_DIR)/axcam_bench_detect
BENCH_DET_SRC  := tools/bench/bench_detect.cpp
BENCH_CAP_BIN  := $(BENCH_DIR)/axcam_bench_capture
BENCH_CAP_SRC  := tools/bench/bench_capture.cpp
BENCH_PKG      ?= opencv4
# Same optimisation as the library (OPT, default -O2), single-threaded code.
BENCH_CXXFLAGS ?= -std=c++17 $(OPT) -Wall -Wextra
BENCH_CFLAGS   ?= $(CSTD) $(OPT) -fno-math-errno -Wall -Wextra

# Recursive (=): pkg-config runs only when the benchmark is actually built.
BENCH_CV_CFLAGS = $(shell pkg-config --cflags $(BENCH_PKG))
BENCH_CV_LIBS   = $(shell pkg-config --libs $(BENCH_PKG))

.PHONY: bench bench-build bench-calibrate bench-detect bench-capture bench-rig

# Table and map benchmarks: every other tools/bench/bench_NAME.cpp is one
# program, build/bench/axcam_bench_NAME, built like bench.cpp (runtime +
# fixtures + OpenCV) and run after it.
BENCH_TABLE_SRC  := $(sort $(filter-out $(BENCH_CAL_SRC) $(BENCH_DET_SRC) $(BENCH_CAP_SRC),$(wildcard tools/bench/bench_*.cpp)))
BENCH_TABLE_BINS := $(patsubst tools/bench/bench_%.cpp,$(BENCH_DIR)/axcam_bench_%,$(BENCH_TABLE_SRC))

# The runtime benchmark first, then tables and maps, then calibration, then
# chart detection, then the capture loop, then the rig against mrcal.
bench: $(BENCH_BIN) $(BENCH_TABLE_BINS) $(BENCH_CAL_BIN) $(BENCH_DET_BIN) $(BENCH_CAP_BIN) $(EMUL_PRELOAD) $(AXCAM_BIN)
	$(BENCH_BIN) $(BENCH_ARGS)
	@set -e; for b in $(BENCH_TABLE_BINS); do $$b; done
	$(BENCH_CAL_BIN)
	$(BENCH_DET_BIN)
	$(BENCH_CAPTURE_RUN)
	$(BENCH_RIG_RUN)

bench-build: $(BENCH_BIN) $(BENCH_TABLE_BINS) $(BENCH_CAL_BIN) $(BENCH_DET_BIN) $(BENCH_CAP_BIN)

# The calibration benchmark alone.
bench-calibrate: $(BENCH_CAL_BIN)
	$(BENCH_CAL_BIN)

# The detection benchmark alone.
bench-detect: $(BENCH_DET_BIN)
	$(BENCH_DET_BIN)

$(BENCH_DIR)/fixtures.o: $(BENCH_FIXTURES) tests/support/fixtures.h include/axcam.h
	@mkdir -p $(dir $@)
	$(CC) $(BENCH_CFLAGS) $(SANFLAGS) -Iinclude -Itests -c $< -o $@

$(BENCH_DIR)/bench.o: $(BENCH_SRC) include/axcam.h tests/support/fixtures.h tools/bench/bench_support.hpp
	@mkdir -p $(dir $@)
	@pkg-config --exists $(BENCH_PKG) || { echo "bench: pkg-config cannot find $(BENCH_PKG) (apt-get install libopencv-dev)" >&2; exit 1; }
	$(CXX) $(BENCH_CXXFLAGS) $(SANFLAGS) -Iinclude -Itests $(BENCH_CV_CFLAGS) -c $< -o $@

# --as-needed: keep only the OpenCV libraries actually used (core, calib3d)
# out of the long pkg-config list.
$(BENCH_BIN): $(BENCH_DIR)/bench.o $(BENCH_DIR)/fixtures.o $(STATIC_LIB)
	$(CXX) $(SANFLAGS) -o $@ $(BENCH_DIR)/bench.o $(BENCH_DIR)/fixtures.o $(STATIC_LIB) \
	    -Wl,--as-needed $(BENCH_CV_LIBS) -lm


$(BENCH_DIR)/bench_%.o: tools/bench/bench_%.cpp include/axcam.h include/axcam_map.h tests/support/fixtures.h tools/bench/bench_support.hpp
	@mkdir -p $(dir $@)
	@pkg-config --exists $(BENCH_PKG) || { echo "bench: pkg-config cannot find $(BENCH_PKG) (apt-get install libopencv-dev)" >&2; exit 1; }
	$(CXX) $(BENCH_CXXFLAGS) $(SANFLAGS) -Iinclude -Itests $(BENCH_CV_CFLAGS) -c $< -o $@

$(BENCH_DIR)/axcam_bench_%: $(BENCH_DIR)/bench_%.o $(BENCH_DIR)/fixtures.o $(STATIC_LIB)
	$(CXX) $(SANFLAGS) -o $@ $< $(BENCH_DIR)/fixtures.o $(STATIC_LIB) -Wl,--as-needed $(BENCH_CV_LIBS) -lm

# ---- calibration benchmark: axcam::calibrate vs cv::fisheye::calibrate ------
# $(BENCH_CAL_BIN) from tools/bench/bench_calibrate.cpp, linked with the host
# tool's objects ($(HOST_OBJ), $(HOST_HEADERS), $(HOST_LIBS) = Ceres: from
# host/host.mk, which the top-level Makefile includes before this file),
# $(STATIC_LIB) and OpenCV. One synthetic 185 deg session, best of 3 runs.
$(BENCH_DIR)/bench_calibrate.o: $(BENCH_CAL_SRC) $(HOST_HEADERS)
	@mkdir -p $(dir $@)
	@pkg-config --exists $(BENCH_PKG) || { echo "bench: pkg-config cannot find $(BENCH_PKG) (apt-get install libopencv-dev)" >&2; exit 1; }
	$(CXX) $(BENCH_CXXFLAGS) $(SANFLAGS) $(HOST_INCLUDES) -c $< -o $@

$(BENCH_CAL_BIN): $(BENCH_DIR)/bench_calibrate.o $(HOST_OBJ) $(STATIC_LIB)
	$(CXX) $(SANFLAGS) -o $@ $(BENCH_DIR)/bench_calibrate.o $(HOST_OBJ) $(STATIC_LIB) \
	    -Wl,--as-needed $(BENCH_CV_LIBS) $(HOST_LIBS)

# ---- detection benchmark: axcam::detect_view vs cv::findChessboardCornersSB -
# $(BENCH_DET_BIN) from tools/bench/bench_detect.cpp, linked like the
# calibration benchmark (host objects, $(STATIC_LIB), OpenCV, $(HOST_LIBS)).
# Rendered 2448x2048 fisheye views of a full board, ms per image.
$(BENCH_DIR)/bench_detect.o: $(BENCH_DET_SRC) $(HOST_HEADERS)
	@mkdir -p $(dir $@)
	@pkg-config --exists $(BENCH_PKG) || { echo "bench: pkg-config cannot find $(BENCH_PKG) (apt-get install libopencv-dev)" >&2; exit 1; }
	$(CXX) $(BENCH_CXXFLAGS) $(SANFLAGS) $(HOST_INCLUDES) -c $< -o $@

$(BENCH_DET_BIN): $(BENCH_DIR)/bench_detect.o $(HOST_OBJ) $(STATIC_LIB)
	$(CXX) $(SANFLAGS) -o $@ $(BENCH_DIR)/bench_detect.o $(HOST_OBJ) $(STATIC_LIB) \
	    -Wl,--as-needed $(BENCH_CV_LIBS) $(HOST_LIBS)

# ---- capture loop benchmark: axcam's V4L2 loop vs cv::VideoCapture ----------
# $(BENCH_CAP_BIN) from tools/bench/bench_capture.cpp (host objects + OpenCV
# videoio); it renders its frames, then runs itself again with the emulated rig
# preloaded ($(EMUL_PRELOAD), host/host.mk):
# 1920x1080 YUYV frames, with and without live chart detection.
BENCH_CAPTURE_RUN = $(BENCH_CAP_BIN)

bench-capture: $(BENCH_CAP_BIN) $(EMUL_PRELOAD)
	$(BENCH_CAPTURE_RUN)

$(BENCH_DIR)/bench_capture.o: $(BENCH_CAP_SRC) $(HOST_HEADERS)
	@mkdir -p $(dir $@)
	$(CXX) $(BENCH_CXXFLAGS) $(SANFLAGS) $(HOST_INCLUDES) \
	    -DAXCAM_FAKE_RIG_LIB='"$(CURDIR)/$(EMUL_PRELOAD)"' -c $< -o $@

$(BENCH_CAP_BIN): $(BENCH_DIR)/bench_capture.o $(HOST_OBJ) $(STATIC_LIB)
	$(CXX) $(SANFLAGS) -o $@ $(BENCH_DIR)/bench_capture.o $(HOST_OBJ) $(STATIC_LIB) \
	    -Wl,--as-needed -lopencv_videoio $(BENCH_CV_LIBS) $(HOST_LIBS)

# ---- rig benchmark: axcam calibrate --rig vs mrcal's joint calibration -------
# tools/bench/rig_vs_mrcal.py (with tools/bench/mrcal_rig.py) on a synthetic
# ring (axcam synth --rig ring:N): both tools on the same observations, wall
# times, camera poses against the truth, the array test (docs/rig.md) side by
# side; DIR/ringN/rig_vs_mrcal.json. mrcal (python3-mrcal, Debian) is seen by
# the system Python only; without it the benchmark is skipped, not failed
# (tools/install-deps.sh --bench installs it). mrcal's solve takes minutes:
#   make bench-rig BENCH_RIG_ARGS="--cameras 6"     a quick run
BENCH_RIG_PY   ?= /usr/bin/python3
BENCH_RIG_ARGS ?= --cameras 16
BENCH_RIG_RUN = @if $(BENCH_RIG_PY) -c 'import mrcal' 2>/dev/null; then \
	    $(BENCH_RIG_PY) tools/bench/rig_vs_mrcal.py --axcam $(AXCAM_BIN) -o $(BENCH_DIR)/rig_vs_mrcal $(BENCH_RIG_ARGS); \
	else echo "mrcal not installed: skipped"; fi

bench-rig: $(AXCAM_BIN)
	$(BENCH_RIG_RUN)
