/* main.c — bare-metal firmware for the emulated mps2-an386 board
   (Cortex-M4F): the camera's parameter file is linked into flash
   (camera_axc_start/end, from objcopy), the pipeline runs from static
   buffers, and the result is printed over semihosting. */
#include <stdio.h>

#include "pipeline.h"

extern const unsigned char camera_axc_start[], camera_axc_end[];
/* from the linker script: end of code+rodata in flash, RAM use */
extern const unsigned char __etext[], __data_start__[], __data_end__[], __bss_start__[], __bss_end__[];

int main(void)
{
    pipeline_result r;
    const size_t size = (size_t)(camera_axc_end - camera_axc_start);
    pipeline_run(camera_axc_start, size, &r);
    if (r.error) {
        printf("firmware: %s failed: %d\n", r.step, r.error);
        return 1;
    }
    printf("mesh %08lx view %08lx\n", (unsigned long)r.mesh_crc, (unsigned long)r.view_crc);
    printf("firmware: parameter file %u B in flash, mesh %lu B, pipeline static buffers %lu B\n",
           (unsigned)size, (unsigned long)r.mesh_bytes, (unsigned long)r.static_bytes);
    printf("firmware: flash (code + rodata + data init) %lu B, RAM (data + bss) %lu B\n",
           (unsigned long)((size_t)__etext + (size_t)(__data_end__ - __data_start__)),
           (unsigned long)((size_t)(__data_end__ - __data_start__) + (size_t)(__bss_end__ - __bss_start__)));
    return 0;
}
