// json_io.hpp — the host tool's JSON files (formats: docs/host-files.md):
// observations.json, truth.json and test_points.json (written through
// io/output_set.hpp).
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
#include "io/output_set.hpp"  // write_text_atomic: every writer writes through it

namespace axcam {

// Streamed (observations_reader.hpp): at most 1 GiB, duplicate keys and
// repeated corners refused.
Observations read_observations(const std::string& path);
void write_observations(const std::string& path, const Observations& observations);
// What write_observations writes.
std::string observations_text(const Observations& observations);

// DIR/truth.json (lens and poses) and DIR/test_points.json.
Truth read_truth(const std::string& dir);
void write_truth(const std::string& dir, const Truth& truth);
// The same, staged in outputs: on disk at outputs.commit().
void write_truth(OutputSet& outputs, const std::string& dir, const Truth& truth);

// {"R": [9 numbers, row-major], "t": [3 numbers]}, as report.json files carry a pose.
nlohmann::json pose_json(const Pose& pose);

// The whole file; std::runtime_error naming the file if it cannot be read or
// is larger than 1 GiB (file_reader.hpp: FIFOs and devices stop there too).
std::string read_text_file(const std::string& path);

}  // namespace axcam
