// args.cpp — argument parsing and the helpers every subcommand shares.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/errors.hpp"
#include "io/json_io.hpp"

#include "cli/cli.hpp"

namespace axcam::cli {

// flags: options that take no value
Args parse(int argc, char** argv, const std::vector<std::string>& flags)
{
    Args a;
    for (int i = 0; i < argc; ++i) {
        std::string s = argv[i];
        if (s.rfind("--", 0) == 0) {
            std::string key = s.substr(2), value = "1";
            const size_t eq = key.find('=');
            if (eq != std::string::npos) {
                value = key.substr(eq + 1);
                key = key.substr(0, eq);
            } else if (std::find(flags.begin(), flags.end(), key) == flags.end()) {
                if (i + 1 >= argc) throw std::invalid_argument("--" + key + " needs a value");
                value = argv[++i];
            }
            a.options[key] = value;
        } else if (s == "-o") {
            if (i + 1 >= argc) throw std::invalid_argument("-o needs a value");
            a.options["output"] = argv[++i];
        } else {
            a.positional.push_back(s);
        }
    }
    return a;
}

axc_params read_camera(const std::string& path)
{
    axc_params p;
    check_axc(axc_params_read_file(&p, path.c_str()), path);
    axc_model m;
    check_axc(axc_model_init(&m, &p), path);
    return p;
}

void write_camera(const axc_params& p, const std::string& path)
{
    check_axc(axc_params_write_file(&p, path.c_str()), path);
}

json stats_json(const ErrorStats& s)
{
    return {{"mean", s.mean}, {"max", s.max}, {"p90", s.p90}, {"count", s.count}, {"failed", s.failed}};
}

// ---- commands ------------------------------------------------------------------

}  // namespace axcam::cli
