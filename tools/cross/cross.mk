# tools/cross/cross.mk - cross builds of the Axcam runtime core and its tests.
#
# Included at the end of the top-level Makefile, or used on its own from the
# repository root:
#   make -f tools/cross/cross.mk CORE_SRC=... RUNTIME_TESTS=... TEST_SUPPORT=... cross-test
#
#   make cross       Cortex-M4F  -> build/cortex-m4f/libaxcam.a (+ size report and
#                    checks: no soft double, no libm but sqrtf/fabsf, no heap, no .data)
#                    aarch64     -> build/aarch64/libaxcam.a
#   make cross-test  `cross`, then every RUNTIME_TESTS program on aarch64 Linux
#                    (qemu-aarch64-static, real CMocka) and on a Cortex-M4F
#                    (qemu-system-arm -M mps2-an386, semihosting, CMocka shim
#                    tools/cross/m4/cmocka.h); fails if any test fails.
#
# Inputs (the top-level Makefile defines them; defaults for standalone use):
#   CORE_SRC       embedded-safe runtime sources (src/*.c)
#   RUNTIME_TESTS  CMocka test programs, one main() each
#   TEST_SUPPORT   helpers linked into every test
# Knobs: CROSS_BUILD (output root, default build), CROSS_TIMEOUT (s, per qemu
#   run), M4_FOOTPRINT_SYMS, M4_RUNTIME_SYMS, M4_TEXT_BUDGET, M4_ENFORCE_BUDGET=0,
#   tool names M4_CC, A64_CC, QEMU_AARCH64, QEMU_SYSTEM_ARM, ...

CROSS_DIR := $(patsubst %/,%,$(dir $(lastword $(MAKEFILE_LIST))))
CROSS_MK  := $(CROSS_DIR)/cross.mk

# Standalone (make -f tools/cross/cross.mk): `make` alone means `cross`.
ifeq ($(.DEFAULT_GOAL),)
.DEFAULT_GOAL := cross
endif

