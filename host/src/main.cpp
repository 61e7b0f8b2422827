// axcam — the host tool. `axcam <command> --help` for each command; the
// commands themselves are in host/src/cli/.
#include <glog/logging.h>

#include <cstdio>
#include <cstring>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli/cli.hpp"

namespace {

using axcam::cli::Args;

struct Command {
    const char* name;
    const char* help;
    std::function<int(const Args&)> run;
    std::vector<std::string> flags;  // options that take no value
};

}  // namespace

int main(int argc, char** argv)
{
    namespace cli = axcam::cli;
    google::InitGoogleLogging(argv[0]);  // Ceres logs through glog: warnings only, on stderr
    FLAGS_minloglevel = google::GLOG_WARNING;
    FLAGS_logtostderr = true;
    const std::vector<Command> commands = {
        {"synth", cli::synth_help, cli::cmd_synth, {}},
        {"detect", cli::detect_help, cli::cmd_detect, {}},
        {"calibrate", cli::calibrate_help, cli::cmd_calibrate, {"compare", "linear-only"}},
        {"report", cli::report_help, cli::cmd_report, {}},
        {"eval", cli::eval_help, cli::cmd_eval, {}},
        {"project", cli::project_help, [](const Args& a) { return cli::cmd_project(a, false); }, {}},
        {"unproject", cli::unproject_help, [](const Args& a) { return cli::cmd_project(a, true); }, {}},
        {"info", cli::info_help, cli::cmd_info, {"json"}},
        {"convert", cli::convert_help, cli::cmd_convert, {}},
        {"undistort", cli::undistort_help, cli::cmd_undistort, {}},
        {"render", cli::render_help, cli::cmd_render, {}},
        {"patterns", cli::patterns_help, cli::cmd_patterns, {}},
        {"decode", cli::decode_help, cli::cmd_decode, {"append"}},
        {"centre", cli::centre_help, cli::cmd_centre, {}},
        {"capture", cli::capture_help, cli::cmd_capture,
         {"list", "resume", "keep-autofocus", "stop-when-enough", "no-detect"}},
    };
    auto usage = [&](FILE* to) {
        std::fprintf(to, "usage: axcam <command> [options]   (axcam <command> --help)\ncommands:");
        for (const auto& c : commands) std::fprintf(to, " %s", c.name);
        std::fprintf(to, "\n");
    };
    if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    for (const auto& c : commands) {
        if (std::strcmp(argv[1], c.name)) continue;
        for (int i = 2; i < argc; ++i)
            if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
                std::fputs(c.help, stdout);
                return 0;
            }
        try {
            std::vector<std::string> flags = c.flags;
            return c.run(cli::parse(argc - 2, argv + 2, flags));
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
