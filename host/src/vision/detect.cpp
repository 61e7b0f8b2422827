// detect.cpp — see detect.hpp and docs/detection.md.
#include "vision/detect.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <thread>

#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "io/image_io.hpp"
#include "vision/charuco_labels.hpp"
#include "vision/detect_aprilgrid.hpp"
#include "vision/grid.hpp"
#include "vision/grid_growth.hpp"
#include "vision/saddle_points.hpp"
#include "vision/corner_refine.hpp"

namespace axcam {

namespace {

// Mean grey in a small box at p.
double sample(const cv::Mat& grey, cv::Point2f p, int half)
{
    const int x = int(std::lround(p.x)), y = int(std::lround(p.y));
    const cv::Rect r = cv::Rect(x - half, y - half, 2 * half + 1, 2 * half + 1) & cv::Rect(0, 0, grey.cols, grey.rows);
    return r.area() ? cv::mean(grey(r))[0] : 0;
}

// Light minus dark over the board's cells whose four corners are present,
// for the labelling in which the cell between corners (0,0) and (1,1) is
// dark (cell (i, j) dark when i + j is even). Every cell votes, so a board
// with a few corners left out is judged as well as a whole one.
double dark_first_cell_score(const Grid& c, const cv::Mat& grey)
{
    double score = 0;
    for (int j = 0; j + 1 < c.rows; ++j)
        for (int i = 0; i + 1 < c.cols; ++i) {
            if (!(c.in(i, j) && c.in(i + 1, j) && c.in(i, j + 1) && c.in(i + 1, j + 1))) continue;
            const cv::Point2f centre = (c.at(i, j) + c.at(i + 1, j) + c.at(i, j + 1) + c.at(i + 1, j + 1)) * 0.25f;
            const int half = std::max(1, int(0.15 * cv::norm(c.at(i + 1, j) - c.at(i, j))));
            score += ((i + j) % 2 ? 1 : -1) * sample(grey, centre, half);
        }
    return score;
}

// The labelling of a plain board of its whole extent is fixed up to its
// symmetries; pick one by a rule (docs/detection.md):
//  1. handedness: the chart frame must turn like the image (X right, Y down);
//  2. cols + rows odd (board not symmetric under a half turn): the square
//     between corners (0,0) and (1,1) is dark, as the top-left square of a
//     chart whose outer top-left square is black;
//  3. otherwise (half-turn symmetric, and a quarter turn too if square): the
//     X axis (corner (0, j) -> (cols-1, j)) points to the image's right.
// Corners may be absent (a board completed but for a few corners).
Grid normalise_orientation(const Grid& g, const cv::Mat& grey)
{
    const bool mirror = orientation(g) < 0;
    const bool asymmetric = (g.cols + g.rows) % 2 == 1;
    Grid best(0, 0);
    double best_score = -1e300;
    for (int rot = 0; rot < 4; ++rot) {
        if (rot % 2 && g.cols != g.rows) continue;
        const Grid c = transform(g, rot, mirror);
        double score;
        if (asymmetric) {
            score = dark_first_cell_score(c, grey);
        } else {
            cv::Point2f ax(0, 0);
            for (int j = 0; j < c.rows; ++j)
                if (c.in(0, j) && c.in(c.cols - 1, j)) ax += c.at(c.cols - 1, j) - c.at(0, j);
            score = ax.x - 1e-6 * ax.y;  // exactly vertical: X up
        }
        if (score > best_score) {
            best_score = score;
            best = c;
        }
    }
    return best;
}

std::vector<Corner> to_corners(const Grid& g, const BoardSpec& board)
{
    std::vector<Corner> out;
    for (int id = 0; id < board.corner_count(); ++id)
        if (g.has[size_t(id)]) {
            const cv::Point2f& p = g.p[size_t(id)];
            out.push_back({board.corner_x(id), board.corner_y(id), p.x, p.y, g.sigma[size_t(id)]});
        }
    return out;
}

const int kSbFlags[] = {
    cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY,
    cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY,
};

bool find_sb(const cv::Mat& grey, const BoardSpec& board, std::vector<cv::Point2f>& pts)
{
    for (int flags : kSbFlags)
        if (cv::findChessboardCornersSB(grey, cv::Size(board.cols, board.rows), pts, flags) &&
            int(pts.size()) == board.corner_count())
            return true;
    pts.clear();
    return false;
}

// The found board's area grown by 1.5 squares (its border squares and a
// margin), from the grid extrapolated outwards.
std::vector<cv::Point> board_outline(const Grid& g)
{
    auto ext = [&](int i, int j) {
        // corner (i, j) moved 1.5 squares away from the board along the grid
        const int ci = std::clamp(i, 0, g.cols - 1), cj = std::clamp(j, 0, g.rows - 1);
        cv::Point2f p = g.at(ci, cj);
        if (i < 0) p += 1.5f * (g.at(0, cj) - g.at(1, cj));
        if (i >= g.cols) p += 1.5f * (g.at(g.cols - 1, cj) - g.at(g.cols - 2, cj));
        if (j < 0) p += 1.5f * (g.at(ci, 0) - g.at(ci, 1));
        if (j >= g.rows) p += 1.5f * (g.at(ci, g.rows - 1) - g.at(ci, g.rows - 2));
        return cv::Point(int(std::lround(p.x)), int(std::lround(p.y)));
    };
    std::vector<cv::Point> poly;
    for (int i = -1; i <= g.cols; ++i) poly.push_back(ext(i, -1));
    for (int j = 0; j <= g.rows; ++j) poly.push_back(ext(g.cols, j));
    for (int i = g.cols - 1; i >= -1; --i) poly.push_back(ext(i, g.rows));
    for (int j = g.rows - 1; j >= 0; --j) poly.push_back(ext(-1, j));
    std::vector<cv::Point> hull;
    cv::convexHull(poly, hull);
    return hull;
}

// cornerSubPix on one corner (OpenCV's gradient-orthogonality refinement).
cv::Point2f subpix(const cv::Mat& grey, cv::Point2f p, int half)
{
    const cv::TermCriteria term(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 0.001);
    std::vector<cv::Point2f> one{p};
    cv::cornerSubPix(grey, one, cv::Size(half, half), cv::Size(-1, -1), term);
    return one[0];
}

// The grid step at (i, j) along (di, dj): half the central difference, or the
// one-sided one at the board's edge; zero without a neighbour on that axis.
cv::Point2d grid_step(const Grid& g, int i, int j, int di, int dj)
{
    const bool fwd = g.in(i + di, j + dj), back = g.in(i - di, j - dj);
    if (fwd && back) return 0.5 * cv::Point2d(g.at(i + di, j + dj) - g.at(i - di, j - dj));
    if (fwd) return cv::Point2d(g.at(i + di, j + dj) - g.at(i, j));
    if (back) return cv::Point2d(g.at(i, j) - g.at(i - di, j - dj));
    return {0, 0};
}

// ChArUco: the grid steps from the marker nearest to p (its sides run along
// the board's axes: corners 0 -> 1 along X, 0 -> 3 along Y), scaled from the
// marker's size to the square's.
void marker_steps(const std::vector<std::vector<cv::Point2f>>& markers, cv::Point2f p, const BoardSpec& board,
                  cv::Point2d& step_i, cv::Point2d& step_j)
{
    double best = 1e300;
    for (const auto& m : markers) {
        const double d = cv::norm(0.25f * (m[0] + m[1] + m[2] + m[3]) - p);
        if (d >= best) continue;
        best = d;
        const double scale = board.square_m / board.marker_m;
        step_i = scale * 0.5 * cv::Point2d(m[1] - m[0] + m[2] - m[3]);
        step_j = scale * 0.5 * cv::Point2d(m[3] - m[0] + m[2] - m[1]);
    }
}

// refine_corner, and if the corner lies beyond reach of its window (big
// squares, a start some pixels off: ChArUco corners interpolated from the
// markers at grazing views), once more from where a window of up to three
// times the size (at most `widest`) puts it.
bool refine_wide(const cv::Mat& grey, cv::Point2d p, CornerRefineOptions o, int widest, CornerFit& fit)
{
    if (refine_corner(grey, p, o, fit)) return true;
    const int half = o.half_window;
    o.half_window = std::min(3 * half, widest);
    if (o.half_window <= half || !refine_corner(grey, p, o, fit)) return false;
    o.half_window = half;
    return refine_corner(grey, fit.p, o, fit);
}

// Refines each corner by fitting the blurred-corner model (corner_refine.hpp),
// the window below 0.4 of its local square so that it never reaches a
// neighbouring corner (fisheye squares shrink towards the periphery), the
// model's edges started along the grid steps; ChArUco: the pixels where a
// marker may be left out. A corner the model rejects: on a plain board
// cornerSubPix's position (the board is only used whole, and SB's corner is
// right; its sigma_px stays 0, unknown); on a ChArUco board it is dropped
// (partial boards are fine, and such corners are the ones cornerSubPix drags
// onto a marker at grazing views).
void refine(const cv::Mat& grey, Grid& grid, int window, const std::vector<std::vector<cv::Point2f>>& markers,
            const BoardSpec& board)
{
    const Grid g = grid;
    const bool charuco = board.kind == BoardSpec::Charuco;
    for (int j = 0; j < g.rows; ++j)
        for (int i = 0; i < g.cols; ++i) {
            if (!g.in(i, j)) continue;
            double square = local_square(g, i, j);
            if (square <= 0) {
                // no neighbour present: the size of the markers it was interpolated from
                square = 1e9;
                for (const auto& m : markers)
                    square = std::min(square, cv::norm(m[0] - m[1]) * board.square_m / board.marker_m);
            }
            const int half = std::min(window, int(0.4 * square));
            if (half < 2) continue;
            CornerRefineOptions o;
            o.half_window = half;
            o.step_i = grid_step(g, i, j, 1, 0);
            o.step_j = grid_step(g, i, j, 0, 1);
            if (charuco && (o.step_i == cv::Point2d() || o.step_j == cv::Point2d()))
                marker_steps(markers, g.at(i, j), board, o.step_i, o.step_j);
            if (charuco) o.marker_clearance = 0.5 * (1 - board.marker_m / board.square_m);
            CornerFit fit;
            const size_t k = size_t(j) * g.cols + i;
            if (refine_wide(grey, cv::Point2d(g.at(i, j)), o, int(0.4 * square), fit)) {
                grid.p[k] = cv::Point2f(fit.p);
                grid.sigma[k] = fit.sigma_px;
            } else if (charuco) {
                grid.has[k] = 0;
            } else {
                grid.p[k] = subpix(grey, g.at(i, j), half);
            }
        }
}

std::string size_text(const BoardSpec& board) { return std::to_string(board.cols) + "x" + std::to_string(board.rows); }

std::string not_found(const BoardSpec& board, const std::string& detail = "")
{
    return "board not found (a plain checkerboard must be seen whole, " + size_text(board) + " inner corners" +
           detail + ")";
}

std::string found_twice(const BoardSpec& board)
{
    return "board found twice (a second " + size_text(board) + " board, or a larger board than the spec)";
}

// OpenCV's path: findChessboardCornersSB, and the same search again with the
// found board masked out for a second board.
bool find_opencv(const cv::Mat& grey, const BoardSpec& board, const DetectOptions& o, Grid& g, std::string& reason)
{
    std::vector<cv::Point2f> pts;
    if (!find_sb(grey, board, pts)) {
        reason = not_found(board);
        return false;
    }
    for (int k = 0; k < board.corner_count(); ++k) g.set(k % board.cols, k / board.cols, pts[size_t(k)]);
    if (o.reject_second_board) {
        cv::Mat masked = grey.clone();
        std::vector<std::vector<cv::Point>> polys{board_outline(g)};
        cv::fillPoly(masked, polys, cv::Scalar(cv::mean(grey)[0]));
        std::vector<cv::Point2f> again;
        if (cv::findChessboardCornersSB(masked, cv::Size(board.cols, board.rows), again, cv::CALIB_CB_NORMALIZE_IMAGE)) {
            reason = found_twice(board);
            return false;
        }
    }
    return true;
}

// A grown grid in the spec's frame: cols x rows, transposed if it grew the
// other way round (the handedness is fixed later, normalise_orientation).
Grid spec_grid(const GrownGrid& gg, const BoardSpec& board)
{
    const bool turned = gg.cols != board.cols;
    Grid g(board.cols, board.rows);
    for (int j = 0; j < board.rows; ++j)
        for (int i = 0; i < board.cols; ++i) {
            const size_t k = turned ? size_t(i) * gg.cols + j : size_t(j) * gg.cols + i;
            if (gg.point[k] >= 0) g.set(i, j, gg.p[k]);
        }
    return g;
}

// Fits the corner model at a missing corner (i, j) from where its neighbours
// along both grid lines put it (as the validation predicts it); true, with
// `p`, only if the fit succeeds within the validation's tolerance of one of
// those predictions. `why`: the model's reason otherwise.
bool fit_missing(const cv::Mat& grey, const Grid& g, int i, int j, const DetectOptions& o, cv::Point2f& p,
                 std::string& why)
{
    std::vector<cv::Point2f> preds = predict_on_line(g, i, j, 0);
    const std::vector<cv::Point2f> other = predict_on_line(g, i, j, 1);
    preds.insert(preds.end(), other.begin(), other.end());
    if (preds.empty()) return false;
    cv::Point2f mean(0, 0);
    for (const cv::Point2f& q : preds) mean += q * (1.0f / float(preds.size()));
    Grid t = g;
    t.set(i, j, mean);
    const double square = local_square(t, i, j);
    const double limit = o.grid_tolerance * double(1 << line_ends(g, i, j)) * square;
    CornerRefineOptions ro;
    ro.half_window = std::min(o.subpix_window, int(0.4 * square));
    ro.step_i = grid_step(t, i, j, 1, 0);
    ro.step_j = grid_step(t, i, j, 0, 1);
    std::vector<cv::Point2f> starts{mean};
    starts.insert(starts.end(), preds.begin(), preds.end());
    for (const cv::Point2f& s : starts) {
        CornerFit fit;
        if (!refine_corner(grey, cv::Point2d(s), ro, fit)) {
            if (why.empty()) why = fit.reason;
            continue;
        }
        double err = 1e30;
        for (const cv::Point2f& q : preds) err = std::min(err, cv::norm(cv::Point2f(fit.p) - q));
        if (err <= limit) {
            p = cv::Point2f(fit.p);
            return true;
        }
        if (why.empty()) why = "its fit is off its neighbours' lines";
    }
    return false;
}

// A grid with the board's whole extent and a few corners missing (corners
// whose candidate failed the ring test: blur, JPEG, a foreshortened square):
// each missing corner is looked for with the corner model where its grid
// neighbours put it, never guessed. A corner not found there stays out of
// the board; the extent alone fixes the labels.
void complete_grid(const cv::Mat& grey, Grid& g, const DetectOptions& o)
{
    for (bool progress = true; progress && g.count() < g.cols * g.rows;) {
        progress = false;
        for (int j = 0; j < g.rows; ++j)
            for (int i = 0; i < g.cols; ++i) {
                if (g.in(i, j)) continue;
                cv::Point2f p;
                std::string why;
                if (fit_missing(grey, g, i, j, o, p, why)) {
                    g.set(i, j, p);
                    progress = true;
                }
            }
    }
}

// A board of its whole extent may lack at most this many corners: corners
// that cannot be measured (at the image's edge, the squeezed outer squares
// of a grazing view, under a reflection) are left out; more than that and
// the grid is not trusted to be the board.
int max_missing(const BoardSpec& board) { return std::max(1, board.corner_count() / 10); }

// Axcam's path (docs/detection.md): saddle candidates, grids grown by local
// topology, a grid of the board's extent with a few corners missing
// completed by the corner model where it finds them; exactly one grid of the
// spec's extent (either way round), none larger than the spec.
bool find_axcam(const cv::Mat& grey, const BoardSpec& board, const DetectOptions& o, Grid& g, std::string& reason)
{
    cv::Mat smoothed;
    const std::vector<SaddlePoint> pts = find_saddle_points(grey, SaddleOptions{}, &smoothed);
    const std::vector<GrownGrid> grids = grow_grids(pts, smoothed);
    int exact = 0;
    for (const GrownGrid& gg : grids) {
        const bool upright = gg.cols == board.cols && gg.rows == board.rows;
        const bool turned = gg.cols == board.rows && gg.rows == board.cols;
        const bool fits = (gg.cols <= board.cols && gg.rows <= board.rows) ||
                          (gg.cols <= board.rows && gg.rows <= board.cols);
        if (!fits) {
            reason = found_twice(board);
            return false;
        }
        if (!upright && !turned) continue;
        if (board.corner_count() - gg.count() > max_missing(board)) continue;
        Grid c = spec_grid(gg, board);
        complete_grid(grey, c, o);
        if (!exact) g = c;
        ++exact;
    }
    if (exact > 1 && o.reject_second_board) {
        reason = found_twice(board);
        return false;
    }
    if (!exact) {
        reason = grids.empty() ? not_found(board)
                               : not_found(board, "; the largest grid seen is " + std::to_string(grids[0].cols) + "x" +
                                                      std::to_string(grids[0].rows) + " with " +
                                                      std::to_string(grids[0].count()) + " corners");
        return false;
    }
    return true;
}

bool detect_checkerboard(const cv::Mat& grey, const BoardSpec& board, const DetectOptions& o, Grid& grid,
                         std::string& reason)
{
    Grid g(board.cols, board.rows);
    const bool ok = o.detector == Detector::opencv ? find_opencv(grey, board, o, g, reason)
                                                   : find_axcam(grey, board, o, g, reason);
    if (!ok) return false;
    grid = normalise_orientation(g, grey);
    if (!o.refine_checkerboard) return true;
    const Grid saddles = grid;
    refine(grey, grid, o.subpix_window, {}, board);
    // Axcam's detector: a corner the model rejects (sigma_px 0) keeps its
    // candidate's saddle, already sub-pixel; cornerSubPix's window at a
    // rim corner of small squares reaches the dark surround and drags it by
    // pixels (3-4 px seen on fisheye190-vga)
    if (o.detector == Detector::axcam)
        for (size_t k = 0; k < grid.p.size(); ++k)
            if (grid.sigma[k] == 0) grid.p[k] = saddles.p[k];
    return true;
}

// Keeps the markers whose id passes `keep`.
template <class Keep>
void keep_markers(std::vector<std::vector<cv::Point2f>>& markers, std::vector<int>& ids, Keep keep)
{
    std::vector<std::vector<cv::Point2f>> m2;
    std::vector<int> i2;
    for (size_t k = 0; k < ids.size(); ++k)
        if (keep(ids[k])) {
            m2.push_back(markers[k]);
            i2.push_back(ids[k]);
        }
    markers.swap(m2);
    ids.swap(i2);
}

// A marker id seen more than once: a second board when many are (false with
// `reason`), a misread marker (grazing views, the rim) when one or two are.
// The copies of a misread id cannot be told apart: all of them are dropped.
bool drop_repeated(std::vector<std::vector<cv::Point2f>>& markers, std::vector<int>& ids, std::string& reason)
{
    std::map<int, int> seen;
    for (int id : ids) seen[id]++;
    int repeated = 0;
    for (const auto& e : seen) repeated += e.second > 1;
    if (repeated > std::max<int>(2, int(seen.size()) / 5)) {
        reason = "board found twice (" + std::to_string(repeated) + " markers seen more than once)";
        return false;
    }
    keep_markers(markers, ids, [&](int id) { return seen[id] == 1; });
    return true;
}

// The board's markers in the image, each id once; false with `reason` if
// there is none or the board is seen twice.
bool find_board_markers(const cv::Mat& grey, const cv::Ptr<cv::aruco::CharucoBoard>& cb,
                        std::vector<std::vector<cv::Point2f>>& markers, std::vector<int>& ids, std::string& reason)
{
    cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
    std::vector<std::vector<cv::Point2f>> rejected;
    cv::aruco::detectMarkers(grey, cb->dictionary, markers, ids, params, rejected);
    // Markers of the dictionary that are not on this board (other objects,
    // another board) say nothing about this one.
    const int board_markers = int(cb->ids.size());
    keep_markers(markers, ids, [&](int id) { return id >= 0 && id < board_markers; });
    if (!drop_repeated(markers, ids, reason)) return false;
    if (!ids.empty()) cv::aruco::refineDetectedMarkers(grey, cb, markers, ids, rejected);
    if (!drop_repeated(markers, ids, reason)) return false;
    if (ids.empty()) {
        reason = "board not found (no marker of the board)";
        return false;
    }
    return true;
}

// The markers' places on the board, in squares (charuco_labels.hpp).
CharucoLayout charuco_layout(const cv::aruco::CharucoBoard& cb, const BoardSpec& board)
{
    CharucoLayout l;
    l.square.resize(cb.ids.size());
    l.object.resize(cb.ids.size());
    for (size_t k = 0; k < cb.ids.size(); ++k) {
        const size_t id = size_t(cb.ids[k]);
        cv::Point2f centre(0, 0);
        for (const cv::Point3f& q : cb.objPoints[k]) {
            l.object[id].push_back(cv::Point2f(q.x, q.y) * float(1 / board.square_m));
            centre += 0.25f * l.object[id].back();
        }
        l.square[id] = cv::Point2i(int(std::floor(centre.x)), int(std::floor(centre.y)));
    }
    return l;
}

// The corners interpolateCornersCharuco puts between the read markers (each
// needs two of its markers), by id.
bool interpolated_corners(const cv::Mat& grey, const cv::Ptr<cv::aruco::CharucoBoard>& cb, const BoardSpec& board,
                          const std::vector<std::vector<cv::Point2f>>& markers, const std::vector<int>& ids, Grid& g,
                          std::string& reason)
{
    std::vector<cv::Point2f> cc;
    std::vector<int> cids;
    // A flat image: OpenCV's own cornerSubPix of the interpolated corners then
    // leaves them where the markers' homographies put them (refine() starts there).
    cv::aruco::interpolateCornersCharuco(markers, ids, cv::Mat(grey.size(), CV_8UC1, cv::Scalar(128)), cb, cc, cids);
    for (size_t k = 0; k < cids.size(); ++k) {
        const int id = cids[k];
        if (id < 0 || id >= board.corner_count() || g.has[size_t(id)]) {
            reason = "validation: corner id " + std::to_string(id) + " repeated or out of range";
            return false;
        }
        // CharucoBoard's corner id lies at ((id % cols) + 1, (id / cols) + 1)
        // squares, y down the drawn board: board.hpp's frame shifted by one
        // square, so the ids coincide; checked here in case OpenCV changes.
        const cv::Point3f& q = cb->chessboardCorners[size_t(id)];
        if (std::fabs(q.x - float(board.square_m) - float(board.corner_x(id))) > 1e-4f * float(board.square_m) ||
            std::fabs(q.y - float(board.square_m) - float(board.corner_y(id))) > 1e-4f * float(board.square_m))
            throw std::logic_error("OpenCV's ChArUco corner layout differs from board.hpp's");
        g.p[size_t(id)] = cc[k];
        g.has[size_t(id)] = 1;
    }
    return true;
}

// The union of the grid's corners and the markers-only ones. A corner both
// have must be the same within half a grid step (else one of the two labels
// is wrong: rejected); the grid's candidate is kept. A markers-only corner
// within half a step of another label's grid corner is left out: the grid's
// labels are confirmed by two markers' grids, while the markers'
// homographies put corners of steep views some pixels off.
bool merge_corners(Grid& grid, const Grid& interp, double marker_square, std::string& reason)
{
    const Grid labelled = grid;
    // the shortest step to a grid neighbour: a foreshortened board's squares
    // are short along one axis only
    auto step = [&](int k) {
        const int i = k % labelled.cols, j = k / labelled.cols;
        double s = 1e300;
        for (const auto& d : {cv::Point(1, 0), cv::Point(-1, 0), cv::Point(0, 1), cv::Point(0, -1)})
            if (labelled.in(i + d.x, j + d.y)) s = std::min(s, cv::norm(labelled.at(i + d.x, j + d.y) - labelled.at(i, j)));
        return s < 1e300 ? s : marker_square;
    };
    for (int j = 0; j < grid.rows; ++j)
        for (int i = 0; i < grid.cols; ++i) {
            if (!interp.in(i, j)) continue;
            const int id = j * grid.cols + i;
            const cv::Point2f p = interp.at(i, j);
            if (labelled.in(i, j)) {
                const double d = cv::norm(labelled.at(i, j) - p);
                if (d <= 0.5 * step(id)) continue;
                reason = "validation: the markers and the corner grid put corner " + std::to_string(id) + " " +
                         std::to_string(int(std::lround(d))) + " px apart";
                return false;
            }
            bool taken = false;
            for (int k = 0; k < labelled.cols * labelled.rows && !taken; ++k)
                taken = labelled.has[size_t(k)] && cv::norm(labelled.p[size_t(k)] - p) <= 0.5 * step(k);
            if (!taken) grid.set(i, j, p);
        }
    return true;
}

// Whether (i, j) has two neighbours along a grid line through it that
// validate_grid can judge it by.
bool judgeable(const Grid& g, int i, int j)
{
    for (int a = 0; a < 2; ++a) {
        const int di = a == 0, dj = a == 1;
        const bool m1 = g.in(i - di, j - dj), p1 = g.in(i + di, j + dj);
        if ((m1 && p1) || (m1 && g.in(i - 2 * di, j - 2 * dj)) || (p1 && g.in(i + 2 * di, j + 2 * dj))) return true;
    }
    return false;
}

// Drops the grid-only corners (not also put there by two markers) that no
// grid line checks: a stray candidate left alone by the refinement would
// otherwise go unjudged.
void drop_unjudged(Grid& g, const Grid& interp)
{
    for (bool again = true; again;) {
        again = false;
        for (int j = 0; j < g.rows; ++j)
            for (int i = 0; i < g.cols; ++i)
                if (g.in(i, j) && !interp.in(i, j) && !judgeable(g, i, j)) {
                    g.has[size_t(j) * g.cols + i] = 0;
                    again = true;
                }
    }
}

constexpr double kMaxCharucoSigma = 0.09;  // px per axis, the refinement's sigma_px

// ChArUco (docs/detection.md): the read markers label the saddle grid
// (charuco_labels.hpp); the corners OpenCV interpolates between markers are
// kept where the grid does not reach; then the corner model.
bool detect_charuco(const cv::Mat& grey, const BoardSpec& board, const DetectOptions& o, Grid& grid,
                    std::string& reason)
{
    const int dict_id = aruco_dictionary_id(board.dictionary);
    if (dict_id < 0) throw std::invalid_argument("unknown ArUco dictionary " + board.dictionary);
    const cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(dict_id);
    const cv::Ptr<cv::aruco::CharucoBoard> cb = cv::aruco::CharucoBoard::create(
        board.cols + 1, board.rows + 1, float(board.square_m), float(board.marker_m), dict);
    std::vector<std::vector<cv::Point2f>> markers;
    std::vector<int> ids;
    if (!find_board_markers(grey, cb, markers, ids, reason)) return false;
    Grid interp(board.cols, board.rows);
    if (!interpolated_corners(grey, cb, board, markers, ids, interp, reason)) return false;
    cv::Mat smoothed;
    const std::vector<SaddlePoint> points = find_saddle_points(grey, SaddleOptions{}, &smoothed);
    std::vector<ReadMarker> read;
    double marker_square = 1e9;
    for (size_t k = 0; k < ids.size(); ++k) {
        read.push_back({ids[k], markers[k]});
        marker_square = std::min(marker_square, cv::norm(markers[k][0] - markers[k][1]) * board.square_m / board.marker_m);
    }
    Grid g(board.cols, board.rows);
    if (!label_charuco_grid(points, smoothed, board, charuco_layout(*cb, board), read, g, reason)) return false;
    if (!merge_corners(g, interp, marker_square, reason)) return false;
    grid = g;
    if (g.count() == 0) {
        reason = ids.size() == 1 ? "board not found (1 marker read: a corner's label needs two markers that agree)"
                                 : "board not found (" + std::to_string(ids.size()) + " markers, no corner between them)";
        return false;
    }
    refine(grey, grid, o.subpix_window, markers, board);
    // The corner model's own uncertainty: on the rendered 752x480 190-degree
    // views the corners it puts above 0.09 px per axis (3 % of them) hold
    // every one that is more than 0.5 px off (docs/detection.md); a partial
    // board does without them.
    for (size_t k = 0; k < grid.has.size(); ++k)
        if (grid.sigma[k] > kMaxCharucoSigma) grid.has[k] = 0;
    drop_unjudged(grid, interp);
    return true;
}

}  // namespace

Detector parse_detector(const std::string& name)
{
    if (name == "axcam") return Detector::axcam;
    if (name == "opencv") return Detector::opencv;
    throw std::invalid_argument("unknown detector '" + name + "' (axcam or opencv)");
}

const char* to_string(Detector d) { return d == Detector::opencv ? "opencv" : "axcam"; }

namespace {

// The validation (grid.hpp). A partial board (ChArUco) may lose the corner
// furthest off its grid lines and be judged again, up to one corner in 20
// (at least one): a single corner refined onto the wrong feature then costs
// the view one corner, not the whole view; more means the grid itself is
// wrong, and the view is rejected. A plain board is judged once.
bool validate_corners(Grid& grid, const BoardSpec& board, const DetectOptions& o, std::vector<Corner>& corners,
                      std::string& reason)
{
    const int may_drop = board.kind == BoardSpec::Charuco ? std::max(1, grid.count() / 20) : 0;
    const int need = std::min(o.min_corners, board.corner_count());
    for (int dropped = 0;; ++dropped) {
        int bad = -1;
        if (validate_grid(grid, o.grid_tolerance, reason, nullptr, &bad)) break;
        if (bad < 0 || dropped >= may_drop || grid.count() - 1 < need) return false;
        grid.has[size_t(bad)] = 0;
    }
    reason.clear();
    corners = to_corners(grid, board);
    return true;
}

}  // namespace

bool corners_usable(const std::vector<Corner>& corners, const cv::Mat& grey, const BoardSpec& board,
                    const DetectOptions& o, std::string& reason)
{
    for (const Corner& c : corners)
        if (!std::isfinite(c.u) || !std::isfinite(c.v) || c.u < -0.5 || c.v < -0.5 || c.u > grey.cols - 0.5 ||
            c.v > grey.rows - 0.5) {
            reason = "validation: a corner outside the image";
            return false;
        }
    const int need = std::min(o.min_corners, board.corner_count());
    if (int(corners.size()) < need) {
        reason = "too few corners (" + std::to_string(corners.size()) + " < " + std::to_string(need) + ")";
        return false;
    }
    return true;
}

bool detect_view(const cv::Mat& grey_in, const BoardSpec& board, const DetectOptions& o, std::vector<Corner>& corners,
                 std::string& reason)
{
    corners.clear();
    reason.clear();
    if (grey_in.empty() || grey_in.type() != CV_8UC1) {
        reason = "not an 8-bit grey image";
        return false;
    }
    if (board.cols < 2 || board.rows < 2 || !(board.square_m > 0)) throw std::invalid_argument("bad board spec");
    const cv::Mat& grey = grey_in;
    if (board.kind == BoardSpec::AprilGrid) return detect_aprilgrid(grey, board, o, corners, reason);
    Grid grid(board.cols, board.rows);
    const bool found = board.kind == BoardSpec::Charuco ? detect_charuco(grey, board, o, grid, reason)
                                                        : detect_checkerboard(grey, board, o, grid, reason);
    if (grid.cols == board.cols && grid.rows == board.rows) corners = to_corners(grid, board);
    if (!found) return false;
    if (grid.cols != board.cols || grid.rows != board.rows) {
        reason = "internal: grid size changed";
        return false;
    }
    if (!corners_usable(corners, grey, board, o, reason)) return false;
    return validate_corners(grid, board, o, corners, reason);
}

namespace {

std::string size_text(const cv::Size& s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

// The session's image size: the one most readable images have (a session is
// one camera; a stray image of another size must not decide it). Throws,
// naming every image with its reason, when none could be read, and naming
// the sizes when two or more are equally common (no camera to prefer).
cv::Size session_size(const std::vector<cv::Size>& sizes, const std::vector<ImageStatus>& status)
{
    std::map<std::pair<int, int>, std::vector<size_t>> by_size;
    for (size_t k = 0; k < sizes.size(); ++k)
        if (!sizes[k].empty()) by_size[{sizes[k].width, sizes[k].height}].push_back(k);
    if (by_size.empty()) {
        std::string m = "none of the " + std::to_string(status.size()) + " image(s) could be read:";
        for (const ImageStatus& st : status) m += "\n  " + st.reason.substr(st.reason.rfind("unreadable: ", 0) ? 0 : 12);
        throw std::runtime_error(m);
    }
    size_t most = 0, tied = 0;
    for (const auto& [size, images] : by_size) {
        if (images.size() > most) most = images.size(), tied = 0;
        if (images.size() == most) ++tied;
    }
    if (tied == 1)
        for (const auto& [size, images] : by_size)
            if (images.size() == most) return cv::Size(size.first, size.second);
    std::string m = "the images have " + std::to_string(by_size.size()) +
                    " sizes and none is the majority (a session is one camera, one size):";
    for (const auto& [size, images] : by_size) {
        m += "\n  " + size_text(cv::Size(size.first, size.second)) + ":";
        for (size_t k : images) m += " " + status[k].image;
    }
    throw std::runtime_error(m);
}

// One image's detection into st; its corners when used.
std::vector<Corner> detect_one(const cv::Mat& grey, const BoardSpec& board, const DetectOptions& o, ImageStatus& st)
{
    std::vector<Corner> corners;
    std::string reason;
    try {
        st.used = detect_view(grey, board, o, corners, reason);
    } catch (const cv::Exception& e) {
        // OpenCV refusing one odd image (e.g. far too small) must not end the run
        st.used = false;
        corners.clear();
        reason = std::string("detection failed: ") + e.what();
    }
    st.corners = int(corners.size());
    st.reason = reason;
    return corners;
}

}  // namespace

Detection detect_images(const std::vector<std::string>& paths, const BoardSpec& board, const DetectOptions& o)
{
    Detection d;
    d.status.resize(paths.size());
    std::vector<cv::Size> sizes(paths.size());  // empty: unreadable
    std::vector<std::vector<Corner>> found(paths.size());
    // Image k is read and searched by whichever worker takes it; its results
    // land in slot k, so everything below is in path order whatever the
    // thread count.
    auto one = [&](size_t k) {
        ImageStatus& st = d.status[k];
        st.image = paths[k];
        Image img;
        try {
            img = read_image(paths[k], true);
        } catch (const std::exception& e) {
            st.reason = std::string("unreadable: ") + e.what();
        }
        if (!img.pixels.empty()) {
            const cv::Mat grey(int(img.height), int(img.width), CV_8UC1, img.pixels.data());
            sizes[k] = grey.size();
            found[k] = detect_one(grey, board, o, st);
        }
    };
    const size_t hardware = std::max(1u, std::thread::hardware_concurrency());
    const size_t workers = std::min(paths.size(), o.threads > 0 ? size_t(o.threads) : hardware);
    if (workers <= 1) {
        for (size_t k = 0; k < paths.size(); ++k) one(k);
    } else {
        // One image per worker at a time, OpenCV single-threaded inside
        // (docs/detection.md: images in parallel beat OpenCV's own threads).
        const int cv_threads = cv::getNumThreads();
        cv::setNumThreads(1);
        std::atomic<size_t> next{0};
        std::vector<std::exception_ptr> failed(paths.size());
        std::vector<std::thread> pool;
        for (size_t w = 0; w < workers; ++w)
            pool.emplace_back([&] {
                for (size_t k; (k = next++) < paths.size();) {
                    try {
                        one(k);
                    } catch (...) {
                        failed[k] = std::current_exception();
                    }
                }
            });
        for (std::thread& t : pool) t.join();
        cv::setNumThreads(cv_threads);
        for (const std::exception_ptr& e : failed)
            if (e) std::rethrow_exception(e);  // the first in path order, as serially
    }
    const cv::Size size = session_size(sizes, d.status);
    const size_t same = size_t(std::count(sizes.begin(), sizes.end(), size));
    d.observations.image_width = size.width;
    d.observations.image_height = size.height;
    std::map<std::string, int> names;
    for (size_t k = 0; k < paths.size(); ++k) {
        ImageStatus& st = d.status[k];
        if (!sizes[k].empty() && sizes[k] != size) {
            st.used = false;
            st.reason = "image is " + size_text(sizes[k]) + ", the other " + std::to_string(same) + " image(s) " +
                        size_text(size) + " (a session is one camera)";
        }
        if (st.used) {
            std::string name = std::filesystem::path(paths[k]).stem().string();
            // two files with the same stem (other folders): keep names unique
            const int n = ++names[name];
            if (n > 1) name += "-" + std::to_string(n);
            d.observations.views.push_back({name, std::move(found[k])});
        }
        if (o.verbosity > 0)
            std::fprintf(stderr, "detect: %s: %s, %d corners%s%s\n", paths[k].c_str(), st.used ? "used" : "rejected",
                         st.corners, st.reason.empty() ? "" : ": ", st.reason.c_str());
    }
    return d;
}

}  // namespace axcam
