// fake_v4l2_internal.hpp — the emulated V4L2 cameras (fake_v4l2.cpp) as plain
// functions on file descriptors, for the LD_PRELOAD shim
// (fake_v4l2_preload.cpp), which routes the program's system calls here when
// they name a configured camera path or a handle this fake opened.
//
// Every function behaves like the system call of the same name: -1 (or
// MAP_FAILED) with errno set on failure.
#pragma once

#include <cstddef>
#include <poll.h>
#include <sys/types.h>

namespace fake_rig {

// A configured camera path (reads the configuration on first use).
bool fake_v4l2_owns_path(const char* path);
// A handle fake_v4l2_open returned and nobody closed yet.
bool fake_v4l2_owns_fd(int fd);
// Whether any buffer mapping made through fake_v4l2_mmap is still registered
// (lets the shim skip the look-up on every munmap of the program).
bool fake_v4l2_has_mappings();
// True while this thread runs code of the fake (or is one of its frame
// producer threads): the shim must then pass calls straight through, or the
// fake's own close/mmap/poll on its eventfds and memfds would come back here.
bool fake_v4l2_reentered();

int fake_v4l2_open(const char* path, int flags);
int fake_v4l2_close(int fd);
int fake_v4l2_ioctl(int fd, unsigned long request, void* arg);
void* fake_v4l2_mmap(void* addr, size_t length, int prot, int flags, int fd, off_t offset);
// Forgets a buffer mapping (if addr starts one) and unmaps for real; any
// other range is just unmapped.
int fake_v4l2_munmap(void* addr, size_t length);
// poll(2) with V4L2 semantics for the fake handles (POLLERR when not
// streaming or no buffer was ever queued, POLLERR|POLLHUP after unplug, never
// POLLOUT); other descriptors are polled as they are.
int fake_v4l2_poll(struct pollfd* fds, nfds_t nfds, int timeout_ms);

}  // namespace fake_rig
