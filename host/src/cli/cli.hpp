// cli.hpp — the axcam command line: argument parsing shared by every
// subcommand, and each subcommand's help text and entry point
// (host/src/cli/cmd_*.cpp; main.cpp dispatches).
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "axcam.h"
#include "core/session.hpp"
#include "report/eval.hpp"

namespace axcam::cli {

using nlohmann::json;

// ---- argument parsing: positional arguments and --name VALUE options -------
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
        if (!has(k)) return def;
        char* end = nullptr;
        const std::string& s = options.at(k);
        const double v = std::strtod(s.c_str(), &end);
        if (s.empty() || *end || !std::isfinite(v))
            throw std::invalid_argument("--" + k + " expects a number, got '" + s + "'");
        return v;
    }
};

// flags: options that take no value
Args parse(int argc, char** argv, const std::vector<std::string>& flags);

// A parameter file that also passes axc_model_init; std::runtime_error naming it.
axc_params read_camera(const std::string& path);
void write_camera(const axc_params& p, const std::string& path);

// observations.json with "dense": true and the screen (a JSON object's text).
void write_dense(const std::string& path, const Observations& obs, const std::string& screen);

json stats_json(const ErrorStats& s);

// ---- the subcommands ------------------------------------------------------------
extern const char *const synth_help, *const eval_help, *const calibrate_help, *const detect_help,
    *const report_help, *const project_help, *const unproject_help, *const info_help, *const convert_help,
    *const undistort_help, *const render_help, *const capture_help;
extern const char *const patterns_help, *const decode_help, *const centre_help;

int cmd_synth(const Args& a);
int cmd_centre(const Args& a);
int cmd_eval(const Args& a);
int cmd_calibrate(const Args& a);
int cmd_detect(const Args& a);
int cmd_report(const Args& a);
int cmd_project(const Args& a, bool inverse);
int cmd_info(const Args& a);
int cmd_convert(const Args& a);
int cmd_undistort(const Args& a);
int cmd_render(const Args& a);
int cmd_capture(const Args& a);
int cmd_patterns(const Args& a);
int cmd_decode(const Args& a);

}  // namespace axcam::cli
