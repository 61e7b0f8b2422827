// rig_files.hpp — rig.json and rig_truth.json (docs/rig.md). Readers throw
// std::runtime_error naming the file and the field; writers stage into an
// OutputSet (on disk at its commit()).
#pragma once

#include <string>

#include "core/rig.hpp"
#include "io/output_set.hpp"

namespace axcam {

// PATH is rig.json or a folder holding one. Camera files are returned as
// written (relative to the folder); rig_camera_path() resolves one.
RigDescription read_rig(const std::string& path);
std::string rig_camera_path(const std::string& rig_path, const RigCamera& camera);
void write_rig(OutputSet& outputs, const std::string& path, const RigDescription& rig);

// DIR/rig_truth.json
RigTruth read_rig_truth(const std::string& dir);
void write_rig_truth(OutputSet& outputs, const std::string& dir, const RigTruth& truth);

}  // namespace axcam
