// library_log.hpp — the libraries' own messages through the tool's verbosity.
// Ceres logs through glog, OpenCV through its logger, and the image codecs
// (libpng, libjpeg, libtiff) write to stderr themselves. None of it reaches
// the terminal raw: hidden by default (the tool says what went wrong in its
// own words), shown with -v, each line as "axcam: LIBRARY: TEXT".
#pragma once

#include <functional>
#include <string>

namespace axcam {

// Once, at start: glog to a sink of ours (no log files, nothing raw on
// stderr), OpenCV's logger silent below verbosity 1.
void route_library_logs(const char* program);

// 0: the libraries' messages are hidden (the default); 1 (-v): shown.
void set_library_verbosity(int verbosity);
int library_verbosity();

// A library's text, line by line as "axcam: LIBRARY: LINE", when verbose.
void library_message(const std::string& library, const std::string& text);

// Runs f with the process's stderr (descriptor 2) sent to a temporary file
// and returns what was written there: what a library that prints by itself
// said. One capture at a time (serialised); f's exceptions pass through.
std::string capture_stderr(const std::function<void()>& f);

}  // namespace axcam
