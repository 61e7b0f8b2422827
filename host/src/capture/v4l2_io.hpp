// v4l2_io.hpp — the system calls a V4L2 camera is driven with, as a table
// of functions: the seam that lets unit tests put an emulated device under
// the capture code. Production code uses system_io() (the real calls).
#pragma once

#include <cstddef>
#include <poll.h>
#include <sys/types.h>

namespace axcam::capture {

struct V4l2Io {
    int (*open)(const char* path, int flags);
    int (*close)(int fd);
    int (*ioctl)(int fd, unsigned long request, void* arg);
    void* (*mmap)(void* addr, size_t length, int prot, int flags, int fd, off_t offset);
    int (*munmap)(void* addr, size_t length);
    int (*poll)(struct pollfd* fds, nfds_t nfds, int timeout_ms);
};

// The real open/close/ioctl/mmap/munmap/poll.
const V4l2Io& system_io();

}  // namespace axcam::capture
