// run_axcam.hpp — the host tests' way to run the axcam program (AXCAM_BIN,
// defined by the build) and read what it said.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

struct Run {
    int status;       // the exit status; -1 if killed by a signal
    std::string out;  // stdout and stderr together
};

// axcam ARGS (a shell command line), its stdin from stdin_path.
inline Run run_axcam(const std::string& args, const std::string& stdin_path = "/dev/null")
{
    const std::string cmd = std::string(AXCAM_BIN) + " " + args + " < " + stdin_path + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) return {-1, "popen failed"};
    std::string out;
    char buf[4096];
    for (size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    const int st = pclose(p);
    return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

// run_axcam, with the command line and what it said printed: a test's log
// then reads as the session a user would have typed.
inline Run run_axcam_logged(const std::string& args)
{
    const Run r = run_axcam(args);
    std::printf("$ axcam %s\n%s", args.c_str(), r.out.c_str());
    return r;
}