CORE_SRC      ?= $(sort $(wildcard src/*.c))
RUNTIME_TESTS ?= $(sort $(filter-out tests/test_hosted_%.c,$(wildcard tests/test_*.c)))
TEST_SUPPORT  ?= $(sort $(wildcard tests/support/*.c))

# ---- tools --------------------------------------------------------------------
M4_CC      ?= arm-none-eabi-gcc
M4_AR      ?= arm-none-eabi-ar
M4_NM      ?= arm-none-eabi-nm
M4_SIZE    ?= arm-none-eabi-size
A64_CC     ?= aarch64-linux-gnu-gcc
A64_AR     ?= aarch64-linux-gnu-ar
QEMU_AARCH64    ?= qemu-aarch64-static
A64_SYSROOT     ?= /usr/aarch64-linux-gnu
QEMU_SYSTEM_ARM ?= qemu-system-arm
CROSS_TIMEOUT   ?= 600
# CMocka for arm64 (libcmocka-dev:arm64): header in /usr/include (shared with
# the host, so only cmocka.h is copied in: never -I/usr/include), library here.
A64_CMOCKA_H      ?= /usr/include/cmocka.h
A64_CMOCKA_LIBDIR ?= /usr/lib/aarch64-linux-gnu

M4_LD      ?= arm-none-eabi-ld
# "model + loader <= 4 KiB .text": measured on what a device firmware links
# when it uses only these functions (axc_model_load: the parameter-file
# decoder and the model construction); a failure when over budget.
# M4_RUNTIME_SYMS: the whole device runtime, reported without a budget.
M4_FOOTPRINT_SYMS ?= axc_model_load
M4_RUNTIME_SYMS   ?= axc_model_load axc_project axc_project_direction axc_unproject
# Each part a firmware may link, reported (no budget): LABEL=SYM,SYM,...
# (underscores in LABEL print as spaces).
M4_PART_SYMS ?= projection=axc_model_load,axc_project,axc_project_direction,axc_unproject \
                ray_table=axc_ray_table_build,axc_ray_table_lookup \
                projection_table=axc_projection_table_build,axc_projection_table_project \
                map_build_(all_views)=axc_view_init,axc_map_build \
                map_file=axc_map_decode \
                remap_(all_formats)=axc_image_init,axc_remap \
                undistort_on_device=axc_model_load,axc_view_init,axc_map_build,axc_image_init,axc_remap
M4_TEXT_BUDGET    ?= 4096
M4_ENFORCE_BUDGET ?= 1

# ---- directories (CROSS_BUILD=/tmp/somewhere keeps trial runs out of build/) -----
CROSS_BUILD ?= build
M4_DIR  := $(CROSS_BUILD)/cortex-m4f
A64_DIR := $(CROSS_BUILD)/aarch64

# ---- flags --------------------------------------------------------------------
M4_ARCH   := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
M4_COMMON := $(M4_ARCH) -Os -fno-math-errno -std=c99 -DAXC_NO_STDIO \
             -ffunction-sections -fdata-sections
CROSS_WARN ?= -Wall -Wextra -Wdouble-promotion
M4_CFLAGS  := $(M4_COMMON) $(CROSS_WARN) -Iinclude
A64_CFLAGS := -O2 -std=c99 -fno-math-errno $(CROSS_WARN) -Iinclude

CROSS_TEST_DEFS := -DAXC_TEST_COARSE=1 -DAXC_TEST_SOURCE_DIR='"$(CURDIR)/tests"'
CROSS_TEST_WARN ?= -Wall -Wextra -Wno-unused-parameter
# The shim directory comes first so <cmocka.h> is the shim.
M4_TEST_CFLAGS  := $(M4_COMMON) -g $(CROSS_TEST_WARN) $(CROSS_TEST_DEFS) \
                   -I$(CROSS_DIR)/m4 -Itests -Iinclude
M4_LDFLAGS      := $(M4_ARCH) -T $(CROSS_DIR)/m4/mps2-an386.ld \
                   --specs=nano.specs --specs=rdimon.specs -u _printf_float \
                   -Wl,--gc-sections
A64_TEST_CFLAGS := -O2 -std=c99 -fno-math-errno -g $(CROSS_TEST_WARN) $(CROSS_TEST_DEFS) \
                   -I$(A64_DIR)/cmocka-include -Itests -Iinclude
A64_LDLIBS      := -L$(A64_CMOCKA_LIBDIR) -lcmocka -lm

M4_LIBM = $(shell $(M4_CC) $(M4_ARCH) -print-file-name=libm.a)

# ---- objects ------------------------------------------------------------------
cross_obj = $(foreach s,$(2),$(1)/$(basename $(notdir $(s))).o)

M4_CORE_OBJ  := $(call cross_obj,$(M4_DIR)/obj/core,$(CORE_SRC))
A64_CORE_OBJ := $(call cross_obj,$(A64_DIR)/obj/core,$(CORE_SRC))
M4_SUPP_OBJ  := $(call cross_obj,$(M4_DIR)/obj/support,$(TEST_SUPPORT))
A64_SUPP_OBJ := $(call cross_obj,$(A64_DIR)/obj/support,$(TEST_SUPPORT))
M4_SHIM_OBJ  := $(M4_DIR)/obj/shim/cmocka.o $(M4_DIR)/obj/shim/startup.o

M4_LIB  := $(M4_DIR)/libaxcam.a
A64_LIB := $(A64_DIR)/libaxcam.a

CROSS_TEST_NAMES := $(basename $(notdir $(RUNTIME_TESTS)))
M4_TEST_ELF  := $(patsubst %,$(M4_DIR)/tests/%.elf,$(CROSS_TEST_NAMES))
A64_TEST_BIN := $(patsubst %,$(A64_DIR)/tests/%,$(CROSS_TEST_NAMES))

# Objects are named by file name: two sources of one list with the same name
# would collide.
cross_dups = $(strip $(foreach n,$(sort $(notdir $(1))),$(if $(filter-out 1,$(words $(filter %/$(n) $(n),$(1)))),$(n))))
ifneq ($(call cross_dups,$(CORE_SRC))$(call cross_dups,$(TEST_SUPPORT))$(call cross_dups,$(RUNTIME_TESTS)),)
$(error cross.mk: duplicate source file names: $(call cross_dups,$(CORE_SRC) $(TEST_SUPPORT) $(RUNTIME_TESTS)))
endif

# $(call cross_compile,OBJECT,SOURCE,COMPILER-VAR,FLAGS-VAR[,EXTRA-PREREQS])
define cross_compile
$(1): $(2) $(CROSS_MK) $(5)
	@mkdir -p $$(@D)
	$$($(3)) $$($(4)) -MMD -MP -c $$< -o $$@
endef

$(foreach s,$(CORE_SRC),$(eval $(call cross_compile,$(call cross_obj,$(M4_DIR)/obj/core,$(s)),$(s),M4_CC,M4_CFLAGS)))
$(foreach s,$(CORE_SRC),$(eval $(call cross_compile,$(call cross_obj,$(A64_DIR)/obj/core,$(s)),$(s),A64_CC,A64_CFLAGS)))
$(foreach s,$(TEST_SUPPORT),$(eval $(call cross_compile,$(call cross_obj,$(M4_DIR)/obj/support,$(s)),$(s),M4_CC,M4_TEST_CFLAGS)))
$(foreach s,$(TEST_SUPPORT),$(eval $(call cross_compile,$(call cross_obj,$(A64_DIR)/obj/support,$(s)),$(s),A64_CC,A64_TEST_CFLAGS,$(A64_DIR)/cmocka-include/cmocka.h)))
$(foreach s,$(RUNTIME_TESTS),$(eval $(call cross_compile,$(call cross_obj,$(M4_DIR)/obj/tests,$(s)),$(s),M4_CC,M4_TEST_CFLAGS)))
$(foreach s,$(RUNTIME_TESTS),$(eval $(call cross_compile,$(call cross_obj,$(A64_DIR)/obj/tests,$(s)),$(s),A64_CC,A64_TEST_CFLAGS,$(A64_DIR)/cmocka-include/cmocka.h)))
$(eval $(call cross_compile,$(M4_DIR)/obj/shim/cmocka.o,$(CROSS_DIR)/m4/cmocka.c,M4_CC,M4_TEST_CFLAGS))
$(eval $(call cross_compile,$(M4_DIR)/obj/shim/startup.o,$(CROSS_DIR)/m4/startup.S,M4_CC,M4_TEST_CFLAGS))

-include $(wildcard $(M4_DIR)/obj/*/*.d $(A64_DIR)/obj/*/*.d)

# ---- targets ------------------------------------------------------------------
.PHONY: cross cross-m4 cross-aarch64 cross-check-m4 cross-test cross-test-m4 cross-test-aarch64

cross: cross-m4 cross-aarch64 cross-check-m4

cross-m4: $(M4_LIB)
cross-aarch64: $(A64_LIB)

$(M4_LIB): $(M4_CORE_OBJ)
	@mkdir -p $(@D)
	@rm -f $@
	$(M4_AR) rcs $@ $^

$(A64_LIB): $(A64_CORE_OBJ)
	@mkdir -p $(@D)
	@rm -f $@
	$(A64_AR) rcs $@ $^

cross-check-m4: $(M4_LIB) $(CROSS_DIR)/check-m4-objects.sh
	@NM=$(M4_NM) SIZE=$(M4_SIZE) LD=$(M4_LD) sh $(CROSS_DIR)/check-m4-objects.sh \
	    -m '$(M4_LIBM)' $(foreach p,$(M4_PART_SYMS),-K '$(p)') -k '$(M4_FOOTPRINT_SYMS)' -b $(M4_TEXT_BUDGET) \
	    $(if $(filter 1,$(M4_ENFORCE_BUDGET)),-B) \
	    $(M4_CORE_OBJ)

$(A64_DIR)/cmocka-include/cmocka.h: $(A64_CMOCKA_H)
	@mkdir -p $(@D)
	cp $< $@

# ---- test programs ------------------------------------------------------------
$(M4_TEST_ELF): $(M4_DIR)/tests/%.elf: $(M4_DIR)/obj/tests/%.o $(M4_SUPP_OBJ) $(M4_SHIM_OBJ) $(M4_LIB) \
                $(CROSS_DIR)/m4/mps2-an386.ld
	@mkdir -p $(@D)
	$(M4_CC) $(M4_LDFLAGS) -Wl,-Map,$(@:.elf=.map) -o $@ \
	    $< $(M4_SUPP_OBJ) $(M4_SHIM_OBJ) $(M4_LIB) -lm

$(A64_TEST_BIN): $(A64_DIR)/tests/%: $(A64_DIR)/obj/tests/%.o $(A64_SUPP_OBJ) $(A64_LIB)
	@mkdir -p $(@D)
	$(A64_CC) -o $@ $< $(A64_SUPP_OBJ) $(A64_LIB) $(A64_LDLIBS)

# ---- running them -------------------------------------------------------------
# One phony target per program (parallel under -j); output goes to a log that
# is printed whole when the program ends, so parallel runs do not interleave.
# $(call cross_run,LABEL,LOG,COMMAND)
cross_run = log=$(2); mkdir -p $$(dirname $$log); \
	timeout $(CROSS_TIMEOUT) $(3) < /dev/null > $$log 2>&1; rc=$$?; \
	echo "==== $(1)"; cat $$log; \
	if [ $$rc -eq 0 ]; then echo "==== $(1): PASS"; \
	elif [ $$rc -eq 124 ]; then echo "==== $(1): TIMEOUT after $(CROSS_TIMEOUT) s"; \
	else echo "==== $(1): FAIL (exit status $$rc)"; fi; \
	exit $$rc

M4_RUNS  := $(patsubst %,cross-run-m4/%,$(CROSS_TEST_NAMES))
A64_RUNS := $(patsubst %,cross-run-aarch64/%,$(CROSS_TEST_NAMES))
.PHONY: $(M4_RUNS) $(A64_RUNS)

$(M4_RUNS): cross-run-m4/%: $(M4_DIR)/tests/%.elf
	@$(call cross_run,cortex-m4f $*,$(M4_DIR)/tests/$*.log,$(QEMU_SYSTEM_ARM) -M mps2-an386 -nographic -monitor none -serial none -semihosting-config enable=on$(,)target=native -kernel $<)

$(A64_RUNS): cross-run-aarch64/%: $(A64_DIR)/tests/%
	@$(call cross_run,aarch64 $*,$(A64_DIR)/tests/$*.log,$(QEMU_AARCH64) -L $(A64_SYSROOT) $<)

, := ,

cross-test-m4: $(M4_RUNS)
cross-test-aarch64: $(A64_RUNS)
cross-test: cross cross-test-m4 cross-test-aarch64
	@echo "cross-test: $(words $(CROSS_TEST_NAMES)) program(s) passed on cortex-m4f and aarch64"
