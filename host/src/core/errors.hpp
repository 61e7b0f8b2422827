// errors.hpp — how the host tool reports failure: one convention for every
// folder of host/src.
//
// 1. A function that cannot do what it is asked throws. std::invalid_argument:
//    the caller's arguments or options are wrong (an unknown model name, a
//    pose count that does not match the views). std::runtime_error (or a
//    subclass, such as capture::CameraError): the data, a file or a device
//    does not allow it (too few corners, an unreadable file, a camera that
//    went away). The message names the thing and says what is wrong.
// 2. Where "no" is an ordinary answer about one item among many, it is a
//    value, not an error, and the caller decides: bool for a yes/no answer
//    (a point outside the field of view does not project), Rejection for an
//    item that may be refused with a reason worth telling the user (a view
//    that gives no pose: the caller skips it and may list why).
// 3. The runtime's AXC_E_* codes are turned into (1) at the boundary, by
//    check_axc() below; host code does not pass codes around.
// main.cpp catches at one place: invalid_argument exits 2 (usage), any other
// exception 1, each with its message on stderr.
#pragma once

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

#include "axcam.h"

namespace axcam {

// Why an item was refused; empty: accepted. Test with rejected().
using Rejection = std::string;
inline bool rejected(const Rejection& r) { return !r.empty(); }

// Throws std::runtime_error("<what>: <axc_strerror(code)>") unless code is
// AXC_OK. For AXC_E_IO the runtime's file helpers leave the cause in errno:
// it is appended ("...: file input/output error: Permission denied").
inline void check_axc(int code, const std::string& what)
{
    const int cause = errno;
    if (code == AXC_OK) return;
    std::string msg = what + ": " + axc_strerror(code);
    if (code == AXC_E_IO && cause != 0) msg += std::string(": ") + std::strerror(cause);
    throw std::runtime_error(msg);
}

}  // namespace axcam
