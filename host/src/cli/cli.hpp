// cli.hpp — the axcam command line: argument parsing shared by every
// subcommand, and each subcommand's help text and entry point
// (host/src/cli/cmd_*.cpp; main.cpp dispatches).
#pragma once

#include <cmath>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "axcam.h"
#include "calib/calibration_options.hpp"
#include "core/session.hpp"
#include "report/eval.hpp"

namespace axcam::cli {

using nlohmann::json;

// ---- argument parsing: positional arguments and --name VALUE options -------
// s as a number: the whole string, finite; false (and *v untouched) otherwise.
inline bool parse_number(const std::string& s, double* v)
{
    char* end = nullptr;
    const double x = std::strtod(s.c_str(), &end);
    if (s.empty() || *end || !std::isfinite(x)) return false;
    *v = x;
    return true;
}

struct Args {
    std::vector<std::string> positional;
    std::map<std::string, std::string> options;
    bool has(const std::string& k) const { return options.count(k) != 0; }
    std::string get(const std::string& k, const std::string& def = "") const
    {
        auto it = options.find(k);
        return it == options.end() ? def : it->second;
    }
    double number(const std::string& k, double def) const
    {
        double v = def;
        if (has(k) && !parse_number(options.at(k), &v))
            throw std::invalid_argument("--" + k + " expects a number, got '" + options.at(k) + "'");
        return v;
    }
};

// --key NAME, one of Kind's names (calib/calibration_options.hpp); def without it.
template <typename Kind>
Kind kind_option(const Args& a, const std::string& key, Kind def)
{
    if (a.has(key) && !parse(a.get(key), &def))
        throw std::invalid_argument("--" + key + " must be " + accepted_names<Kind>() + ", not '" + a.get(key) + "'");
    return def;
}

// flags: options that take no value
Args parse(int argc, char** argv, const std::vector<std::string>& flags);

// A parameter file that also passes axc_model_init; std::runtime_error naming it.
axc_params read_camera(const std::string& path);
void write_camera(const axc_params& p, const std::string& path);

// observations.json with "dense": true and the screen (a JSON object's text).
void write_dense(const std::string& path, const Observations& obs, const std::string& screen);

json stats_json(const ErrorStats& s);

// ---- the subcommands ------------------------------------------------------------
// One subcommand: its name, help text (what --help prints), entry point and
// the options that take no value.
struct Command {
    const char* name;
    const char* help;
    int (*run)(const Args&);
    std::vector<std::string> flags;
};

// Each is defined beside its entry point in cli/cmd_*.cpp; main.cpp lists them.
extern const Command synth_command, detect_command, calibrate_command, report_command, eval_command,
    project_command, unproject_command, info_command, convert_command, undistort_command, render_command,
    patterns_command, decode_command, centre_command, capture_command;

// capture --calibrate calibrates the session it has just taken.
int cmd_calibrate(const Args& a);

}  // namespace axcam::cli
