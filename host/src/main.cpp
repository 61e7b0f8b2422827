// axcam — the host tool. `axcam <command> --help` for each command; the
// commands themselves are in host/src/cli/.
#include <glog/logging.h>

#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include "cli/cli.hpp"

int main(int argc, char** argv)
{
    namespace cli = axcam::cli;
    google::InitGoogleLogging(argv[0]);  // Ceres logs through glog: warnings only, on stderr
    FLAGS_minloglevel = google::GLOG_WARNING;
    FLAGS_logtostderr = true;
    const cli::Command* const commands[] = {
        &cli::synth_command,    &cli::detect_command,   &cli::calibrate_command, &cli::report_command,
        &cli::eval_command,     &cli::project_command,  &cli::unproject_command, &cli::info_command,
        &cli::convert_command,  &cli::undistort_command, &cli::render_command,   &cli::patterns_command,
        &cli::decode_command,   &cli::centre_command,   &cli::capture_command,
    };
    auto usage = [&](FILE* to) {
        std::fprintf(to, "usage: axcam <command> [options]   (axcam <command> --help)\ncommands:");
        for (const cli::Command* c : commands) std::fprintf(to, " %s", c->name);
        std::fprintf(to, "\n");
    };
    if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    for (const cli::Command* command : commands) {
        const cli::Command& c = *command;
        if (std::strcmp(argv[1], c.name)) continue;
        for (int i = 2; i < argc; ++i)
            if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
                std::fputs(c.help, stdout);
                return 0;
            }
        try {
            return c.run(cli::parse(argc - 2, argv + 2, c));
        } catch (const std::invalid_argument& e) {
            std::fprintf(stderr, "axcam %s: %s\n%s", c.name, e.what(), c.help);
            return 2;
        } catch (const std::exception& e) {
            std::fprintf(stderr, "axcam %s: %s\n", c.name, e.what());
            return 1;
        }
    }
    std::fprintf(stderr, "axcam: unknown command '%s'\n", argv[1]);
    usage(stderr);
    return 2;
}
