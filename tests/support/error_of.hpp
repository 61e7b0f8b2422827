// error_of.hpp — the message a call throws, for the host tests that check it.
#pragma once

#include <exception>
#include <functional>
#include <string>

// The message of the exception f throws ("" if none).
inline std::string error_of(const std::function<void()>& f)
{
    try {
        f();
    } catch (const std::exception& e) {
        return e.what();
    }
    return "";
}
