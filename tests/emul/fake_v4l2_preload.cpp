// fake_v4l2_preload.cpp — the LD_PRELOAD shim of libaxcam_fake_rig.so: the
// program's open/close/ioctl/mmap/munmap/poll (and syscall(), which libv4l2
// uses) reach the emulated cameras of fake_v4l2.cpp when they name a
// configured camera path or a handle the fake opened; everything else goes
// to the next definition (libc) untouched.
//
// munmap is interposed only to tell the fake that a buffer mapping is gone
// (mmap of a buffer is a real mapping of a memfd). poll is interposed for
// the V4L2 answers an eventfd cannot give (POLLERR when not streaming or
// after an unplug); select and epoll see the plain eventfd.

// The fortified inline wrappers of open and poll would clash with the
// definitions here; the __*_chk and __open_2 entry points are defined below.
#undef _FORTIFY_SOURCE

#include "fake_v4l2_internal.hpp"

#include <dlfcn.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdarg>

using namespace fake_rig;

namespace {

// Set once the library's constructors have run: before that the C++ state of
// the fake (its configuration, its tables) may not exist yet.
std::atomic<bool> ready{false};

__attribute__((constructor)) void mark_ready() { ready = true; }

// Whether a call should be looked at by the fake: not before the library is
// initialised, and never from inside the fake itself.
bool intercepting() { return ready.load(std::memory_order_acquire) && !fake_v4l2_reentered(); }

// dlsym may allocate; a call reaching the shim while it resolves must not
// resolve again (it gets ENOSYS: in practice libc never does this).
thread_local bool resolving = false;

template <class Fn>
Fn next_fn(std::atomic<Fn>& slot, const char* name)
{
    Fn f = slot.load(std::memory_order_acquire);
    if (f || resolving) return f;
    resolving = true;
    f = reinterpret_cast<Fn>(dlsym(RTLD_NEXT, name));
    resolving = false;
    slot.store(f, std::memory_order_release);
    return f;
}

#define NEXT(name, type)                                    \
    static std::atomic<type> next_##name##_slot{nullptr}; \
    const type next_##name = next_fn(next_##name##_slot, #name)

using open_fn = int (*)(const char*, int, ...);
using openat_fn = int (*)(int, const char*, int, ...);
using open2_fn = int (*)(const char*, int);
using openat2_fn = int (*)(int, const char*, int);
using close_fn = int (*)(int);
using ioctl_fn = int (*)(int, unsigned long, ...);
using mmap_fn = void* (*)(void*, size_t, int, int, int, off_t);
using munmap_fn = int (*)(void*, size_t);
using poll_fn = int (*)(struct pollfd*, nfds_t, int);
using poll_chk_fn = int (*)(struct pollfd*, nfds_t, int, size_t);
using syscall_fn = long (*)(long, ...);

int no_next()
{
    errno = ENOSYS;
    return -1;
}

// The mode argument open() takes with O_CREAT or O_TMPFILE.
bool takes_mode(int flags) { return (flags & O_CREAT) || (flags & O_TMPFILE) == O_TMPFILE; }

// A path the fake answers (relative paths with a directory fd never are).
bool fake_path(int dirfd, const char* path)
{
    return intercepting() && path && (dirfd == AT_FDCWD || path[0] == '/') && fake_v4l2_owns_path(path);
}

bool fake_fd(int fd) { return intercepting() && fd >= 0 && fake_v4l2_owns_fd(fd); }

}  // namespace

// --- open ----------------------------------------------------------------

extern "C" int open(const char* path, int flags, ...)
{
    mode_t mode = 0;
    if (takes_mode(flags)) {
        va_list ap;
        va_start(ap, flags);
        mode = mode_t(va_arg(ap, unsigned));
        va_end(ap);
    }
    if (fake_path(AT_FDCWD, path)) return fake_v4l2_open(path, flags);
    NEXT(open, open_fn);
    return next_open ? next_open(path, flags, mode) : no_next();
}

