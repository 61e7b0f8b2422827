/* Hosted helper shared by the file writers (docs/promises.md, "Writing
   files"): a regular file is replaced atomically, a symbolic link is followed
   and its target replaced, a device or FIFO is written in place, a folder is
   refused. On failure errno says why. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include "../internal.h"

/* More links than this in a chain is a loop, as the kernel's ELOOP. */
#define MAX_LINK_HOPS 40

/* Length of path's folder part including its last '/'; 0: no folder. */
static size_t folder_length(const char *path)
{
    const char *slash = strrchr(path, '/');
    return slash ? (size_t)(slash - path) + 1 : 0;
}

/* path with its symbolic links followed: the file the writer must replace
   (for a dangling link, the file it names). Heap string; NULL with errno. */
static char *follow_links(const char *path)
{
    char *cur = strdup(path);
    for (int hops = 0; cur; ++hops) {
        struct stat st;
        if (lstat(cur, &st) != 0 || !S_ISLNK(st.st_mode)) return cur;
        const size_t cap = st.st_size > 0 ? (size_t)st.st_size + 1 : 4096;
        const size_t keep = folder_length(cur);
        char *next = (char *)malloc(keep + cap);
        const ssize_t n = next ? readlink(cur, next + keep, cap) : -1;
        const int failed = hops == MAX_LINK_HOPS || n < 0 || (size_t)n >= cap;
        if (failed) {
            const int e = hops == MAX_LINK_HOPS ? ELOOP : n < 0 ? errno : ENAMETOOLONG;
            free(next);
            free(cur);
            errno = e;
            return NULL;
        }
        next[keep + (size_t)n] = '\0';
        /* A relative target is relative to the link's folder. */
        if (next[keep] == '/') memmove(next, next + keep, (size_t)n + 1);
        else memcpy(next, cur, keep);
        free(cur);
        cur = next;
    }
    return NULL;
}

/* 0, or -1 with errno. */
static int write_all(int fd, const unsigned char *buf, size_t size)
{
    size_t done = 0;
    while (done < size) {
        const ssize_t w = write(fd, buf + done, size - done);
        if (w < 0 && errno == EINTR) continue;
        if (w < 0) return -1;
        if (w == 0) { errno = EIO; return -1; }
        done += (size_t)w;
    }
    return 0;
}

/* A device or FIFO: it stays what it is; the bytes go to it. */
static int write_in_place(const char *path, const unsigned char *buf, size_t size)
{
    const int fd = open(path, O_WRONLY | O_TRUNC | O_CLOEXEC);
    if (fd < 0) return AXC_E_IO;
    const int failed = write_all(fd, buf, size) != 0;
    const int e = errno;
    if (close(fd) != 0 && !failed) return AXC_E_IO;
    errno = e;
    return failed ? AXC_E_IO : AXC_OK;
}

/* Creates the missing folders of path's folder part, as mkdir -p. Failures
   are left to the open that follows, which reports the real cause. */
static void make_parents(char *path)
{
    for (char *p = path; *p; ++p) {
        if (*p != '/' || p == path) continue;
        *p = '\0';
        (void)mkdir(path, 0777);
        *p = '/';
    }
}

/* Opens a new temporary file beside path (same folder, so rename cannot
   cross file systems); its name goes to tmp. Mode 0666 & ~umask as any new
   file. -1 with errno on failure. */
static int open_temporary(const char *path, char *tmp, size_t cap)
{
    static unsigned counter;
    for (int attempt = 0; attempt < 100; ++attempt) {
        snprintf(tmp, cap, "%s.tmp-%ld-%u", path, (long)getpid(), counter++);
        const int fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd >= 0 || errno != EEXIST) return fd;
    }
    return -1;
}

/* Makes a rename durable; a file system that cannot fsync a folder is not
   an error. */
static void sync_folder(const char *path)
{
    const size_t n = folder_length(path);
    char *dir = (char *)malloc(n + 2);
    if (!dir) return;
    if (n) memcpy(dir, path, n);
    else dir[0] = '.';
    dir[n ? n : 1] = '\0';
    const int e = errno;
    const int fd = open(dir, O_RDONLY | O_CLOEXEC);
    if (fd >= 0) {
        (void)fsync(fd);
        close(fd);
    }
    errno = e;
    free(dir);
}

/* A regular file or nothing: temporary, fsync, rename, fsync the folder.
   old: the file replaced (its mode is kept), NULL for a new file. */
static int replace_atomically(char *path, const struct stat *old, const unsigned char *buf, size_t size)
{
    const size_t cap = strlen(path) + 40;
    char *tmp = (char *)malloc(cap);
    if (!tmp) return AXC_E_IO;
    if (!old) make_parents(path);
    const int fd = open_temporary(path, tmp, cap);
    if (fd < 0) {
        const int e = errno;
        free(tmp);
        errno = e;
        return AXC_E_IO;
    }
    /* Data reaches the disk before the name points at it. */
    int ok = (!old || fchmod(fd, old->st_mode & 07777) == 0) && write_all(fd, buf, size) == 0 && fsync(fd) == 0;
    int e = errno;
    if (close(fd) != 0 && ok) ok = 0, e = errno;
    if (ok && rename(tmp, path) != 0) ok = 0, e = errno;
    if (ok) sync_folder(path);
    else unlink(tmp);
    free(tmp);
    errno = e;
    return ok ? AXC_OK : AXC_E_IO;
}

int axc__write_file_atomic(const char *path, const void *data, size_t size)
{
    const unsigned char *buf = (const unsigned char *)data;
    char *target = follow_links(path);
    if (!target) return AXC_E_IO;
    struct stat st;
    const int exists = stat(target, &st) == 0;
    int err;
    if (exists && S_ISDIR(st.st_mode)) {
        errno = EISDIR;
        err = AXC_E_IO;
    } else if (exists && !S_ISREG(st.st_mode)) {
        err = write_in_place(target, buf, size);
    } else {
        err = replace_atomically(target, exists ? &st : NULL, buf, size);
    }
    const int e = errno;
    free(target);
    errno = e;
    return err;
}
