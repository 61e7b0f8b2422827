// detect.hpp — chart corners in camera images: plain checkerboards with
// Axcam's own detector (saddle points, grids grown by local topology) or
// OpenCV's sector-based one, ChArUco boards from their markers, every
// detection checked before it is used. Corners are labelled as board.hpp
// documents (id j * cols + i at (i * square, j * square)); pixels have (0, 0)
// at the centre of the top-left pixel. Method and thresholds: docs/detection.md.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/session.hpp"
#include "vision/board.hpp"

namespace axcam {

// Plain checkerboards: Axcam's detector (saddle_points.hpp, grid_growth.hpp)
// or OpenCV's findChessboardCornersSB.
enum class Detector { axcam, opencv };

// "axcam" or "opencv"; throws std::invalid_argument naming the value otherwise.
Detector parse_detector(const std::string& name);
const char* to_string(Detector d);

struct DetectOptions {
    Detector detector = Detector::axcam;
    // Sub-pixel refinement's half window, px (the corner model,
    // corner_refine.hpp); per corner it is also kept below 0.4 of the local
    // square so the window never spans a neighbour.
    int subpix_window = 5;
    // Views with fewer corners are rejected (partial ChArUco and AprilGrid
    // boards; a plain checkerboard must show its whole extent).
    int min_corners = 15;
    // Validation: a corner may deviate from the predictions of its
    // neighbours along each grid line through it by this fraction of the
    // local square size (doubled per line that ends at it; grid.hpp).
    double grid_tolerance = 0.15;
    // Plain checkerboards: refine the detector's corners with the corner
    // model too (ChArUco corners always are).
    bool refine_checkerboard = true;
    // Plain checkerboards: reject the image if a second board of the spec
    // shows up (Axcam's detector: among its grids, free; OpenCV's: a second
    // search with the found board masked out).
    bool reject_second_board = true;
    int verbosity = 0;  // 1: one line per image on stderr
    // detect_images: images searched at once (<= 0: all cores; 1: one after
    // the other, in path order); the results do not depend on it.
    int threads = 0;
};

struct ImageStatus {
    std::string image;   // the path as given
    bool used = false;   // its view is in Detection::observations
    int corners = 0;     // corners found (also when rejected)
    std::string reason;  // why not used; empty when used
};

struct Detection {
    Observations observations;        // one view per used image, named by file stem
    std::vector<ImageStatus> status;  // one per path, same order
};

// Searches every readable image; the session's size is the one most of them
// have, and an image of another size is not used. Any failure of one image
// (unreadable, other size, board not found, found twice, failed validation)
// is reported in its status and the run goes on. Throws std::runtime_error
// if no image could be read at all (each named with its reason) or if no
// size is the majority (the sizes and their images named).
Detection detect_images(const std::vector<std::string>& paths, const BoardSpec& board,
                        const DetectOptions& options = {});

// One 8-bit single-channel image. True with the validated corners (ordered
// by id); false with `reason` set (corners then holds what was found, if any).
bool detect_view(const cv::Mat& grey, const BoardSpec& board, const DetectOptions& options,
                 std::vector<Corner>& corners, std::string& reason);

// The checks every board kind's corners pass before validation: finite,
// inside the image, at least min(options.min_corners, the board's corners).
// False with `reason`.
bool corners_usable(const std::vector<Corner>& corners, const cv::Mat& grey, const BoardSpec& board,
                    const DetectOptions& options, std::string& reason);

}  // namespace axcam
