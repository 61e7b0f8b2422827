// axcam — the host tool. `axcam <command> --help` for each command; the
// commands themselves are in host/src/cli/.
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include "cli/cli.hpp"
#include "core/library_log.hpp"

namespace {

// What every command's --help ends with: the options parse() gives them all.
const char* const common_help =
    "  -v, --verbose  also show the libraries' own messages (Ceres, OpenCV, the image\n"
    "                 codecs) on stderr, as \"axcam: LIBRARY: ...\"; hidden otherwise\n";

// The error's text without a leading "NAME: " that would repeat the command's name.
const char* without_name(const char* what, const char* name)
{
    const size_t n = std::strlen(name);
    return !std::strncmp(what, name, n) && what[n] == ':' && what[n + 1] == ' ' ? what + n + 2 : what;
}

}  // namespace

int main(int argc, char** argv)
{
    namespace cli = axcam::cli;
    axcam::route_library_logs(argv[0]);
    const cli::Command* const commands[] = {
        &cli::synth_command,    &cli::detect_command,   &cli::calibrate_command, &cli::report_command,
        &cli::eval_command,     &cli::project_command,  &cli::unproject_command, &cli::info_command,
        &cli::convert_command,  &cli::undistort_command, &cli::render_command,   &cli::patterns_command,
        &cli::decode_command,   &cli::centre_command,   &cli::capture_command,
    };
    auto usage = [&](FILE* to) {
        std::fprintf(to, "usage: axcam <command> [options] [-v]   (axcam <command> --help)\ncommands:");
        for (const cli::Command* c : commands) std::fprintf(to, " %s", c->name);
        std::fprintf(to, "\n%s", common_help);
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
                std::printf("%s%s", c.help, common_help);
                return 0;
            }
        try {
            const cli::Args a = cli::parse(argc - 2, argv + 2, c);
            axcam::set_library_verbosity(a.verbosity);
            return c.run(a);
        } catch (const std::invalid_argument& e) {
            std::fprintf(stderr, "axcam %s: %s\n%s", c.name, without_name(e.what(), c.name), c.help);
            return 2;
        } catch (const std::exception& e) {
            std::fprintf(stderr, "axcam %s: %s\n", c.name, without_name(e.what(), c.name));
            return 1;
        }
    }
    std::fprintf(stderr, "axcam: unknown command '%s'\n", argv[1]);
    usage(stderr);
    return 2;
}
