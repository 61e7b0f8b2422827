/* Hosted helpers: read a parameter file, write one (axc_write_file,
   atomic_write.c). AXC_E_IO leaves the cause in errno. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "axcam.h"
#include "../internal.h"
#include "../param_format.h"

int axc_params_read_file(axc_params *params, const char *path)
{
    if (!params || !path) return AXC_E_ARGUMENT;
    FILE *fp = fopen(path, "rb");
    if (!fp) return AXC_E_IO;
    /* One byte more than the largest valid file, so oversize is detected. */
    unsigned char *buf = (unsigned char *)malloc(AXC_FILE_MAX_SIZE + 1);
    if (!buf) { fclose(fp); return AXC_E_IO; }
    const size_t n = fread(buf, 1, AXC_FILE_MAX_SIZE + 1, fp);
    const int failed = ferror(fp);
    fclose(fp);
    /* What the file is before how long it is: a map file or a JSON text is
       not a parameter file, whatever its size. */
    int err = failed ? AXC_E_IO
            : n >= sizeof axc__magic && memcmp(buf, axc__magic, sizeof axc__magic) ? AXC_E_BAD_MAGIC
            : n > AXC_FILE_MAX_SIZE ? AXC_E_OVERSIZED
            : axc_params_decode(params, buf, n);
    free(buf);
    return err;
}

int axc_params_write_file(const axc_params *params, const char *path)
{
    if (!params || !path) return AXC_E_ARGUMENT;
    const size_t size = axc_params_encoded_size(params);
    unsigned char buf[AXC_FILE_MAX_SIZE];
    int err = axc_params_encode(params, buf, sizeof buf, 0);
    if (err) return err;
    return axc_write_file(path, buf, size);
}
