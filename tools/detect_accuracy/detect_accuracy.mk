# tools/detect_accuracy/detect_accuracy.mk — `make detect-accuracy`: chart
# detection against the exact pixels of rendered sessions, every synthetic
# lens, both board kinds (tools/detect_accuracy/detect_accuracy.cpp).
# Included by the top-level Makefile after host/host.mk (HOST_OBJ,
# HOST_INCLUDES, HOST_LIBS) and tools/bench/bench.mk (BENCH_*).
#
#   make detect-accuracy                                 all lenses, 36 views each (minutes)
#   make detect-accuracy DETECT_ACCURACY_ARGS="--views 12 --lens fisheye190-vga -v"
#
# Figures are printed, never checked: the target succeeds whatever they are.

DETECT_ACC_BIN  := $(BENCH_DIR)/detect_accuracy
DETECT_ACC_SRC  := tools/detect_accuracy/detect_accuracy.cpp
DETECT_ACCURACY_ARGS ?=

.PHONY: detect-accuracy

detect-accuracy: $(DETECT_ACC_BIN)
	$(DETECT_ACC_BIN) $(DETECT_ACCURACY_ARGS)

$(BENCH_DIR)/detect_accuracy.o: $(DETECT_ACC_SRC) $(HOST_HEADERS)
	@mkdir -p $(dir $@)
	$(CXX) $(BENCH_CXXFLAGS) $(SANFLAGS) $(HOST_INCLUDES) -c $< -o $@

$(DETECT_ACC_BIN): $(BENCH_DIR)/detect_accuracy.o $(HOST_OBJ) $(STATIC_LIB)
	$(CXX) $(SANFLAGS) -o $@ $(BENCH_DIR)/detect_accuracy.o $(HOST_OBJ) $(STATIC_LIB) \
	    -Wl,--as-needed $(BENCH_CV_LIBS) $(HOST_LIBS)
