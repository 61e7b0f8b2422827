# tools/fuzz/fuzz.mk — libFuzzer on the parameter-file loader; included by the
# top Makefile (which defines CORE_SRC).
#
#   make fuzz                  build, then fuzz for FUZZ_SECONDS (default 60)
#   make fuzz FUZZ_SECONDS=600 FUZZ_FLAGS='-jobs=2 -workers=2'
#   make fuzz-regress          run the fuzz target once over tools/fuzz/corpus/
#                              (no fuzzing; a quick check for CI)
#   make fuzz-merge            fold inputs of the working corpus that add new
#                              edges (-use_counters=0 keeps the set small) into
#                              tools/fuzz/corpus/; commit them by hand, keep it
#                              under 100 files / 200 KB
#   make fuzz-seeds            regenerate the seed-*.axc files of tools/fuzz/corpus/
#                              with make_corpus (fixtures + hand-made edge cases)
#
# The committed seeds (tools/fuzz/corpus/) and freshly generated seeds
# (build/fuzz/seeds/) are copied into the working corpus build/fuzz/corpus/,
# which accumulates across runs; crashes go to build/fuzz/artifacts/.
# Reproduce one with:  build/fuzz/fuzz_param_file build/fuzz/artifacts/crash-...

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
FUZZ_HEADERS  := include/axcam.h $(wildcard src/*.h)
FUZZ_COMMON   := -rss_limit_mb=2048 -max_len=4096
FUZZ_ASAN     := ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:allocator_may_return_null=0 \
                 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1

.PHONY: fuzz fuzz-bin fuzz-regress fuzz-merge fuzz-seeds

fuzz-bin: $(FUZZ_BIN) $(FUZZ_GEN)

$(FUZZ_BIN): tools/fuzz/fuzz_param_file.c $(FUZZ_CORE_SRC) $(FUZZ_HEADERS) tools/fuzz/fuzz.mk
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_DEFS) tools/fuzz/fuzz_param_file.c $(FUZZ_CORE_SRC) -lm -o $@

$(FUZZ_GEN): tools/fuzz/make_corpus.c tests/support/fixtures.c tests/support/fixtures.h \
             $(FUZZ_CORE_SRC) $(FUZZ_HEADERS) tools/fuzz/fuzz.mk
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_GEN_CFLAGS) tools/fuzz/make_corpus.c tests/support/fixtures.c \
	    $(FUZZ_CORE_SRC) -lm -o $@

fuzz: $(FUZZ_BIN) $(FUZZ_GEN)
	@mkdir -p $(FUZZ_CORPUS) $(FUZZ_DIR)/seeds $(FUZZ_DIR)/artifacts
	@$(FUZZ_GEN) $(FUZZ_DIR)/seeds > $(FUZZ_DIR)/seeds.log || \
	    { cat $(FUZZ_DIR)/seeds.log; echo "warning: make_corpus: seeds with unexpected results (see above)"; }
	@cp $(FUZZ_DIR)/seeds/* $(FUZZ_CORPUS)/
	@if [ -n "$$(ls -A $(FUZZ_SEEDS) 2>/dev/null)" ]; then cp $(FUZZ_SEEDS)/* $(FUZZ_CORPUS)/; fi
	$(FUZZ_ASAN) $(FUZZ_BIN) -max_total_time=$(FUZZ_SECONDS) $(FUZZ_COMMON) -dict=$(FUZZ_DICT) \
	    -artifact_prefix=$(FUZZ_DIR)/artifacts/ -print_final_stats=1 $(FUZZ_FLAGS) $(FUZZ_CORPUS)

fuzz-regress: $(FUZZ_BIN)
	@files=$$(find $(FUZZ_SEEDS) -type f ! -name '.*' | sort); \
	if [ -z "$$files" ]; then echo "fuzz-regress: $(FUZZ_SEEDS) is empty"; exit 1; fi; \
	$(FUZZ_ASAN) $(FUZZ_BIN) $(FUZZ_COMMON) $$files > $(FUZZ_DIR)/regress.log 2>&1 || \
	    { cat $(FUZZ_DIR)/regress.log; echo "fuzz-regress: FAILED"; exit 1; }; \
	echo "fuzz-regress: $$(echo "$$files" | wc -l) inputs OK"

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
