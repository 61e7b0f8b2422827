// detect_aprilgrid.cpp — see detect_aprilgrid.hpp and docs/detection.md.
#include "vision/detect_aprilgrid.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

namespace axcam {

namespace {

// The neighbour check's tolerance, in tag edges (an interior tag; doubled per
// axis along which its neighbours lie on one side only). A tag given another
// tag's id is at least one pitch (1 + spacing tags) off.
constexpr double kTagTolerance = 0.15;

// A refined corner that moved further than this from the tag detector's is
// not used (cornerSubPix pulled onto another edge), px.
constexpr double kMaxRefineShift = 1.5;

double cross(const cv::Point2f& a, const cv::Point2f& b) { return double(a.x) * b.y - double(a.y) * b.x; }

double edge_px(const TagSeen& t)
{
    double sum = 0;
    for (int q = 0; q < 4; ++q) sum += cv::norm(t.p[size_t((q + 1) % 4)] - t.p[size_t(q)]);
    return sum / 4;
}

// Corner q (0..3, TagSeen's order) of tag (c, r) in the chart, in tag edges.
cv::Point2d tag_corner(const BoardSpec& b, int c, int r, int q)
{
    const double pitch = 1 + b.spacing;
    return {c * pitch + double(q == 1 || q == 2), r * pitch + double(q >= 2)};
}

// The board's tags in the image: ids on the board, each once, corners in
// TagSeen's order. OpenCV gives a marker's corners clockwise from the top-left
// of its drawn image; the printed tag is that image turned by a half turn
// (board.hpp), so OpenCV's corner k is the printed tag's corner (k + 2) % 4.
std::vector<TagSeen> find_tags(const cv::Mat& grey, const BoardSpec& board)
{
    const cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_APRILTAG_36h11);
    cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
    params->markerBorderBits = 2;  // Kalibr's black border
    std::vector<std::vector<cv::Point2f>> quads;
    std::vector<int> ids;
    cv::aruco::detectMarkers(grey, dict, quads, ids, params);
    const int tags_c = board.cols / 2, tags_r = board.rows / 2;
    std::vector<TagSeen> out;
    for (size_t k = 0; k < ids.size(); ++k) {
        if (ids[k] < 0 || ids[k] >= tags_c * tags_r) continue;  // a tag that is not on this board
        TagSeen t;
        t.id = ids[k];
        t.c = t.id % tags_c;
        t.r = tags_r - 1 - t.id / tags_c;
        for (int q = 0; q < 4; ++q) t.p[size_t(q)] = quads[k][size_t((q + 2) % 4)];
        out.push_back(t);
    }
    return out;
}

// An id seen more than once: a second board (or a copy) when many are (false
// with `reason`); a misread tag when one or two are, and then every copy is
// dropped (which one is right cannot be told).
bool drop_repeated_tags(std::vector<TagSeen>& tags, std::string& reason)
{
    std::map<int, int> copies;
    for (const TagSeen& t : tags) copies[t.id]++;
    int repeated = 0;
    for (const auto& [id, n] : copies) repeated += n > 1;
    if (repeated > std::max<int>(2, int(copies.size()) / 5)) {
        reason = "board found twice (" + std::to_string(repeated) + " tags seen more than once)";
        return false;
    }
    tags.erase(std::remove_if(tags.begin(), tags.end(), [&](const TagSeen& t) { return copies[t.id] > 1; }),
               tags.end());
    return true;
}

bool neighbours(const TagSeen& a, const TagSeen& b)
{
    return &a != &b && std::abs(a.c - b.c) <= 1 && std::abs(a.r - b.r) <= 1;
}

// Tags with no neighbouring tag found cannot be checked against the board:
// dropped (a misread tag, a stray one) rather than trusted.
void drop_isolated(std::vector<TagSeen>& tags)
{
    std::vector<TagSeen> kept;
    for (const TagSeen& t : tags)
        if (std::any_of(tags.begin(), tags.end(), [&](const TagSeen& n) { return neighbours(t, n); }))
            kept.push_back(t);
    tags.swap(kept);
}

// A convex quad whose corners turn clockwise in the image (y down): the
// printed tag seen from the chart's front.
bool turns_like_front(const TagSeen& t)
{
    for (int q = 0; q < 4; ++q) {
        const cv::Point2f e0 = t.p[size_t((q + 1) % 4)] - t.p[size_t(q)];
        const cv::Point2f e1 = t.p[size_t((q + 2) % 4)] - t.p[size_t((q + 1) % 4)];
        if (!(cross(e0, e1) > 0)) return false;
    }
    return true;
}

// Fits u and v as functions of the chart point (in tag edges, relative to
// `origin`): quadratics when the points allow (they follow a fisheye's
// bending over a few tags), else a homography. Predicts `at`.
bool predict(const std::vector<cv::Point2d>& chart, const std::vector<cv::Point2f>& image, const cv::Point2d& origin,
             const std::array<cv::Point2d, 4>& at, std::array<cv::Point2f, 4>& out)
{
    cv::Mat A(int(chart.size()), 6, CV_64F), bu(int(chart.size()), 1, CV_64F), bv(int(chart.size()), 1, CV_64F);
    for (size_t k = 0; k < chart.size(); ++k) {
        const double x = chart[k].x - origin.x, y = chart[k].y - origin.y;
        const double row[6] = {1, x, y, x * x, x * y, y * y};
        for (int n = 0; n < 6; ++n) A.at<double>(int(k), n) = row[n];
        bu.at<double>(int(k)) = image[k].x;
        bv.at<double>(int(k)) = image[k].y;
    }
    cv::Mat w;
    if (A.rows >= 12) cv::SVD::compute(A, w);
    if (A.rows >= 12 && w.at<double>(5) > 1e-3 * w.at<double>(0)) {
        cv::Mat xu, xv;
        cv::solve(A, bu, xu, cv::DECOMP_SVD);
        cv::solve(A, bv, xv, cv::DECOMP_SVD);
        for (size_t q = 0; q < 4; ++q) {
            const double x = at[q].x - origin.x, y = at[q].y - origin.y;
            const double row[6] = {1, x, y, x * x, x * y, y * y};
            double u = 0, v = 0;
            for (int n = 0; n < 6; ++n) {
                u += row[n] * xu.at<double>(n);
                v += row[n] * xv.at<double>(n);
            }
            out[q] = cv::Point2f(float(u), float(v));
        }
        return true;
    }
    std::vector<cv::Point2f> src;
    for (const cv::Point2d& p : chart) src.push_back(cv::Point2f(float(p.x - origin.x), float(p.y - origin.y)));
    const cv::Mat H = cv::findHomography(src, image, 0);
    if (H.empty()) return false;
    std::vector<cv::Point2f> q_in, q_out;
    for (const cv::Point2d& p : at) q_in.push_back(cv::Point2f(float(p.x - origin.x), float(p.y - origin.y)));
    cv::perspectiveTransform(q_in, q_out, H);
    for (size_t q = 0; q < 4; ++q) out[q] = q_out[q];
    return true;
}

// Tag `t` against the model of its neighbouring tags' corners: the largest
// distance of its corners from their prediction, in t's edges (< 0: no model).
// *open: the axes along which the neighbours lie on one side only.
double neighbour_error(const TagSeen& t, const std::vector<TagSeen>& tags, const BoardSpec& board, int* open)
{
    std::vector<cv::Point2d> chart;
    std::vector<cv::Point2f> image;
    bool left = false, right = false, up = false, down = false;
    for (const TagSeen& n : tags) {
        if (!neighbours(t, n)) continue;
        left |= n.c < t.c, right |= n.c > t.c, up |= n.r < t.r, down |= n.r > t.r;
        for (int q = 0; q < 4; ++q) {
            chart.push_back(tag_corner(board, n.c, n.r, q));
            image.push_back(n.p[size_t(q)]);
        }
    }
    *open = int(!(left && right)) + int(!(up && down));
    if (chart.size() < 4) return -1;
    std::array<cv::Point2d, 4> at;
    for (int q = 0; q < 4; ++q) at[size_t(q)] = tag_corner(board, t.c, t.r, q);
    std::array<cv::Point2f, 4> pred;
    if (!predict(chart, image, at[0], at, pred)) return -1;
    double worst = 0;
    for (size_t q = 0; q < 4; ++q) worst = std::max(worst, cv::norm(pred[q] - t.p[q]));
    return worst / edge_px(t);
}

// cornerSubPix on every tag corner. The corner is an X-junction of the tag's
// black border, the gap-crossing square and the two white gaps only out to
// min(border, gap) = min(0.2, spacing) tag edges: the window stays inside.
// A corner the refinement moved far is dropped (flag false).
void refine_tags(const cv::Mat& grey, const BoardSpec& board, int window, std::vector<TagSeen>& tags,
                 std::vector<std::array<bool, 4>>& good)
{
    const cv::TermCriteria term(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 0.001);
    good.assign(tags.size(), {true, true, true, true});
    for (size_t k = 0; k < tags.size(); ++k) {
        const int half = std::min(window, int(0.8 * std::min(0.2, board.spacing) * edge_px(tags[k])));
        if (half < 2) continue;
        std::vector<cv::Point2f> pts(tags[k].p.begin(), tags[k].p.end());
        cv::cornerSubPix(grey, pts, cv::Size(half, half), cv::Size(-1, -1), term);
        for (size_t q = 0; q < 4; ++q) {
            good[k][q] = cv::norm(pts[q] - tags[k].p[q]) <= kMaxRefineShift;
            tags[k].p[q] = pts[q];
        }
    }
}

std::vector<Corner> tag_corners(const std::vector<TagSeen>& tags, const std::vector<std::array<bool, 4>>& good,
                                const BoardSpec& board)
{
    std::map<int, Corner> by_id;
    static const int di[4] = {0, 1, 1, 0}, dj[4] = {0, 0, 1, 1};
    for (size_t k = 0; k < tags.size(); ++k)
        for (size_t q = 0; q < 4; ++q) {
            if (!good.empty() && !good[k][q]) continue;
            const int id = (2 * tags[k].r + dj[q]) * board.cols + 2 * tags[k].c + di[q];
            by_id[id] = Corner{board.corner_x(id), board.corner_y(id), tags[k].p[q].x, tags[k].p[q].y};
        }
    std::vector<Corner> out;
    for (const auto& [id, c] : by_id) out.push_back(c);
    return out;
}

}  // namespace

