# tools/fuzz/fuzz.mk — libFuzzer on the parameter-file loader, on the map-file
# decoder and on the host tool's JSON readers; included by the top Makefile
# (which defines CORE_SRC).
#
#   make fuzz                  build, then fuzz the parameter file for FUZZ_SECONDS
#                              (default 60), then the map file (make fuzz-map),
#                              then the JSON readers (make fuzz-json)
#   make fuzz-map              only the map file: fuzz_map_file for
#                              FUZZ_MAP_SECONDS (default FUZZ_SECONDS) over
#                              tools/fuzz/corpus-map/ + build/fuzz/corpus-map/
#   make fuzz FUZZ_SECONDS=600 FUZZ_FLAGS='-jobs=2 -workers=2'
#   make fuzz-json             only the JSON readers (observations, dense
#                              correspondences, truth and test points, the capture
#                              manifest): fuzz_json_readers for FUZZ_JSON_SECONDS
#                              (default FUZZ_SECONDS) over tools/fuzz/corpus-json/
#                              + build/fuzz/corpus-json/ (TMPDIR on a tmpfs is faster:
#                              every input goes through files). The seeds are small
#                              trimmed copies of `axcam synth` files (observations,
#                              dense, truth with test points) and capture manifests;
#                              finding-*: inputs of bugs it found, kept as regressions
#   make fuzz-regress          run the fuzz targets once over tools/fuzz/corpus/,
#                              tools/fuzz/corpus-map/ and tools/fuzz/corpus-json/
#                              (no fuzzing; a quick check for CI)
#   make fuzz-merge            fold inputs of the working corpus that add new
#                              edges (-use_counters=0 keeps the set small) into
#                              tools/fuzz/corpus/; commit them by hand, keep it
#                              under 100 files / 200 KB
#   make fuzz-seeds            regenerate the seed-*.axc files of tools/fuzz/corpus/
#                              with make_corpus (fixtures + hand-made edge cases)
#   make fuzz-map-seeds        regenerate tools/fuzz/corpus-map/seed-*.axm with
#                              make_map_corpus (small maps of both kinds)
#
# The committed seeds (tools/fuzz/corpus/) and freshly generated seeds
# (build/fuzz/seeds/) are copied into the working corpus build/fuzz/corpus/,
# which accumulates across runs; crashes go to build/fuzz/artifacts/.
# Reproduce one with:  build/fuzz/fuzz_param_file build/fuzz/artifacts/crash-...
# (map target: build/fuzz/fuzz_map_file build/fuzz/artifacts-map/crash-...;
# JSON readers: build/fuzz/fuzz_json_readers build/fuzz/artifacts-json/crash-...)

FUZZ_CC       ?= clang-14
FUZZ_CFLAGS   ?= -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -Iinclude -Itests
FUZZ_GEN_CFLAGS ?= -g -O1 -fsanitize=address,undefined -fno-sanitize-recover=all -Iinclude -Itests
FUZZ_DEFS     ?=
FUZZ_SECONDS  ?= 60
FUZZ_FLAGS    ?=

