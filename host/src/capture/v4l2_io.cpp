// v4l2_io.cpp — the real system calls behind the V4L2 I/O seam.
#include "capture/v4l2_io.hpp"

#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

namespace axcam::capture {
namespace {

int sys_open(const char* path, int flags) { return ::open(path, flags); }
int sys_close(int fd) { return ::close(fd); }
int sys_ioctl(int fd, unsigned long request, void* arg) { return ::ioctl(fd, request, arg); }
void* sys_mmap(void* addr, size_t length, int prot, int flags, int fd, off_t offset)
{
    return ::mmap(addr, length, prot, flags, fd, offset);
}
int sys_munmap(void* addr, size_t length) { return ::munmap(addr, length); }
int sys_poll(struct pollfd* fds, nfds_t nfds, int timeout_ms) { return ::poll(fds, nfds, timeout_ms); }

}  // namespace

const V4l2Io& system_io()
{
    static const V4l2Io io{sys_open, sys_close, sys_ioctl, sys_mmap, sys_munmap, sys_poll};
    return io;
}

}  // namespace axcam::capture
