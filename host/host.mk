# host/host.mk — the host tool `axcam` (C++17, Ceres) and its tests; included
# by the top-level Makefile (uses BUILD, STATIC_LIB, SANFLAGS, OPT).
#
#   make axcam          build $(BUILD)/axcam
#   make host-tool-test build and run tests/host/test_*.cpp (CMocka, C++)

HOST_SRC      := $(sort $(filter-out host/src/main.cpp,$(wildcard host/src/*.cpp host/src/capture/*.cpp)))
HOST_OBJ      := $(patsubst %.cpp,$(BUILD)/%.o,$(HOST_SRC))
# The command line (host/src/cli/): only the axcam program links it.
CLI_SRC       := $(sort $(wildcard host/src/cli/*.cpp))
CLI_OBJ       := $(patsubst %.cpp,$(BUILD)/%.o,$(CLI_SRC))
HOST_HEADERS  := $(wildcard host/src/*.hpp host/src/cli/*.hpp host/src/capture/*.hpp) include/axcam.h include/axcam_map.h
# OpenCV in the host tool only (image files, chart detection and rendering:
# imgcodecs, calib3d, aruco); the runtime never
# sees it. Recursive (=): pkg-config runs only when the host tool is built.
HOST_CV_CFLAGS = $(shell pkg-config --cflags opencv4)
HOST_CV_LIBS   = -lopencv_aruco -lopencv_calib3d -lopencv_features2d -lopencv_flann \
                 -lopencv_imgcodecs -lopencv_imgproc -lopencv_core
HOST_CXXFLAGS = -std=c++17 $(OPT) -Wall -Wextra -Iinclude -Ihost/src -I/usr/include/eigen3 \
                $(HOST_CV_CFLAGS) $(SANFLAGS) $(CXXFLAGS)
# libgpiod 1.6 (capture triggers); V4L2 is plain ioctls on <linux/videodev2.h>.
HOST_LIBS     = -lceres -lglog -lgflags $(HOST_CV_LIBS) -lgpiod -lpthread -lm
HOST_TESTS    := $(sort $(wildcard tests/host/test_*.cpp))
HOST_TEST_BIN := $(patsubst tests/host/%.cpp,$(BUILD)/tests/host/%,$(HOST_TESTS))
AXCAM_BIN     := $(BUILD)/axcam

.PHONY: axcam host-tool-test

axcam: $(AXCAM_BIN)

$(BUILD)/host/src/%.o: host/src/%.cpp $(HOST_HEADERS)
	@mkdir -p $(dir $@)
	$(CXX) $(HOST_CXXFLAGS) -c $< -o $@

$(BUILD)/host/src/capture/%.o: host/src/capture/%.cpp $(HOST_HEADERS)
	@mkdir -p $(dir $@)
	$(CXX) $(HOST_CXXFLAGS) -c $< -o $@

$(BUILD)/host/src/cli/%.o: host/src/cli/%.cpp $(HOST_HEADERS)
	@mkdir -p $(dir $@)
	$(CXX) $(HOST_CXXFLAGS) -c $< -o $@

$(AXCAM_BIN): host/src/main.cpp $(CLI_OBJ) $(HOST_OBJ) $(STATIC_LIB) $(HOST_HEADERS)
	$(CXX) $(HOST_CXXFLAGS) host/src/main.cpp $(CLI_OBJ) $(HOST_OBJ) $(STATIC_LIB) $(HOST_LIBS) -o $@

HOST_TEST_SUPPORT_OBJ := $(patsubst tests/%.c,$(BUILD)/tests/%.o,$(TEST_SUPPORT))

# The emulated camera rig (tests/emul/fake_rig.hpp): linked into the host
# tests (its gpiod_* then stand in for libgpiod's) and, with the preload shim,
# a library to LD_PRELOAD over the axcam program.
EMUL_SRC      := tests/emul/fake_rig.cpp tests/emul/fake_v4l2.cpp tests/emul/fake_gpiod.cpp
EMUL_OBJ      := $(patsubst tests/%.cpp,$(BUILD)/tests/%.o,$(EMUL_SRC))
EMUL_PRELOAD  := $(BUILD)/tests/emul/libaxcam_fake_rig.so
EMUL_HEADERS  := $(wildcard tests/emul/*.hpp)

$(BUILD)/tests/emul/%.o: tests/emul/%.cpp $(EMUL_HEADERS) $(HOST_HEADERS)
	@mkdir -p $(dir $@)
	$(CXX) $(HOST_CXXFLAGS) -fPIC -Itests -c $< -o $@

$(EMUL_PRELOAD): $(EMUL_OBJ) $(BUILD)/tests/emul/fake_v4l2_preload.o
	$(CXX) $(HOST_CXXFLAGS) -shared -o $@ $^ $(HOST_CV_LIBS) -ldl -lpthread

$(BUILD)/tests/host/%: tests/host/%.cpp $(HOST_OBJ) $(STATIC_LIB) $(HOST_HEADERS) \
                       $(wildcard tests/support/*.h) $(HOST_TEST_SUPPORT_OBJ) $(EMUL_OBJ) $(EMUL_HEADERS)
	@mkdir -p $(dir $@)
	$(CXX) $(HOST_CXXFLAGS) -Itests -DAXC_TEST_SOURCE_DIR='"$(CURDIR)/tests"' \
	    -DAXCAM_BIN='"$(CURDIR)/$(AXCAM_BIN)"' -DAXCAM_FAKE_RIG_LIB='"$(CURDIR)/$(EMUL_PRELOAD)"' \
	    $< $(HOST_OBJ) $(EMUL_OBJ) \
	    $(HOST_TEST_SUPPORT_OBJ) $(STATIC_LIB) -lcmocka $(HOST_LIBS) -o $@

$(BUILD)/tests/support/%.o: tests/support/%.c $(wildcard tests/support/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(TEST_CFLAGS) -c $< -o $@

# SAN_QUICK=1 (with SAN=1; CI uses it to stay within its time): leaves out the
# statistical calibration tests, which repeat under the sanitizers the code
# paths the other tests already run there, for many minutes.
SAN_HEAVY_TESTS := test_end_to_end test_rcc test_distortion_centre test_images_to_calibration test_compare
HOST_TEST_RUN := $(if $(filter 1,$(SAN_QUICK)),$(filter-out $(addprefix %/,$(SAN_HEAVY_TESTS)),$(HOST_TEST_BIN)),$(HOST_TEST_BIN))

host-tool-test: $(AXCAM_BIN) $(EMUL_PRELOAD) $(HOST_TEST_RUN)
	@set -e; for t in $(HOST_TEST_RUN); do echo "== $$t"; $$t; done
