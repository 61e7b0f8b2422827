# Axcam — top-level build. `make help` lists the targets.
#
# Layout: include/axcam.h (the API), src/*.c (the embedded-safe runtime core),
# src/hosted/*.c (stdio helpers, hosted builds only), tests/ (CMocka),
# tools/cross, tools/bench, tools/fuzz (their own make fragments), examples/.

PREFIX  ?= /usr/local
DESTDIR ?=
LIBDIR  ?= $(PREFIX)/lib
INCDIR  ?= $(PREFIX)/include
SAN     ?= 0

CC      ?= cc
CXX     ?= c++
AR      ?= ar
# The version is said once, in include/axcam.h (AXC_VERSION_MAJOR/MINOR/PATCH).
VERSION := $(shell sed -n -E 's/^\#define AXC_VERSION_(MAJOR|MINOR|PATCH) +([0-9]+).*/\2/p' include/axcam.h | paste -sd.)
SONAME_MAJOR := $(firstword $(subst ., ,$(VERSION)))

WARN    := -Wall -Wextra -Wshadow -Wdouble-promotion -Wconversion -Wno-sign-conversion \
           -Wstrict-prototypes -Wmissing-prototypes
CSTD    := -std=c99 -pedantic
OPT     ?= -O2
BASE_CFLAGS := $(CSTD) $(WARN) $(OPT) -fno-math-errno -Iinclude

ifeq ($(SAN),1)
  BUILD   ?= build/san
  SANFLAGS := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g
else
  BUILD   ?= build/host
  SANFLAGS :=
endif
ALL_CFLAGS := $(BASE_CFLAGS) $(SANFLAGS) $(CFLAGS)