FUZZ_DIR      := build/fuzz
FUZZ_BIN      := $(FUZZ_DIR)/fuzz_param_file
FUZZ_GEN      := $(FUZZ_DIR)/make_corpus
FUZZ_SEEDS    := tools/fuzz/corpus
FUZZ_CORPUS   := $(FUZZ_DIR)/corpus
FUZZ_DICT     := tools/fuzz/param_file.dict
FUZZ_CORE_SRC := $(or $(CORE_SRC),$(sort $(wildcard src/*.c)))
FUZZ_HEADERS  := include/axcam.h include/axcam_map.h $(wildcard src/*.h)
FUZZ_COMMON   := -rss_limit_mb=2048 -max_len=4096
FUZZ_ASAN     := ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:allocator_may_return_null=0 \
                 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1

# The map-file target: maps are larger than parameter files (a FULL map is
# 6 bytes per pixel), so a longer max_len.
FUZZ_MAP_BIN     := $(FUZZ_DIR)/fuzz_map_file
FUZZ_MAP_GEN     := $(FUZZ_DIR)/make_map_corpus
FUZZ_MAP_SEEDS   := tools/fuzz/corpus-map
FUZZ_MAP_CORPUS  := $(FUZZ_DIR)/corpus-map
FUZZ_MAP_SECONDS ?= $(FUZZ_SECONDS)
FUZZ_MAP_COMMON  := -rss_limit_mb=2048 -max_len=16384

# The JSON readers' target (C++): the host sources of io/ and core/ (what the
# readers are made of) and the capture session store, compiled with clang++
# and instrumented like the target; the runtime's C sources with clang.
# Recursive (=): pkg-config runs only when the target is built.
FUZZ_CXX           ?= clang++-14
FUZZ_JSON_FLAGS    ?= -g -O1 -fsanitize=address,undefined -fno-sanitize-recover=all
FUZZ_JSON_BIN      := $(FUZZ_DIR)/fuzz_json_readers
FUZZ_JSON_OBJ_DIR  := $(FUZZ_DIR)/json-obj
FUZZ_JSON_SEEDS    := tools/fuzz/corpus-json
FUZZ_JSON_CORPUS   := $(FUZZ_DIR)/corpus-json
FUZZ_JSON_DICT     := tools/fuzz/json.dict
FUZZ_JSON_SECONDS  ?= $(FUZZ_SECONDS)
FUZZ_JSON_COMMON   := -rss_limit_mb=2048 -max_len=16384 -timeout=20
FUZZ_JSON_HOST_SRC := $(sort $(wildcard host/src/io/*.cpp host/src/core/*.cpp)) host/src/capture/session_store.cpp
FUZZ_JSON_C_SRC    := $(FUZZ_CORE_SRC) $(sort $(wildcard src/hosted/*.c))
FUZZ_JSON_OBJ      := $(patsubst %,$(FUZZ_JSON_OBJ_DIR)/%.o,$(FUZZ_JSON_HOST_SRC) $(FUZZ_JSON_C_SRC))
FUZZ_JSON_INCLUDES  = -Iinclude -Ihost/src $(shell pkg-config --cflags eigen3 opencv4 libglog)
FUZZ_JSON_LIBS      = -lceres $(shell pkg-config --libs libglog) -lgflags \
                      -lopencv_imgcodecs -lopencv_imgproc -lopencv_core -lpthread -lm

.PHONY: fuzz fuzz-bin fuzz-regress fuzz-merge fuzz-seeds fuzz-map fuzz-map-seeds fuzz-json

fuzz-bin: $(FUZZ_BIN) $(FUZZ_GEN) $(FUZZ_MAP_BIN) $(FUZZ_MAP_GEN) $(FUZZ_JSON_BIN)

$(FUZZ_JSON_OBJ_DIR)/%.cpp.o: %.cpp tools/fuzz/fuzz.mk
	@mkdir -p $(dir $@)
	$(FUZZ_CXX) -std=c++17 $(FUZZ_JSON_FLAGS) -fsanitize=fuzzer-no-link $(FUZZ_JSON_INCLUDES) -MMD -MP -c $< -o $@

$(FUZZ_JSON_OBJ_DIR)/%.c.o: %.c tools/fuzz/fuzz.mk
	@mkdir -p $(dir $@)
	$(FUZZ_CC) -std=c99 $(FUZZ_JSON_FLAGS) -fsanitize=fuzzer-no-link -Iinclude -MMD -MP -c $< -o $@

-include $(FUZZ_JSON_OBJ:.o=.d)

$(FUZZ_JSON_BIN): tools/fuzz/fuzz_json_readers.cpp $(FUZZ_JSON_OBJ) tools/fuzz/fuzz.mk
	@mkdir -p $(dir $@)
	$(FUZZ_CXX) -std=c++17 $(FUZZ_JSON_FLAGS) -fsanitize=fuzzer $(FUZZ_JSON_INCLUDES) $< $(FUZZ_JSON_OBJ) \
	    $(FUZZ_JSON_LIBS) -o $@

# Recipe of the JSON campaign, shared by `fuzz` (after the map file) and `fuzz-json`.
define fuzz_json_run
	@mkdir -p $(FUZZ_JSON_CORPUS) $(FUZZ_DIR)/artifacts-json
	@cp $(FUZZ_JSON_SEEDS)/* $(FUZZ_JSON_CORPUS)/
	$(FUZZ_ASAN) $(FUZZ_JSON_BIN) -max_total_time=$(FUZZ_JSON_SECONDS) $(FUZZ_JSON_COMMON) -dict=$(FUZZ_JSON_DICT) \
	    -artifact_prefix=$(FUZZ_DIR)/artifacts-json/ -print_final_stats=1 $(FUZZ_FLAGS) $(FUZZ_JSON_CORPUS)
endef

fuzz-json: $(FUZZ_JSON_BIN)
	$(fuzz_json_run)

$(FUZZ_MAP_BIN): tools/fuzz/fuzz_map_file.c $(FUZZ_CORE_SRC) $(FUZZ_HEADERS) tools/fuzz/fuzz.mk
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_DEFS) tools/fuzz/fuzz_map_file.c $(FUZZ_CORE_SRC) -lm -o $@

$(FUZZ_MAP_GEN): tools/fuzz/make_map_corpus.c tests/support/fixtures.c tests/support/fixtures.h \
                 $(FUZZ_CORE_SRC) $(FUZZ_HEADERS) tools/fuzz/fuzz.mk
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_GEN_CFLAGS) tools/fuzz/make_map_corpus.c tests/support/fixtures.c \
	    $(FUZZ_CORE_SRC) -lm -o $@

# Recipe of the map campaign, shared by `fuzz` (after the parameter file) and
# `fuzz-map`.
define fuzz_map_run
	@mkdir -p $(FUZZ_MAP_CORPUS) $(FUZZ_DIR)/seeds-map $(FUZZ_DIR)/artifacts-map
	@$(FUZZ_MAP_GEN) $(FUZZ_DIR)/seeds-map > $(FUZZ_DIR)/seeds-map.log || \
	    { cat $(FUZZ_DIR)/seeds-map.log; echo "warning: make_map_corpus failed (see above)"; }
	@cp $(FUZZ_DIR)/seeds-map/* $(FUZZ_MAP_CORPUS)/ 2>/dev/null || true
	@if [ -n "$$(ls -A $(FUZZ_MAP_SEEDS) 2>/dev/null)" ]; then cp $(FUZZ_MAP_SEEDS)/* $(FUZZ_MAP_CORPUS)/; fi
	$(FUZZ_ASAN) $(FUZZ_MAP_BIN) -max_total_time=$(FUZZ_MAP_SECONDS) $(FUZZ_MAP_COMMON) \
	    -artifact_prefix=$(FUZZ_DIR)/artifacts-map/ -print_final_stats=1 $(FUZZ_FLAGS) $(FUZZ_MAP_CORPUS)
endef

fuzz-map: $(FUZZ_MAP_BIN) $(FUZZ_MAP_GEN)
	$(fuzz_map_run)

fuzz-map-seeds: $(FUZZ_MAP_GEN)
	@mkdir -p $(FUZZ_MAP_SEEDS)
	rm -f $(FUZZ_MAP_SEEDS)/seed-*.axm
	$(FUZZ_MAP_GEN) $(FUZZ_MAP_SEEDS)

$(FUZZ_BIN): tools/fuzz/fuzz_param_file.c $(FUZZ_CORE_SRC) $(FUZZ_HEADERS) tools/fuzz/fuzz.mk
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_DEFS) tools/fuzz/fuzz_param_file.c $(FUZZ_CORE_SRC) -lm -o $@

$(FUZZ_GEN): tools/fuzz/make_corpus.c tests/support/fixtures.c tests/support/fixtures.h \
             $(FUZZ_CORE_SRC) $(FUZZ_HEADERS) tools/fuzz/fuzz.mk
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_GEN_CFLAGS) tools/fuzz/make_corpus.c tests/support/fixtures.c \
	    $(FUZZ_CORE_SRC) -lm -o $@

fuzz: $(FUZZ_BIN) $(FUZZ_GEN) $(FUZZ_MAP_BIN) $(FUZZ_MAP_GEN) $(FUZZ_JSON_BIN)
	@mkdir -p $(FUZZ_CORPUS) $(FUZZ_DIR)/seeds $(FUZZ_DIR)/artifacts
	@$(FUZZ_GEN) $(FUZZ_DIR)/seeds > $(FUZZ_DIR)/seeds.log || \
	    { cat $(FUZZ_DIR)/seeds.log; echo "warning: make_corpus: seeds with unexpected results (see above)"; }
	@cp $(FUZZ_DIR)/seeds/* $(FUZZ_CORPUS)/
	@if [ -n "$$(ls -A $(FUZZ_SEEDS) 2>/dev/null)" ]; then cp $(FUZZ_SEEDS)/* $(FUZZ_CORPUS)/; fi
	$(FUZZ_ASAN) $(FUZZ_BIN) -max_total_time=$(FUZZ_SECONDS) $(FUZZ_COMMON) -dict=$(FUZZ_DICT) \
	    -artifact_prefix=$(FUZZ_DIR)/artifacts/ -print_final_stats=1 $(FUZZ_FLAGS) $(FUZZ_CORPUS)
	$(fuzz_map_run)
	$(fuzz_json_run)

fuzz-regress: $(FUZZ_BIN) $(FUZZ_MAP_BIN) $(FUZZ_JSON_BIN)
	@files=$$(find $(FUZZ_SEEDS) -type f ! -name '.*' | sort); \
	if [ -z "$$files" ]; then echo "fuzz-regress: $(FUZZ_SEEDS) is empty"; exit 1; fi; \
	$(FUZZ_ASAN) $(FUZZ_BIN) $(FUZZ_COMMON) $$files > $(FUZZ_DIR)/regress.log 2>&1 || \
	    { cat $(FUZZ_DIR)/regress.log; echo "fuzz-regress: FAILED"; exit 1; }; \
	echo "fuzz-regress: $$(echo "$$files" | wc -l) inputs OK"
	@files=$$(find $(FUZZ_MAP_SEEDS) -type f ! -name '.*' | sort); \
	if [ -z "$$files" ]; then echo "fuzz-regress: $(FUZZ_MAP_SEEDS) is empty"; exit 1; fi; \
	$(FUZZ_ASAN) $(FUZZ_MAP_BIN) $(FUZZ_MAP_COMMON) $$files > $(FUZZ_DIR)/regress-map.log 2>&1 || \
	    { cat $(FUZZ_DIR)/regress-map.log; echo "fuzz-regress: map FAILED"; exit 1; }; \
	echo "fuzz-regress: $$(echo "$$files" | wc -l) map inputs OK"
	@files=$$(find $(FUZZ_JSON_SEEDS) -type f ! -name '.*' | sort); \
	if [ -z "$$files" ]; then echo "fuzz-regress: $(FUZZ_JSON_SEEDS) is empty"; exit 1; fi; \
	$(FUZZ_ASAN) $(FUZZ_JSON_BIN) $(FUZZ_JSON_COMMON) $$files > $(FUZZ_DIR)/regress-json.log 2>&1 || \
	    { cat $(FUZZ_DIR)/regress-json.log; echo "fuzz-regress: JSON FAILED"; exit 1; }; \
	echo "fuzz-regress: $$(echo "$$files" | wc -l) JSON inputs OK"

fuzz-merge: $(FUZZ_BIN)
	@test -d $(FUZZ_CORPUS) || { echo "fuzz-merge: no $(FUZZ_CORPUS); run make fuzz first"; exit 1; }
	@mkdir -p $(FUZZ_SEEDS)
	$(FUZZ_ASAN) $(FUZZ_BIN) -merge=1 -use_counters=0 $(FUZZ_COMMON) $(FUZZ_SEEDS) $(FUZZ_CORPUS)
	@n=$$(find $(FUZZ_SEEDS) -type f | wc -l); kb=$$(( $$(find $(FUZZ_SEEDS) -type f -exec cat {} + | wc -c) / 1024 )); \
	echo "fuzz-merge: $(FUZZ_SEEDS) now holds $$n files, $$kb KB"; \
	if [ $$n -ge 100 ] || [ $$kb -ge 200 ]; then \
	    echo "warning: committed corpus over 100 files / 200 KB; prune it before committing"; fi

fuzz-seeds: $(FUZZ_GEN)
	@mkdir -p $(FUZZ_SEEDS)
	rm -f $(FUZZ_SEEDS)/seed-*.axc
	$(FUZZ_GEN) $(FUZZ_SEEDS)
