# examples/firmware-m4/firmware.mk — the bare-metal firmware example, run by
# `make cross` (included by the top-level Makefile after tools/cross/cross.mk,
# whose M4_* variables it uses).
#
#   make firmware-m4   build the firmware, run it on qemu mps2-an386, run the
#                      same pipeline on the host, and compare the checksums
#
# The parameter file linked into flash is the example camera that
# `make example` writes (OCamCalib's Fisheye2 calibration, 748x480).

FW_DIR     := examples/firmware-m4
FW_OUT     := $(CROSS_BUILD)/firmware-m4
FW_CAMERA  := $(BUILD)/examples/ocamcalib_fisheye2.axc
FW_ELF     := $(FW_OUT)/firmware.elf
FW_HOST    := $(FW_OUT)/host_pipeline
M4_OBJCOPY ?= arm-none-eabi-objcopy
# The tests' link flags without the float printf (the firmware prints integers).
FW_LDFLAGS  = $(filter-out -u _printf_float,$(M4_LDFLAGS))

.PHONY: firmware-m4
cross: firmware-m4

$(FW_CAMERA): example

# The parameter file as an object in flash (.rodata), with plain symbol names.
$(FW_OUT)/camera_axc.o: $(FW_CAMERA)
	@mkdir -p $(@D)
	cp $< $(FW_OUT)/camera.axc
	cd $(FW_OUT) && $(M4_OBJCOPY) -I binary -O elf32-littlearm -B arm \
	    --rename-section .data=.rodata,alloc,load,readonly,data,contents \
	    --redefine-sym _binary_camera_axc_start=camera_axc_start \
	    --redefine-sym _binary_camera_axc_end=camera_axc_end \
	    --strip-symbol _binary_camera_axc_size camera.axc camera_axc.o

$(FW_OUT)/%.o: $(FW_DIR)/%.c $(FW_DIR)/pipeline.h include/axcam.h include/axcam_map.h
	@mkdir -p $(@D)
	$(M4_CC) $(M4_CFLAGS) -c $< -o $@

$(FW_ELF): $(FW_OUT)/main.o $(FW_OUT)/pipeline.o $(FW_OUT)/camera_axc.o $(M4_DIR)/obj/shim/startup.o $(M4_LIB)
	$(M4_CC) $(FW_LDFLAGS) -Wl,-Map,$(FW_OUT)/firmware.map -o $@ $^ -lm

$(FW_HOST): $(FW_DIR)/host_main.c $(FW_DIR)/pipeline.c $(FW_DIR)/pipeline.h $(STATIC_LIB)
	@mkdir -p $(@D)
	$(CC) $(APP_CFLAGS) -I$(FW_DIR) $(FW_DIR)/host_main.c $(FW_DIR)/pipeline.c $(STATIC_LIB) -lm -o $@

firmware-m4: $(FW_ELF) $(FW_HOST) $(FW_CAMERA)
	@timeout $(CROSS_TIMEOUT) $(QEMU_SYSTEM_ARM) -M mps2-an386 -nographic -monitor none -serial none \
	    -semihosting-config enable=on$(,)target=native -kernel $(FW_ELF) < /dev/null > $(FW_OUT)/device.log 2>&1 || \
	    { cat $(FW_OUT)/device.log; echo "firmware-m4: FAIL (device run)"; exit 1; }
	@$(FW_HOST) $(FW_CAMERA) > $(FW_OUT)/host.log || { cat $(FW_OUT)/host.log; echo "firmware-m4: FAIL (host run)"; exit 1; }
	@cat $(FW_OUT)/device.log
	@$(M4_SIZE) $(FW_ELF) | sed 's/^/firmware-m4: /'
	@awk -f $(FW_DIR)/flash-use.awk $(FW_OUT)/firmware.map | sort -k2 -n -r | \
	    awk '{ printf "firmware-m4: flash from %-18s %6d B\n", $$1, $$2 }'
	@dev=$$(grep '^mesh ' $(FW_OUT)/device.log); host=$$(cat $(FW_OUT)/host.log); \
	if [ "$$dev" = "$$host" ]; then echo "firmware-m4: PASS, device and host agree ($$host)"; \
	else echo "firmware-m4: FAIL, device '$$dev' vs host '$$host'"; exit 1; fi
