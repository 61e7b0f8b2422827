// cli.hpp — the axcam command line: argument parsing shared by every
// subcommand, and each subcommand's help text and entry point
// (host/src/cli/cmd_*.cpp; main.cpp dispatches).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "axcam.h"
#include "calib/calibration_options.hpp"
#include "core/errors.hpp"
#include "core/session.hpp"
#include "io/output_set.hpp"
#include "report/eval.hpp"

namespace axcam {
struct SynthOptions;  // sim/synth.hpp
}

namespace axcam::cli {

using nlohmann::json;

// ---- argument parsing: positional arguments and --name VALUE options -------
// s as a finite number: empty and *v = its value, or why not ("'abc' is not a
// number", "'nan' is not a finite number"; *v untouched).
inline Rejection number_rejection(const std::string& s, double* v)
{
    char* end = nullptr;
    const double x = std::strtod(s.c_str(), &end);
    if (s.empty() || *end) return "'" + s + "' is not a number";
    if (!std::isfinite(x)) return "'" + s + "' is not a finite number";
    *v = x;
    return {};
}

struct Args {
    std::vector<std::string> positional;
    std::map<std::string, std::string> options;  // an option given twice: the last value
    int verbosity = 0;                           // how many -v (--verbose)
    bool has(const std::string& k) const { return options.count(k) != 0; }
    std::string get(const std::string& k, const std::string& def = "") const
    {
        auto it = options.find(k);
        return it == options.end() ? def : it->second;
    }
    double number(const std::string& k, double def) const
    {
        double v = def;
        if (!has(k)) return v;
        const Rejection why = number_rejection(options.at(k), &v);
        if (rejected(why)) throw std::invalid_argument("--" + k + " expects a number: " + why);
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

// --key as a whole number in [lo, hi] (def without it); std::invalid_argument
// naming the option for a fraction (3.7), a value out of range (1e10) or a word.
int integer(const Args& a, const std::string& key, int def, int lo, int hi);

// --key as an unsigned 64-bit number (def without it), every value 0..2^64-1
// its own: decimal digits only, std::invalid_argument naming the option otherwise.
uint64_t u64_option(const Args& a, const std::string& key, uint64_t def);

// s cut at every sep ("" is one empty field).
std::vector<std::string> split_fields(const std::string& s, char sep);
// s as sep-separated finite numbers: true with all of them; false if any field
// is not a number (trailing text, an empty field, nan).
bool split_numbers(const std::string& s, char sep, std::vector<double>& out);
// v is a whole number in [lo, hi].
inline bool whole_in(double v, double lo, double hi) { return v == std::floor(v) && v >= lo && v <= hi; }

struct Command;
// The arguments of one subcommand; std::invalid_argument for an option that
// is not c's (named, with c's options listed), a flag given a value, or a
// value option given none. -v and --verbose, every command's, count into
// verbosity; an option given twice keeps its last value (as getopt's tools do).
Args parse(int argc, char** argv, const Command& c);

// What a file is, from its first bytes (the first 512 are looked at), for
// messages: "an Axcam parameter file (.axc)", "an Axcam map file (.axm)", "a
// PNG image", "a JPEG image", "JSON text", "text", "binary data", "an empty
// file". From bytes already read, never by opening the file again: a FIFO or
// device gives its bytes once.
std::string file_kind_of(const std::string& bytes);

// --key WxH in pixels, each side 1..max; std::invalid_argument naming the
// option otherwise (malformed, or too large with the limit).
void size_option(const Args& a, const std::string& key, unsigned max, unsigned* w, unsigned* h);

// A parameter file that also passes axc_model_init; std::runtime_error naming it.
axc_params read_camera(const std::string& path);
void write_camera(const axc_params& p, const std::string& path);
// The same, staged in outputs (on disk at outputs.commit()).
void write_camera(OutputSet& outputs, const axc_params& p, const std::string& path);

// observations.json with "dense": true and the screen (a JSON object's text),
// staged in outputs.
void write_dense(OutputSet& outputs, const std::string& path, const Observations& obs, const std::string& screen);

// std::invalid_argument if two of the output options `keys` that are given
// name the same file ("-o and --report name the same file: x").
void refuse_same_outputs(const Args& a, const std::vector<std::string>& keys);

json stats_json(const ErrorStats& s);

// ---- the subcommands ------------------------------------------------------------
// One subcommand: its name, help text (what --help prints), entry point, and
// every option it reads: parse() refuses any other. "output" is -o.
struct Command {
    const char* name;
    const char* help;
    int (*run)(const Args&);
    std::vector<std::string> flags;    // options without a value
    std::vector<std::string> options;  // options with a value
};

// Each is defined beside its entry point in cli/cmd_*.cpp; main.cpp lists them.
extern const Command synth_command, detect_command, calibrate_command, report_command, eval_command,
    project_command, unproject_command, info_command, convert_command, undistort_command, render_command,
    patterns_command, decode_command, centre_command, capture_command;

// synth's --board COLSxROWS and --distance MIN:MAX (std::invalid_argument naming the option).
void set_board(const std::string& spec, SynthOptions& o);
void set_distance(const std::string& spec, SynthOptions& o);
// synth --rig (cmd_rig_synth.cpp).
int cmd_synth_rig(const Args& a);

// capture --calibrate calibrates the session it has just taken.
int cmd_calibrate(const Args& a);
// calibrate --rig (cmd_rig_calibrate.cpp), with calibrate's model options.
int cmd_calibrate_rig(const Args& a);
CalibrationOptions calibration_options(const Args& a);
// eval --rig: a rig's array test (cli/cmd_rig_eval.cpp).
int cmd_eval_rig(const Args& a);

}  // namespace axcam::cli
