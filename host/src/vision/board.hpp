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

struct BoardSpec {
    enum Kind { Checkerboard, Charuco } kind = Checkerboard;
    int cols = 0, rows = 0;      // inner corners
    double square_m = 0;
    double marker_m = 0;         // ChArUco only
    std::string dictionary = "DICT_5X5_1000";  // ChArUco only

    int corner_count() const { return cols * rows; }
    double corner_x(int id) const { return (id % cols) * square_m; }
    double corner_y(int id) const { return (id / cols) * square_m; }
};

// Parses a spec string; std::invalid_argument with the reason if malformed
// (sizes below 2x2, non-positive or non-finite lengths, marker not smaller
// than the square, unknown dictionary).
BoardSpec parse_board(const std::string& spec);

// OpenCV's id of a predefined ArUco dictionary (cv::aruco::DICT_*), or -1.
int aruco_dictionary_id(const std::string& name);

}  // namespace axcam
