// json_io.hpp — the host tool's JSON files (formats: docs/host-files.md):
// observations.json, truth.json and test_points.json, and atomic writing.
//
// Readers throw std::runtime_error naming the file and the offending field
// ("obs.json: views[2].corners[7]: expected [X, Y, u, v], got 3 elements").
// Writers throw std::invalid_argument for non-finite numbers (JSON has none)
// and std::runtime_error if the file cannot be written; the target is then
// left as it was.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "core/session.hpp"

namespace axcam {

Observations read_observations(const std::string& path);
void write_observations(const std::string& path, const Observations& observations);

// DIR/truth.json (lens and poses) and DIR/test_points.json.
Truth read_truth(const std::string& dir);
void write_truth(const std::string& dir, const Truth& truth);

// Replaces path with text atomically: a temporary file in the same directory,
// written, flushed and fsync'ed, then renamed over path (and the directory
// fsync'ed). Missing parent directories are created. On failure the
// temporary is removed and std::runtime_error thrown.
void write_text_atomic(const std::string& path, const std::string& text);

// {"R": [9 numbers, row-major], "t": [3 numbers]}, as report.json files carry a pose.
nlohmann::json pose_json(const Pose& pose);

// The whole file; std::runtime_error naming the file if it cannot be read.
std::string read_text_file(const std::string& path);

}  // namespace axcam
