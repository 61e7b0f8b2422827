/* The one file writer (docs/promises.md, "Writing files" and "All outputs
   or none"): a regular file is replaced atomically, a symbolic link is
   followed and its target replaced, a device or FIFO is written in place, a
   folder is refused. In two phases, so that several files can land
   together: stage (every step that can fail for a regular file) and commit
   (the rename, or the write in place). On failure errno says why. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include "axcam.h"

/* More links than this in a chain is a loop, as the kernel's ELOOP. */
#define MAX_LINK_HOPS 40

struct axc_staged_file {
    char *target;          /* the file replaced or written: path, links followed */
    char *temp;            /* the temporary renamed over it; NULL: written in place */
    unsigned char *bytes;  /* in place: what commit writes */
    size_t size;
    size_t made;           /* length of the shallowest folder created for the
                              temporary (removed again with it); 0: none */
};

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

/* Creates the missing folders of path's folder part, as mkdir -p; returns
   the length of the shallowest one it created (0: none). Failures are left
   to the open that follows, which reports the real cause. */
static size_t make_parents(char *path)
{
    size_t made = 0;
    for (char *p = path; *p; ++p) {
        if (*p != '/' || p == path) continue;
        *p = '\0';
        if (mkdir(path, 0777) == 0 && !made) made = (size_t)(p - path);
        *p = '/';
    }
    return made;
}

/* Removes the folders make_parents created (made: its result), deepest
   first, as long as they are empty: another staged file may still use one.
   errno is kept. */
static void remove_parents(const char *path, size_t made)
{
    if (!made) return;
    const int e = errno;
    char *dir = strdup(path);
    for (char *slash = dir ? strrchr(dir, '/') : NULL; slash && (size_t)(slash - dir) >= made;
         slash = strrchr(dir, '/')) {
        *slash = '\0';
        if (rmdir(dir) != 0) break;
    }
    free(dir);
    errno = e;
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

/* Removes what s left on disk (its temporary, the folders made for it) and
   frees it; errno is kept. */
static void release(axc_staged_file *s, int remove_files)
{
    const int e = errno;
    if (remove_files && s->temp) {
        unlink(s->temp);
        remove_parents(s->target, s->made);
    }
    free(s->temp);
    free(s->bytes);
    free(s->target);
    free(s);
    errno = e;
}

/* A regular file or nothing: the bytes in a temporary beside it, fsync'ed
   (data reaches the disk before a name points at it). old: the file
   replaced (its mode is kept), NULL for a new file. */
static int stage_temporary(axc_staged_file *s, const struct stat *old, const unsigned char *buf, size_t size)
{
    const size_t cap = strlen(s->target) + 40;
    s->temp = (char *)malloc(cap);
    if (!s->temp) return AXC_E_IO;
    if (!old) s->made = make_parents(s->target);
    const int fd = open_temporary(s->target, s->temp, cap);
    if (fd < 0) {
        free(s->temp);
        s->temp = NULL;
        remove_parents(s->target, s->made);
        return AXC_E_IO;
    }
    int ok = (!old || fchmod(fd, old->st_mode & 07777) == 0) && write_all(fd, buf, size) == 0 && fsync(fd) == 0;
    int e = errno;
    if (close(fd) != 0 && ok) ok = 0, e = errno;
    errno = e;
    return ok ? AXC_OK : AXC_E_IO;
}

/* A device or FIFO: nothing is written before commit; the bytes are kept. */
static int stage_in_place(axc_staged_file *s, const unsigned char *buf, size_t size)
{
    s->bytes = (unsigned char *)malloc(size ? size : 1);
    if (!s->bytes) return AXC_E_IO;
    if (size) memcpy(s->bytes, buf, size);
    s->size = size;
    return AXC_OK;
}

int axc_stage_file(axc_staged_file **staged, const char *path, const void *data, size_t size)
{
    if (!staged) return AXC_E_ARGUMENT;
    *staged = NULL;
    if (!path || (!data && size)) return AXC_E_ARGUMENT;
    axc_staged_file *s = (axc_staged_file *)calloc(1, sizeof *s);
    if (!s) return AXC_E_IO;
    s->target = follow_links(path);
    if (!s->target) {
        release(s, 0);
        return AXC_E_IO;
    }
    struct stat st;
    const int exists = stat(s->target, &st) == 0;
    int err;
    if (exists && S_ISDIR(st.st_mode)) {
        errno = EISDIR;
        err = AXC_E_IO;
    } else if (exists && !S_ISREG(st.st_mode)) {
        err = stage_in_place(s, (const unsigned char *)data, size);
    } else {
        err = stage_temporary(s, exists ? &st : NULL, (const unsigned char *)data, size);
    }
    if (err) release(s, 1);
    else *staged = s;
    return err;
}

int axc_commit_file(axc_staged_file *staged)
{
    if (!staged) return AXC_E_ARGUMENT;
    int ok;
    if (staged->temp) {
        ok = rename(staged->temp, staged->target) == 0;
        if (ok) sync_folder(staged->target);
    } else {
        ok = write_in_place(staged->target, staged->bytes, staged->size) == AXC_OK;
    }
    release(staged, !ok);
    return ok ? AXC_OK : AXC_E_IO;
}

void axc_discard_file(axc_staged_file *staged)
{
    if (staged) release(staged, 1);
}

const char *axc_staged_temp_path(const axc_staged_file *staged)
{
    return staged ? staged->temp : NULL;
}

int axc_write_file(const char *path, const void *data, size_t size)
{
    axc_staged_file *s;
    const int err = axc_stage_file(&s, path, data, size);
    return err ? err : axc_commit_file(s);
}
