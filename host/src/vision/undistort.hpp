// undistort.hpp — `axcam undistort`: views of camera images through a
// virtual camera (perspective, equirectangular, cylindrical, equidistant
// fisheye), with the runtime's maps and remap kernels (axcam_map.h).
#pragma once

#include <string>
#include <vector>

#include "axcam.h"
#include "axcam_map.h"
#include "io/output_set.hpp"

namespace axcam {

struct UndistortOptions {
    int view_kind = AXC_VIEW_PERSPECTIVE;
    double fov_deg = 0;               // 0: the kind's default (see default_fov_deg)
    uint32_t width = 0, height = 0;   // 0: the camera's image size
    double yaw_deg = 0, pitch_deg = 0, roll_deg = 0;  // view axes in the camera frame
    int depth_kind = AXC_DEPTH_INFINITY;
    double depth_m = 0;
    int map_kind = AXC_MAP_FULL;
    int grid_log2 = 4;                // MESH only
    int border = AXC_BORDER_CONSTANT;
};

double default_fov_deg(int view_kind);

// The virtual view the options describe for this camera; throws
// std::invalid_argument with the runtime's reason if it is not a valid view.
axc_view make_view(const UndistortOptions& options, const axc_model& camera);

// A map of the view: the header in `map`, the entries in `storage`.
void build_map(const axc_model& camera, const axc_view& view, int map_kind, int grid_log2,
               axc_map& map, std::vector<uint32_t>& storage);

// Remaps each input image (grey or colour, the camera's size) and stages
// DIR/<name>.png in outputs (on disk at outputs.commit()); returns the files
// staged. A file that cannot be read or has the wrong size is reported on
// stderr and skipped; the function throws only if no image could be processed
// while some were given.
std::vector<std::string> undistort_images(const axc_map& map, const std::vector<std::string>& images,
                                          const std::string& out_dir, int border, OutputSet& outputs);

}  // namespace axcam
