// observations_reader.hpp — observations.json (and dense.json, the same
// format with more fields) read as a stream: the corners go straight into the
// Observations, never into a JSON document: reading a session of a million
// correspondences takes little beyond the result's 40 bytes a corner (and,
// for a moment, 24 bytes a corner of the view whose repeats are checked).
// Format: docs/host-files.md; what is refused: docs/promises.md, "Reading files".
#pragma once

#include <string>

#include "core/session.hpp"
#include "io/file_reader.hpp"

namespace axcam {

// 1 GiB: some 13 million corners as axcam writes them (70-80 bytes each);
// a calibration of that many needs far more memory than this.
constexpr ReadLimit kObservationsLimit = {uint64_t(1) << 30, "an observations file"};

// As read_observations (json_io.hpp), with the cap given. Refuses, beyond
// malformed fields: duplicate keys; a corner whose pixel or board point
// repeats another's in the same view. Progress on stderr for long reads when
// stderr is a terminal (ReadProgress).
Observations read_observations(const std::string& path, const ReadLimit& limit);

}  // namespace axcam
