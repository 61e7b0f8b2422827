/* host_main.c — the firmware example's pipeline on the host, for comparing
   checksums with the device run: host_pipeline CAMERA.axc */
#include <stdio.h>

#include "pipeline.h"

int main(int argc, char **argv)
{
    static unsigned char buf[65536];
    pipeline_result r;
    size_t size;
    FILE *f;
    if (argc != 2) {
        fprintf(stderr, "usage: %s CAMERA.axc\n", argv[0]);
        return 2;
    }
    f = fopen(argv[1], "rb");
    if (!f) {
        perror(argv[1]);
        return 1;
    }
    size = fread(buf, 1, sizeof buf, f);
    fclose(f);
    pipeline_run(buf, size, &r);
    if (r.error) {
        printf("host: %s failed: %d\n", r.step, r.error);
        return 1;
    }
    printf("mesh %08lx view %08lx\n", (unsigned long)r.mesh_crc, (unsigned long)r.view_crc);
    return 0;
}
