# host/host.mk — the host tool `axcam` (C++17, Ceres) and its tests; included
# by the top-level Makefile (uses BUILD, STATIC_LIB, SANFLAGS, OPT).
#
#   make axcam          build $(BUILD)/axcam
#   make host-tool-test build and run tests/host/test_*.cpp (CMocka, C++)

HOST_SRC      := $(sort $(filter-out host/src/main.cpp,$(wildcard host/src/*.cpp)))
HOST_OBJ      := $(patsubst %.cpp,$(BUILD)/%.o,$(HOST_SRC))
# The command line (host/src/cli/): only the axcam program links it.
CLI_SRC       := $(sort $(wildcard host/src/cli/*.cpp))
CLI_OBJ       := $(patsubst %.cpp,$(BUILD)/%.o,$(CLI_SRC))
HOST_HEADERS  := $(wildcard host/src/*.hpp host/src/cli/*.hpp) include/axcam.h include/axcam_map.h
# OpenCV in the host tool only (image files, chart detection and rendering:
# imgcodecs, calib3d, aruco); the runtime never
# sees it. Recursive (=): pkg-config runs only when the host tool is built.
HOST_CV_CFLAGS = $(shell pkg-config --cflags opencv4)
HOST_CV_LIBS   = -lopencv_aruco -lopencv_calib3d -lopencv_features2d -lopencv_flann \
                 -lopencv_imgcodecs -lopencv_imgproc -lopencv_core
HOST_CXXFLAGS = -std=c++17 $(OPT) -Wall -Wextra -Iinclude -Ihost/src -I/usr/include/eigen3 \
                $(HOST_CV_CFLAGS) $(SANFLAGS) $(CXXFLAGS)
HOST_LIBS     = -lceres -lglog -lgflags $(HOST_CV_LIBS) -lpthread -lm
HOST_TESTS    := $(sort $(wildcard tests/host/test_*.cpp))
HOST_TEST_BIN := $(patsubst tests/host/%.cpp,$(BUILD)/tests/host/%,$(HOST_TESTS))
AXCAM_BIN     := $(BUILD)/axcam

.PHONY: axcam host-tool-test

axcam: $(AXCAM_BIN)

$(BUILD)/host/src/%.o: host/src/%.cpp $(HOST_HEADERS)
	@mkdir -p $(dir $@)
	$(CXX) $(HOST_CXXFLAGS) -c $< -o $@

$(BUILD)/host/src/cli/%.o: host/src/cli/%.cpp $(HOST_HEADERS)
	@mkdir -p $(dir $@)
	$(CXX) $(HOST_CXXFLAGS) -c $< -o $@

$(AXCAM_BIN): host/src/main.cpp $(CLI_OBJ) $(HOST_OBJ) $(STATIC_LIB) $(HOST_HEADERS)
	$(CXX) $(HOST_CXXFLAGS) host/src/main.cpp $(CLI_OBJ) $(HOST_OBJ) $(STATIC_LIB) $(HOST_LIBS) -o $@

HOST_TEST_SUPPORT_OBJ := $(patsubst tests/%.c,$(BUILD)/tests/%.o,$(TEST_SUPPORT))

$(BUILD)/tests/host/%: tests/host/%.cpp $(HOST_OBJ) $(STATIC_LIB) $(HOST_HEADERS) \
                       $(wildcard tests/support/*.h) $(HOST_TEST_SUPPORT_OBJ)
	@mkdir -p $(dir $@)
	$(CXX) $(HOST_CXXFLAGS) -Itests -DAXC_TEST_SOURCE_DIR='"$(CURDIR)/tests"' \
	    -DAXCAM_BIN='"$(CURDIR)/$(AXCAM_BIN)"' $< $(HOST_OBJ) \
	    $(HOST_TEST_SUPPORT_OBJ) $(STATIC_LIB) -lcmocka $(HOST_LIBS) -o $@

$(BUILD)/tests/support/%.o: tests/support/%.c $(wildcard tests/support/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(TEST_CFLAGS) -c $< -o $@

host-tool-test: $(AXCAM_BIN) $(HOST_TEST_BIN)
	@set -e; for t in $(HOST_TEST_BIN); do echo "== $$t"; $$t; done