bool validate_tags(const std::vector<TagSeen>& tags, const BoardSpec& board, double tolerance, std::string& reason)
{
    for (const TagSeen& t : tags)
        if (!turns_like_front(t)) {
            reason = "validation: tag " + std::to_string(t.id) +
                     " folded or seen mirrored (corners labelled against the chart's handedness)";
            return false;
        }
    for (const TagSeen& t : tags) {
        int open = 0;
        const double err = neighbour_error(t, tags, board, &open);
        if (err < 0) continue;  // no neighbour to judge it by
        if (!(err <= tolerance * (1 << open))) {
            char buf[200];
            std::snprintf(buf, sizeof buf, "validation: tag %d is %.2f tag edges off its neighbouring tags' grid",
                          t.id, err);
            reason = buf;
            return false;
        }
    }
    return true;
}

bool detect_aprilgrid(const cv::Mat& grey, const BoardSpec& board, const DetectOptions& o,
                      std::vector<Corner>& corners, std::string& reason)
{
    corners.clear();
    std::vector<TagSeen> tags = find_tags(grey, board);
    if (tags.empty()) {
        reason = "board not found (no tag of the board)";
        return false;
    }
    if (!drop_repeated_tags(tags, reason)) return false;
    drop_isolated(tags);
    corners = tag_corners(tags, {}, board);
    if (!validate_tags(tags, board, kTagTolerance, reason)) return false;
    std::vector<std::array<bool, 4>> good;
    refine_tags(grey, board, o.subpix_window, tags, good);
    corners = tag_corners(tags, good, board);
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

}  // namespace axcam
