// board.hpp — the calibration chart: its kind, its size and where each of its
// corners lies in the chart frame. Shared by detection (detect.hpp) and the
// rendered synthetic sessions (render_chart.hpp), so both label a corner the
// same way.
//
// Chart frame: origin at the first inner corner, X along the columns, Y along
// the rows (down the printed chart), Z = 0 on the chart, metres. Inner corner
// (i, j), i < cols, j < rows, has id j * cols + i and lies at
// (i * square, j * square) — the layout of axcam synth's observations.
//
// Spec strings (axcam detect --board, axcam synth --render):
//   checkerboard:COLSxROWS:SQUARE            plain chessboard, COLSxROWS inner corners
//   charuco:COLSxROWS:SQUARE[:MARKER[:DICT]] ChArUco with (COLS+1)x(ROWS+1) squares,
//       markers of MARKER metres (default 0.7 * SQUARE) from OpenCV's predefined
//       dictionary DICT (default DICT_5X5_1000); corners of a partly seen board
//       are labelled by the markers around them.
//   aprilgrid:COLSxROWS:TAG:SPACING          Kalibr's AprilGrid: COLSxROWS AprilTag 36h11
//       tags (Kalibr's tagCols x tagRows) of edge TAG metres (tagSize), SPACING x TAG
//       apart (tagSpacing, 0 < SPACING <= 1); its corners are the tags' outer corners.
//
// AprilGrid corners: cols x rows = (2 COLS) x (2 ROWS) — the corner grid, as for the
// other kinds, but not evenly spaced: corner (i, j) lies at
//   X = (i / 2) * (1 + SPACING) * TAG + (i % 2) * TAG, Y likewise with j,
// square_m = TAG. Tag (c, r) (c-th from the left, r-th from the top of the printed
// board) owns corners (2c, 2r) .. (2c+1, 2r+1); it is Kalibr's tag id
// (ROWS - 1 - r) * COLS + c, Kalibr counting from the bottom-left tag (docs/detection.md
// has the mapping of Kalibr's point ids). Each tag is printed as Kalibr prints it:
// a black border of 2 bits around the 6x6 code bits, the image of OpenCV's
// cv::aruco::drawMarker (DICT_APRILTAG_36h11, same id) turned by a half turn,
// and a black square of SPACING x TAG in each gap crossing next to a tag corner.
//
// Adding a board type:
//   1. here: a BoardSpec::Kind, its spec string in parse_board (board.cpp) and
//      in the list above; corner_x/corner_y if its corners lie otherwise;
//   2. vision/detect.cpp: detect_<kind>() filling the Grid, called from
//      detect_view (validation and orientation as for the others);
//   3. sim/render_chart.cpp: its texture in ChartRenderer::Impl::chart_level
//      (drawn once in the constructor if it is not analytic);
//   4. capture/capture_session.cpp parses --board and calls detect_view: no
//      change unless the kind needs more;
//   5. the CLI help: detect (cli/cmd_calibrate.cpp), capture --board
//      (cli/cmd_capture.cpp), synth --render (cli/cmd_session.cpp);
//   6. tests: tests/host/test_detect.cpp, test_render_chart.cpp;
//   7. docs/detection.md (method, validation) and docs/rendering.md (texture).
#pragma once

#include <string>

namespace axcam {

// Codes in the AprilTag 36h11 family: the largest AprilGrid has this many tags.
constexpr int kAprilTags36h11 = 587;

struct BoardSpec {
    enum Kind { Checkerboard, Charuco, AprilGrid } kind = Checkerboard;
    int cols = 0, rows = 0;      // inner corners (AprilGrid: the corner grid, 2x the tags)
    double square_m = 0;         // AprilGrid: the tag's edge
    double marker_m = 0;         // ChArUco only
    std::string dictionary = "DICT_5X5_1000";  // ChArUco only
    double spacing = 0;          // AprilGrid only: the gap between tags / the tag's edge

    int corner_count() const { return cols * rows; }
    double corner_x(int id) const { return along(id % cols); }
    double corner_y(int id) const { return along(id / cols); }
    // AprilGrid: Kalibr's id of the tag c-th from the left, r-th from the top.
    int tag_id(int c, int r) const { return (rows / 2 - 1 - r) * (cols / 2) + c; }
    // Chart coordinate of corner column (or row) k.
    double along(int k) const
    {
        if (kind != AprilGrid) return k * square_m;
        return (k / 2) * (1 + spacing) * square_m + (k % 2) * square_m;
    }
};

// Parses a spec string; std::invalid_argument with the reason if malformed
// (sizes below 2x2, non-positive or non-finite lengths, marker not smaller
// than the square, unknown dictionary; AprilGrid: below 1x1 tags or more tags
// than the 587 of 36h11, SPACING outside (0, 1]).
BoardSpec parse_board(const std::string& spec);

// OpenCV's id of a predefined ArUco dictionary (cv::aruco::DICT_*), or -1.
int aruco_dictionary_id(const std::string& name);

}  // namespace axcam
