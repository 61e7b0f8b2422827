# host/host.mk — the host tool `axcam` (C++17, Ceres) and its tests; included
# by the top-level Makefile (uses BUILD, STATIC_LIB, SANFLAGS, OPT).
#
#   make axcam          build $(BUILD)/axcam
#   make host-tool-test build and run tests/host/test_*.cpp (CMocka, C++)
#   make host-layers    check that each host/src folder includes only those below it
#
# host/src is layered; a folder may include headers of its own and of the
# folders before it in this list (tools/check_host_layers.sh enforces it on
# every build of a host object):
#   core    data types, the model's math, pose start and fit, small helpers
#   io      JSON and image files
#   vision  boards, chart detection, Gray code, undistortion
#   calib   linear starts (Tezaur, HB, RCC), distortion centre, calibrate, uncertainty
#   sim     ground-truth lenses, synthetic sessions, renderers
#   report  evaluation against the truth, plots, the calibration report
#   capture V4L2 cameras, GPIO, the capture loop
#   cli     the subcommands (main.cpp: the program)
# calib and sim, and report and capture, are side by side: neither of a pair
# includes the other.
HOST_LAYERS   := core io vision calib sim report capture cli

HOST_SRC      := $(sort $(foreach d,$(filter-out cli,$(HOST_LAYERS)),$(wildcard host/src/$(d)/*.cpp)))
HOST_OBJ      := $(patsubst %.cpp,$(BUILD)/%.o,$(HOST_SRC))
# The command line (host/src/cli/) and main.cpp: only the axcam program links them.
CLI_SRC       := $(sort $(wildcard host/src/cli/*.cpp)) host/src/main.cpp
CLI_OBJ       := $(patsubst %.cpp,$(BUILD)/%.o,$(CLI_SRC))
# Every host header: for the benchmarks, which do not track their includes.
HOST_HEADERS  := $(wildcard host/src/*/*.hpp) include/axcam.h include/axcam_map.h

# Flags from pkg-config where the package has one (Ceres 2.1 has none: its
# headers are in the default path, and it needs Eigen's and glog's flags).
# Recursive (=): pkg-config runs only when the host tool is built.
HOST_PKGS      := eigen3 opencv4 libglog libgpiod
HOST_PKG_CFLAGS = $(shell pkg-config --cflags $(HOST_PKGS))
# OpenCV in the host tool only (image files, chart detection and rendering:
# imgcodecs, calib3d, aruco); the runtime never sees it.
HOST_CV_LIBS   = -lopencv_aruco -lopencv_calib3d -lopencv_features2d -lopencv_flann \
                 -lopencv_imgcodecs -lopencv_imgproc -lopencv_core
HOST_INCLUDES  = -Iinclude -Ihost/src $(HOST_PKG_CFLAGS)
HOST_CXXFLAGS  = -std=c++17 $(OPT) -Wall -Wextra $(HOST_INCLUDES) $(SANFLAGS) $(CXXFLAGS)
# Everything but libgpiod: the tests link the emulated one (tests/emul) in its place.
HOST_LIBS_NO_GPIO = -lceres $(shell pkg-config --libs libglog) -lgflags $(HOST_CV_LIBS) -lpthread -lm
# libgpiod 1.6 (capture triggers); V4L2 is plain ioctls on <linux/videodev2.h>.
HOST_LIBS      = $(HOST_LIBS_NO_GPIO) $(shell pkg-config --libs libgpiod)
HOST_TESTS    := $(sort $(wildcard tests/host/test_*.cpp))
HOST_TEST_BIN := $(patsubst tests/host/%.cpp,$(BUILD)/tests/host/%,$(HOST_TESTS))
AXCAM_BIN     := $(BUILD)/axcam
HOST_LAYER_STAMP := $(BUILD)/host/layers.ok

.PHONY: axcam host-tool-test host-layers

axcam: $(AXCAM_BIN)
host-layers: $(HOST_LAYER_STAMP)

# -MMD -MP: each object's header dependencies, generated as it compiles
# (touching a header rebuilds its users only).
DEPFLAGS = -MMD -MP

$(HOST_LAYER_STAMP): tools/check_host_layers.sh $(wildcard host/src/*/*.[ch]pp host/src/*.cpp)
	@mkdir -p $(dir $@)
	@tools/check_host_layers.sh $(HOST_LAYERS)
	@touch $@

# The layer check runs before any host object is compiled (order-only: a
# passing check does not rebuild the objects).
$(BUILD)/host/src/%.o: host/src/%.cpp | $(HOST_LAYER_STAMP)
	@mkdir -p $(dir $@)
	$(CXX) $(HOST_CXXFLAGS) $(DEPFLAGS) -c $< -o $@

$(AXCAM_BIN): $(CLI_OBJ) $(HOST_OBJ) $(STATIC_LIB)
	$(CXX) $(HOST_CXXFLAGS) $(CLI_OBJ) $(HOST_OBJ) $(STATIC_LIB) $(HOST_LIBS) -o $@

HOST_TEST_SUPPORT_OBJ := $(patsubst tests/%.c,$(BUILD)/tests/%.o,$(TEST_SUPPORT))

# The emulated camera rig (tests/emul/fake_rig.hpp): linked into the host
# tests (its gpiod_* are the only libgpiod they link) and, with the preload
# shim, a library to LD_PRELOAD over the axcam program.
EMUL_SRC      := tests/emul/fake_rig.cpp tests/emul/fake_v4l2.cpp tests/emul/fake_gpiod.cpp
EMUL_OBJ      := $(patsubst tests/%.cpp,$(BUILD)/tests/%.o,$(EMUL_SRC))
EMUL_PRELOAD  := $(BUILD)/tests/emul/libaxcam_fake_rig.so

$(BUILD)/tests/emul/%.o: tests/emul/%.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(HOST_CXXFLAGS) $(DEPFLAGS) -fPIC -Itests -c $< -o $@

$(EMUL_PRELOAD): $(EMUL_OBJ) $(BUILD)/tests/emul/fake_v4l2_preload.o
	$(CXX) $(HOST_CXXFLAGS) -shared -o $@ $^ $(HOST_CV_LIBS) -ldl -lpthread

$(BUILD)/tests/host/%.o: tests/host/%.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(HOST_CXXFLAGS) $(DEPFLAGS) -Itests -DAXC_TEST_SOURCE_DIR='"$(CURDIR)/tests"' \
	    -DAXCAM_BIN='"$(CURDIR)/$(AXCAM_BIN)"' -DAXCAM_FAKE_RIG_LIB='"$(CURDIR)/$(EMUL_PRELOAD)"' -c $< -o $@

$(BUILD)/tests/host/%: $(BUILD)/tests/host/%.o $(HOST_OBJ) $(STATIC_LIB) $(HOST_TEST_SUPPORT_OBJ) $(EMUL_OBJ)
	$(CXX) $(HOST_CXXFLAGS) $< $(HOST_OBJ) $(EMUL_OBJ) \
	    $(HOST_TEST_SUPPORT_OBJ) $(STATIC_LIB) -lcmocka $(HOST_LIBS_NO_GPIO) -o $@

$(BUILD)/tests/support/%.o: tests/support/%.c
	@mkdir -p $(dir $@)
	$(CC) $(TEST_CFLAGS) $(DEPFLAGS) -c $< -o $@

HOST_TEST_OBJ := $(patsubst %,%.o,$(HOST_TEST_BIN))
# Kept after linking (make would delete them as intermediates): their .d files
# and the next incremental build need them.
.SECONDARY: $(HOST_TEST_OBJ) $(HOST_TEST_SUPPORT_OBJ)

-include $(patsubst %.o,%.d,$(HOST_OBJ) $(CLI_OBJ) $(EMUL_OBJ) $(BUILD)/tests/emul/fake_v4l2_preload.o \
           $(HOST_TEST_SUPPORT_OBJ) $(HOST_TEST_OBJ))

# SAN_QUICK=1 (with SAN=1; CI uses it to stay within its time): leaves out the
# statistical calibration tests, which repeat under the sanitizers the code
# paths the other tests already run there, for many minutes (the result
# gate's, eval's and the outputs' paths also run there through the
# hostile-input suite).
SAN_HEAVY_TESTS := test_end_to_end test_rcc test_distortion_centre test_images_to_calibration test_compare \
                   test_result_gate test_eval test_cli_outputs test_rig_accuracy test_detect_accuracy \
                   test_aprilgrid test_hard_synth test_saddle_grid test_charuco_grid test_corner_refine
HOST_TEST_RUN := $(if $(filter 1,$(SAN_QUICK)),$(filter-out $(addprefix %/,$(SAN_HEAVY_TESTS)),$(HOST_TEST_BIN)),$(HOST_TEST_BIN))

# The tests run as parallel make jobs (make -jN), each one's output kept in
# its .log and printed whole when it ends; the tests of the emulated devices
# (frame timestamps, waits for frames) run after them, one at a time, so a
# loaded machine cannot make them miss a deadline.
HOST_TEST_ALONE := $(filter %/test_fake_v4l2 %/test_capture_camera %/test_gpio %/test_capture_session,$(HOST_TEST_RUN))
HOST_TEST_PAR   := $(filter-out $(HOST_TEST_ALONE),$(HOST_TEST_RUN))

# `.run` is never created: the test runs whenever it is asked for.
$(BUILD)/tests/host/%.run: $(BUILD)/tests/host/% $(AXCAM_BIN) $(EMUL_PRELOAD)
	@t0=$$(date +%s); if $< >$<.log 2>&1; then echo "== $< ($$(( $$(date +%s) - t0 )) s)"; cat $<.log; \
	 else echo "== $<"; cat $<.log; echo "FAILED: $<"; exit 1; fi

host-tool-test-parallel: $(patsubst %,%.run,$(HOST_TEST_PAR))

host-tool-test: $(AXCAM_BIN) $(EMUL_PRELOAD) $(HOST_TEST_RUN)
	@$(MAKE) --no-print-directory host-tool-test-parallel
	@set -e; for t in $(HOST_TEST_ALONE); do echo "== $$t"; $$t; done
.PHONY: host-tool-test host-tool-test-parallel