extern "C" int open64(const char* path, int flags, ...)
{
    mode_t mode = 0;
    if (takes_mode(flags)) {
        va_list ap;
        va_start(ap, flags);
        mode = mode_t(va_arg(ap, unsigned));
        va_end(ap);
    }
    if (fake_path(AT_FDCWD, path)) return fake_v4l2_open(path, flags);
    NEXT(open64, open_fn);
    return next_open64 ? next_open64(path, flags, mode) : no_next();
}

extern "C" int openat(int dirfd, const char* path, int flags, ...)
{
    mode_t mode = 0;
    if (takes_mode(flags)) {
        va_list ap;
        va_start(ap, flags);
        mode = mode_t(va_arg(ap, unsigned));
        va_end(ap);
    }
    if (fake_path(dirfd, path)) return fake_v4l2_open(path, flags);
    NEXT(openat, openat_fn);
    return next_openat ? next_openat(dirfd, path, flags, mode) : no_next();
}

extern "C" int openat64(int dirfd, const char* path, int flags, ...)
{
    mode_t mode = 0;
    if (takes_mode(flags)) {
        va_list ap;
        va_start(ap, flags);
        mode = mode_t(va_arg(ap, unsigned));
        va_end(ap);
    }
    if (fake_path(dirfd, path)) return fake_v4l2_open(path, flags);
    NEXT(openat64, openat_fn);
    return next_openat64 ? next_openat64(dirfd, path, flags, mode) : no_next();
}

// What fortified programs call when the flags are not a constant.
extern "C" int __open_2(const char* path, int flags)
{
    if (fake_path(AT_FDCWD, path)) return fake_v4l2_open(path, flags);
    NEXT(__open_2, open2_fn);
    return next___open_2 ? next___open_2(path, flags) : no_next();
}

extern "C" int __open64_2(const char* path, int flags)
{
    if (fake_path(AT_FDCWD, path)) return fake_v4l2_open(path, flags);
    NEXT(__open64_2, open2_fn);
    return next___open64_2 ? next___open64_2(path, flags) : no_next();
}

extern "C" int __openat_2(int dirfd, const char* path, int flags)
{
    if (fake_path(dirfd, path)) return fake_v4l2_open(path, flags);
    NEXT(__openat_2, openat2_fn);
    return next___openat_2 ? next___openat_2(dirfd, path, flags) : no_next();
}

extern "C" int __openat64_2(int dirfd, const char* path, int flags)
{
    if (fake_path(dirfd, path)) return fake_v4l2_open(path, flags);
    NEXT(__openat64_2, openat2_fn);
    return next___openat64_2 ? next___openat64_2(dirfd, path, flags) : no_next();
}

// --- close, ioctl ----------------------------------------------------------

extern "C" int close(int fd)
{
    if (fake_fd(fd)) return fake_v4l2_close(fd);
    NEXT(close, close_fn);
    return next_close ? next_close(fd) : no_next();
}

extern "C" int ioctl(int fd, unsigned long request, ...) noexcept
{
    va_list ap;
    va_start(ap, request);
    void* arg = va_arg(ap, void*);
    va_end(ap);
    if (fake_fd(fd)) return fake_v4l2_ioctl(fd, request, arg);
    NEXT(ioctl, ioctl_fn);
    return next_ioctl ? next_ioctl(fd, request, arg) : no_next();
}

// --- mmap, munmap ----------------------------------------------------------

extern "C" void* mmap(void* addr, size_t length, int prot, int flags, int fd, off_t offset) noexcept
{
    if (!(flags & MAP_ANONYMOUS) && fake_fd(fd)) return fake_v4l2_mmap(addr, length, prot, flags, fd, offset);
    NEXT(mmap, mmap_fn);
    if (!next_mmap) {
        errno = ENOSYS;
        return MAP_FAILED;
    }
    return next_mmap(addr, length, prot, flags, fd, offset);
}