CORE_SRC   := $(sort $(wildcard src/*.c))
HOSTED_SRC := $(sort $(wildcard src/hosted/*.c))
LIB_SRC    := $(CORE_SRC) $(HOSTED_SRC)
LIB_OBJ    := $(patsubst %.c,$(BUILD)/%.o,$(LIB_SRC))
LIB_PIC    := $(patsubst %.c,$(BUILD)/pic/%.o,$(LIB_SRC))

STATIC_LIB := $(BUILD)/libaxcam.a
SHARED_LIB := $(BUILD)/libaxcam.so.$(VERSION)

.PHONY: all lib test host-test cross cross-test bench fuzz example demo install clean help
all: lib
lib: $(STATIC_LIB) $(BUILD)/libaxcam.so

# -MMD -MP: header dependencies generated as each object compiles.
$(BUILD)/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) -MMD -MP -c $< -o $@

$(BUILD)/pic/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) -MMD -MP -fPIC -fvisibility=hidden -c $< -o $@

-include $(LIB_OBJ:.o=.d) $(LIB_PIC:.o=.d)

$(STATIC_LIB): $(LIB_OBJ)
	@rm -f $@
	$(AR) rcs $@ $^

$(SHARED_LIB): $(LIB_PIC)
	$(CC) $(SANFLAGS) -shared -Wl,-soname,libaxcam.so.$(SONAME_MAJOR) -o $@ $^ -lm

$(BUILD)/libaxcam.so: $(SHARED_LIB)
	ln -sf libaxcam.so.$(VERSION) $(BUILD)/libaxcam.so.$(SONAME_MAJOR)
	ln -sf libaxcam.so.$(VERSION) $@

# ---- tests (CMocka) ------------------------------------------------------
# Runtime tests: tests/test_*.c except test_hosted_*.c also run on the cross
# targets; tests/support/*.c are shared helpers (fixtures, double reference).
TEST_SUPPORT  := $(sort $(wildcard tests/support/*.c))
RUNTIME_TESTS := $(sort $(filter-out tests/test_hosted_%.c,$(wildcard tests/test_*.c)))
HOSTED_TESTS  := $(sort $(wildcard tests/test_hosted_*.c))
TEST_BINS     := $(patsubst tests/%.c,$(BUILD)/tests/%,$(RUNTIME_TESTS) $(HOSTED_TESTS))
APP_CFLAGS    := $(ALL_CFLAGS) -Wno-missing-prototypes -Wno-conversion -Wno-double-promotion
TEST_CFLAGS   := $(APP_CFLAGS) -Itests

$(BUILD)/tests/%: tests/%.c $(TEST_SUPPORT) $(wildcard tests/support/*.h) $(STATIC_LIB)
	@mkdir -p $(dir $@)
	$(CC) $(TEST_CFLAGS) -DAXC_TEST_SOURCE_DIR='"$(CURDIR)/tests"' $< $(TEST_SUPPORT) $(STATIC_LIB) -lcmocka -lm -o $@

host-test: $(TEST_BINS)
	@set -e; export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1; \
	for t in $(TEST_BINS); do echo "== $$t"; $$t; done

# The cross targets are not built with the sanitizers: SAN=1 leaves them to
# the plain `make test` instead of running the same qemu programs twice.
ifeq ($(SAN),1)
test: host-test host-tool-test hostile-test
else
test: host-test host-tool-test hostile-test cross-test
endif

# ---- example (the README's first command) ---------------------------------
example: $(STATIC_LIB)
	@mkdir -p $(BUILD)/examples
	$(CC) $(APP_CFLAGS) examples/ocamcalib_demo.c $(STATIC_LIB) -lm -o $(BUILD)/examples/ocamcalib_demo
	$(BUILD)/examples/ocamcalib_demo examples/ocamcalib_fisheye2.txt $(BUILD)/examples/ocamcalib_fisheye2.axc

# ---- the host tool (C++17, Ceres): host/host.mk ------------------------------
include host/host.mk

# ---- hostile inputs against every command that reads a file (tests/hostile/README.md);
# with SAN=1 against the sanitizer build, where any sanitizer report fails a case.
# SAN_QUICK=1 (CI) leaves out the rig areas, whose inputs are calibrated rigs,
# and the detection areas, whose inputs are rendered sessions (minutes under
# the sanitizers; test_detect and test_cli run the detectors there).
HOSTILE_SAN_HEAVY := rigsynth rigcalib rigeval xcorner aprilgrid hardsynth refine
HOSTILE_CASES := $(if $(filter 1,$(SAN_QUICK)),$(filter-out $(foreach a,$(HOSTILE_SAN_HEAVY),tests/hostile/cases/$(a).tsv tests/hostile/cases/$(a)-known.tsv),$(wildcard tests/hostile/cases/*.tsv)),)
# A case's time limit: 20 s; under the sanitizers 120 s (a default calibrate
# runs the model search, several times slower there).
HOSTILE_TIMEOUT ?= $(if $(filter 1,$(SAN)),120,20)
.PHONY: hostile-test
hostile-test: $(AXCAM_BIN) $(EMUL_PRELOAD)
	HOSTILE_TIMEOUT=$(HOSTILE_TIMEOUT) AXCAM_FAKE_RIG_LIB=$(EMUL_PRELOAD) tests/hostile/run.sh $(AXCAM_BIN) $(HOSTILE_CASES)

# ---- demo (the README's first command): the host tool on a simulated session --
DEMO_DIR := $(BUILD)/demo
demo: $(AXCAM_BIN) example
	@rm -rf $(DEMO_DIR)
	$(AXCAM_BIN) synth --lens fisheye185 --views 36 --noise 0.3 --seed 1 --render charuco -o $(DEMO_DIR)
	$(AXCAM_BIN) calibrate --images $(DEMO_DIR)/images --board charuco:14x10:0.04 \
	    -o $(DEMO_DIR)/camera.axc --report $(DEMO_DIR)/report.json --report-dir $(DEMO_DIR)/report
	$(AXCAM_BIN) eval $(DEMO_DIR)/camera.axc --truth $(DEMO_DIR) --report $(DEMO_DIR)/report.json
	$(AXCAM_BIN) info $(DEMO_DIR)/camera.axc
	$(AXCAM_BIN) render --truth $(DEMO_DIR) -o $(DEMO_DIR)/room.png
	$(AXCAM_BIN) undistort $(DEMO_DIR)/camera.axc --view perspective --fov 120 --size 1200x900 \
	    $(DEMO_DIR)/room.png -o $(DEMO_DIR)/undistorted/perspective \
	    --export-map $(DEMO_DIR)/undistorted/perspective.axm
	$(AXCAM_BIN) undistort $(DEMO_DIR)/camera.axc --view cylindrical --fov 220 --size 1600x800 \
	    $(DEMO_DIR)/room.png -o $(DEMO_DIR)/undistorted/cylindrical
	$(AXCAM_BIN) synth --rig ring:6 --seed 1 -o $(DEMO_DIR)/rig
	$(AXCAM_BIN) calibrate --rig $(DEMO_DIR)/rig/cam*/observations.json -o $(DEMO_DIR)/rig/out
	$(AXCAM_BIN) eval --rig $(DEMO_DIR)/rig/out --truth $(DEMO_DIR)/rig --plot $(DEMO_DIR)/rig/out/pairs.png

# ---- install ---------------------------------------------------------------
install: lib
	install -d $(DESTDIR)$(INCDIR) $(DESTDIR)$(LIBDIR) $(DESTDIR)$(LIBDIR)/pkgconfig
	install -m 644 include/axcam.h include/axcam_map.h $(DESTDIR)$(INCDIR)/
	install -m 644 $(STATIC_LIB) $(DESTDIR)$(LIBDIR)/libaxcam.a
	install -m 755 $(SHARED_LIB) $(DESTDIR)$(LIBDIR)/libaxcam.so.$(VERSION)
	ln -sf libaxcam.so.$(VERSION) $(DESTDIR)$(LIBDIR)/libaxcam.so.$(SONAME_MAJOR)
	ln -sf libaxcam.so.$(VERSION) $(DESTDIR)$(LIBDIR)/libaxcam.so
	sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@LIBDIR@|$(LIBDIR)|' -e 's|@INCDIR@|$(INCDIR)|' \
	    -e 's|@VERSION@|$(VERSION)|' axcam.pc.in > $(DESTDIR)$(LIBDIR)/pkgconfig/axcam.pc

clean:
	rm -rf build

help:
	@echo "make              build libaxcam.a and libaxcam.so ($(BUILD))"
	@echo "make example      build and run the runtime example (OCamCalib model)"
	@echo "make demo         the host tool: simulate a 185 deg session, calibrate, evaluate"
	@echo "make test         CMocka suite on the host, then on aarch64 and Cortex-M4F under qemu"
	@echo "make test SAN=1   the host tests with the host build under ASan+UBSan"
	@echo "make hostile-test the hostile-input suite (tests/hostile) against the axcam program"
	@echo "make cross        cross builds + size report + the firmware example on qemu; make cross-test runs the tests"
	@echo "make bench        benchmarks against OpenCV"
	@echo "make fuzz         libFuzzer on the parameter-file and map-file loaders and the JSON readers (FUZZ_SECONDS=60 each)"
	@echo "make fuzz-json    libFuzzer on the JSON readers (observations, truth, capture manifest)"
	@echo "make install PREFIX=/usr DESTDIR=pkg"

-include tools/cross/cross.mk
-include examples/firmware-m4/firmware.mk
-include tools/bench/bench.mk
-include tools/detect_accuracy/detect_accuracy.mk
-include tools/fuzz/fuzz.mk
