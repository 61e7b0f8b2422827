// format.hpp — printf-style formatting of one number for messages and reports.
#pragma once

#include <cstdio>
#include <string>

namespace axcam {

// fmt("%.3f", 0.1234) == "0.123". f must take exactly one double.
inline std::string fmt(const char* f, double value)
{
    char buf[64];
    std::snprintf(buf, sizeof buf, f, value);
    return buf;
}

}  // namespace axcam
