/* Hosted helper shared by the file writers: atomic replacement of a file. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "../internal.h"

int axc__write_file_atomic(const char *path, const void *data, size_t size)
{
    const unsigned char *buf = (const unsigned char *)data;
    const size_t len = strlen(path);
    char *tmp = (char *)malloc(len + 16);
    if (!tmp) return AXC_E_IO;
    memcpy(tmp, path, len);
    memcpy(tmp + len, ".tmp-XXXXXX", 12);
    /* Same folder as the target, so the rename below cannot cross devices. */
    const int fd = mkstemp(tmp);
    if (fd < 0) { free(tmp); return AXC_E_IO; }
    size_t done = 0;
    while (done < size) {
        const ssize_t w = write(fd, buf + done, size - done);
        if (w <= 0) break;
        done += (size_t)w;
    }
    /* Data reaches the disk before the name points at it. */
    const int ok = done == size && fsync(fd) == 0;
    if (close(fd) != 0 || !ok || rename(tmp, path) != 0) {
        unlink(tmp);
        free(tmp);
        return AXC_E_IO;
    }
    free(tmp);
    return AXC_OK;
}