extern "C" void* mmap64(void* addr, size_t length, int prot, int flags, int fd, off64_t offset) noexcept
{
    if (!(flags & MAP_ANONYMOUS) && fake_fd(fd)) return fake_v4l2_mmap(addr, length, prot, flags, fd, off_t(offset));
    NEXT(mmap64, mmap_fn);
    if (!next_mmap64) {
        errno = ENOSYS;
        return MAP_FAILED;
    }
    return next_mmap64(addr, length, prot, flags, fd, off_t(offset));
}

extern "C" int munmap(void* addr, size_t length) noexcept
{
    if (intercepting() && fake_v4l2_has_mappings()) return fake_v4l2_munmap(addr, length);
    NEXT(munmap, munmap_fn);
    return next_munmap ? next_munmap(addr, length) : no_next();
}

// --- poll ----------------------------------------------------------------

namespace {

bool any_fake_fd(const struct pollfd* fds, nfds_t nfds)
{
    if (!intercepting()) return false;
    for (nfds_t i = 0; i < nfds; ++i)
        if (fds[i].fd >= 0 && fake_v4l2_owns_fd(fds[i].fd)) return true;
    return false;
}

}  // namespace

extern "C" int poll(struct pollfd* fds, nfds_t nfds, int timeout_ms)
{
    if (any_fake_fd(fds, nfds)) return fake_v4l2_poll(fds, nfds, timeout_ms);
    NEXT(poll, poll_fn);
    return next_poll ? next_poll(fds, nfds, timeout_ms) : no_next();
}

extern "C" int __poll_chk(struct pollfd* fds, nfds_t nfds, int timeout_ms, size_t fds_len)
{
    if (any_fake_fd(fds, nfds)) return fake_v4l2_poll(fds, nfds, timeout_ms);
    NEXT(__poll_chk, poll_chk_fn);
    return next___poll_chk ? next___poll_chk(fds, nfds, timeout_ms, fds_len) : no_next();
}

// --- syscall -----------------------------------------------------------------

// libv4l2 talks to the device with syscall(SYS_ioctl, ...) and friends.
// Arguments are read as six longs, as libc's own syscall() does.
extern "C" long syscall(long number, ...) noexcept
{
    va_list ap;
    va_start(ap, number);
    long a[6];
    for (long& v : a) v = va_arg(ap, long);
    va_end(ap);
    if (intercepting()) {
        switch (number) {
        case SYS_ioctl:
            if (fake_fd(int(a[0]))) return fake_v4l2_ioctl(int(a[0]), (unsigned long)a[1], reinterpret_cast<void*>(a[2]));
            break;
        case SYS_openat:
            if (fake_path(int(a[0]), reinterpret_cast<const char*>(a[1])))
                return fake_v4l2_open(reinterpret_cast<const char*>(a[1]), int(a[2]));
            break;
#ifdef SYS_open
        case SYS_open:
            if (fake_path(AT_FDCWD, reinterpret_cast<const char*>(a[0])))
                return fake_v4l2_open(reinterpret_cast<const char*>(a[0]), int(a[1]));
            break;
#endif
        case SYS_close:
            if (fake_fd(int(a[0]))) return fake_v4l2_close(int(a[0]));
            break;
        case SYS_mmap:
            if (!(a[3] & MAP_ANONYMOUS) && fake_fd(int(a[4]))) {
                void* p = fake_v4l2_mmap(reinterpret_cast<void*>(a[0]), size_t(a[1]), int(a[2]), int(a[3]), int(a[4]),
                                         off_t(a[5]));
                return p == MAP_FAILED ? -1 : reinterpret_cast<long>(p);
            }
            break;
        case SYS_munmap:
            if (fake_v4l2_has_mappings()) return fake_v4l2_munmap(reinterpret_cast<void*>(a[0]), size_t(a[1]));
            break;
        default:
            break;
        }
    }
    NEXT(syscall, syscall_fn);
    return next_syscall ? next_syscall(number, a[0], a[1], a[2], a[3], a[4], a[5]) : no_next();
}
