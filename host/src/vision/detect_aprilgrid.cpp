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

// The neighbour check's tolerance, in tag edges. A tag given another tag's id
// is at least one pitch (1 + spacing tags) off.
constexpr double kTagTolerance = 0.25;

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

// Mean grey of a 3 x 3 px patch at p (bilinear).
double patch(const cv::Mat& grey, const cv::Point2f& p)
{
    cv::Mat out;
    cv::getRectSubPix(grey, cv::Size(3, 3), p, out, CV_32F);
    return cv::mean(out)[0];
}

// The tag corner at p[q] (p clockwise) is an X-junction: dark towards the
// quad (the tag's border) and away from it (the gap-crossing square), bright
// along the two edges' outsides (the gaps), alike, sampled at `d` px.
bool x_junction(const cv::Mat& grey, const std::array<cv::Point2f, 4>& p, size_t q, double d)
{
    auto unit = [](cv::Point2f v) { return v * float(1 / std::max(1e-9, cv::norm(v))); };
    const cv::Point2f e1 = unit(p[(q + 1) % 4] - p[q]), e2 = unit(p[(q + 3) % 4] - p[q]);
    const float k = float(0.7 * d);
    const double in = patch(grey, p[q] + k * (e1 + e2)), across = patch(grey, p[q] - k * (e1 + e2));
    const double gap1 = patch(grey, p[q] + k * (e1 - e2)), gap2 = patch(grey, p[q] - k * (e1 - e2));
    const double contrast = (gap1 + gap2) / 2 - (in + across) / 2;
    // both dark sides alike, both bright ones alike (a rim or an edge across
    // the window darkens one of them)
    return contrast > 10 && std::fabs(gap1 - gap2) <= 0.2 * contrast && std::fabs(in - across) <= 0.2 * contrast;
}

// cornerSubPix on a quad's corners. A tag corner is an X-junction of the
// tag's black border, the gap-crossing square and the two white gaps only out
// to min(border, gap) = min(0.2, spacing) of the shorter of its two edges (a
// tag seen at a grazing angle is narrow one way): the windows stay inside.
// The contour's corners are 2-5 px off (the crossing squares touch them): a
// first pass with the largest window that stays inside, then one of at most
// `window`. A corner that left its first window or is no X-junction across it
// is flagged false (and keeps its start).
void refine_quad(const cv::Mat& grey, const BoardSpec& board, int window, std::array<cv::Point2f, 4>& p,
                 std::array<bool, 4>& good)
{
    const cv::TermCriteria term(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 0.001);
    std::array<cv::Point2f, 4> r = p;
    std::array<double, 4> clean;
    for (size_t q = 0; q < 4; ++q) {
        const double edge = std::min(cv::norm(p[(q + 1) % 4] - p[q]), cv::norm(p[(q + 3) % 4] - p[q]));
        clean[q] = std::min(0.2, board.spacing) * edge;
        const int wide = int(0.8 * clean[q]), fine = std::min(window, wide);
        good[q] = false;
        if (fine < 2) continue;
        std::vector<cv::Point2f> one{p[q]};
        cv::cornerSubPix(grey, one, cv::Size(wide, wide), cv::Size(-1, -1), term);
        cv::cornerSubPix(grey, one, cv::Size(fine, fine), cv::Size(-1, -1), term);
        const cv::Point2f d = one[0] - p[q];
        good[q] = std::fabs(d.x) < wide && std::fabs(d.y) < wide;
        if (good[q]) r[q] = one[0];
    }
    // the whole window an X-junction: nothing else (the image circle's rim, a
    // shadow's edge) in it to pull the corner
    for (size_t q = 0; q < 4; ++q)
        good[q] = good[q] && x_junction(grey, r, q, 0.4 * clean[q]) && x_junction(grey, r, q, 0.8 * clean[q]);
    p = r;
}

// decode_tag's answers other than an id: no tag (no black ring around
// brighter cells), or a tag whose code could not be read.
constexpr int kNoTag = -1, kUnread = -2;

// Reads the 36h11 code of the quad p (clockwise in the image, corner 0 taken
// as the marker's top-left): 10 x 10 cells, the outer two rings black. On
// success p is turned so that p[0] is the drawn marker's top-left corner (as
// cv::aruco::detectMarkers orders a marker) and the id is returned. The cells
// are read through the homography of the corners: near a fisheye's rim the
// tag bends more than that within its own area and the code cannot be read
// (kUnread), though the quad is plainly a tag.
int decode_tag(const cv::Mat& grey, const cv::aruco::Dictionary& dict, std::array<cv::Point2f, 4>& p)
{
    const cv::Point2f square[4] = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
    const cv::Mat H = cv::getPerspectiveTransform(square, p.data());
    std::vector<cv::Point2f> at, img;
    for (int y = 0; y < 10; ++y)
        for (int x = 0; x < 10; ++x)
            for (int s = 0; s < 9; ++s) at.push_back(cv::Point2f(x + 0.3f + 0.2f * (s % 3), y + 0.3f + 0.2f * (s / 3)));
    cv::perspectiveTransform(at, img, H);
    std::vector<double> cell(100, 0), ring, data;
    for (size_t k = 0; k < img.size(); ++k) cell[k / 9] += patch(grey, img[k]) / 9;
    for (int k = 0; k < 100; ++k) {
        const int x = k % 10, y = k / 10;
        (x < 2 || y < 2 || x >= 8 || y >= 8 ? ring : data).push_back(cell[size_t(k)]);
    }
    std::sort(ring.begin(), ring.end());
    std::vector<double> sorted = data;
    std::sort(sorted.begin(), sorted.end());
    const double black = ring[ring.size() / 2], white = sorted[sorted.size() * 9 / 10];
    if (!(white - black > 20)) return kNoTag;
    const double threshold = (black + white) / 2;
    if (std::count_if(ring.begin(), ring.end(), [&](double v) { return v > threshold; }) > 3) return kNoTag;
    cv::Mat bits(6, 6, CV_8UC1);
    for (int k = 0; k < 36; ++k) bits.at<uint8_t>(k / 6, k % 6) = data[size_t(k)] > threshold;
    int id = -1, rotation = 0;
    if (!dict.identify(bits, id, rotation, 0.6)) return kUnread;
    std::rotate(p.begin(), p.begin() + (4 - rotation) % 4, p.end());
    return id;
}

// The board's tags in the image, corners in TagSeen's order and refined;
// `unread` receives the quads that are tags whose code could not be read
// (id -1, corners clockwise from any one).
// Every quad
// cv::aruco::detectMarkers finds (the ones it decoded and the ones it
// rejected) is refined first and then decoded here: its own decoding reads
// the cells from the contour's corners, which the crossing squares pull off by
// half a cell on foreshortened tags. The printed tag is the drawn marker
// turned by a half turn (board.hpp), so the drawn corner k is the printed
// tag's corner (k + 2) % 4.
std::vector<TagSeen> find_tags(const cv::Mat& grey, const BoardSpec& board, int window,
                               std::vector<TagSeen>& unread)
{
    const cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_APRILTAG_36h11);
    cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
    params->markerBorderBits = 2;  // Kalibr's black border
    std::vector<std::vector<cv::Point2f>> quads, rejected;
    std::vector<int> ids;
    cv::aruco::detectMarkers(grey, dict, quads, ids, params, rejected);
    quads.insert(quads.end(), rejected.begin(), rejected.end());
    const int tags_c = board.cols / 2, tags_r = board.rows / 2;
    std::vector<TagSeen> out;
    for (const auto& quad : quads) {
        if (quad.size() != 4) continue;
        std::array<cv::Point2f, 4> p = {quad[0], quad[1], quad[2], quad[3]};
        if (cross(p[1] - p[0], p[2] - p[1]) < 0) std::swap(p[1], p[3]);  // clockwise in the image
        std::array<bool, 4> ok;
        refine_quad(grey, board, window, p, ok);
        const std::array<cv::Point2f, 4> refined = p;
        const int id = decode_tag(grey, *dict, p);
        if (id == kUnread) {
            TagSeen u;
            u.p = p;
            u.refined = ok;
            unread.push_back(u);
        }
        if (id < 0 || id >= tags_c * tags_r) continue;  // not a tag, or not one of this board's
        TagSeen t;
        t.id = id;
        t.c = id % tags_c;
        t.r = tags_r - 1 - id / tags_c;
        const int turn = int(std::find(refined.begin(), refined.end(), p[0]) - refined.begin());  // by decode_tag
        for (size_t q = 0; q < 4; ++q) {
            t.p[q] = p[(q + 2) % 4];
            t.refined[q] = ok[(q + 2 + size_t(turn)) % 4];
        }
        out.push_back(t);
    }
    return out;
}

// An id seen more than once: a second board (or a copy) when many are (false
// with `reason`); a misread tag when one or two are, and then every copy is
// dropped (which one is right cannot be told).
bool drop_repeated_tags(std::vector<TagSeen>& tags, std::string& reason)
{
    // one tag found as two quads (its outer and an inner contour): one copy
    std::vector<TagSeen> distinct;
    for (const TagSeen& t : tags)
        if (std::none_of(distinct.begin(), distinct.end(), [&](const TagSeen& d) {
                return d.id == t.id && cv::norm(d.p[0] - t.p[0]) < 0.2 * edge_px(t);
            }))
            distinct.push_back(t);
    tags.swap(distinct);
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

// Whether quad u (clockwise) is where tag t puts place `slot` (label_by_place);
// if so, slot receives u's corners in TagSeen's order.
bool fits_place(const TagSeen& t, const TagSeen& u, TagSeen& slot, const BoardSpec& board)
{
    cv::Point2f chart_t[4];
    for (int q = 0; q < 4; ++q) chart_t[q] = cv::Point2f(tag_corner(board, t.c, t.r, q));
    const cv::Mat H = cv::getPerspectiveTransform(chart_t, t.p.data());
    std::vector<cv::Point2f> chart(4), pred;
    std::array<bool, 4> near;
    for (size_t q = 0; q < 4; ++q) {
        chart[q] = cv::Point2f(tag_corner(board, slot.c, slot.r, int(q)));
        double d = 1e9;
        for (const cv::Point2f& k : chart_t) d = std::min(d, cv::norm(chart[q] - k));
        near[q] = d <= board.spacing * std::sqrt(2.0) + 1e-6;
    }
    cv::perspectiveTransform(chart, pred, H);
    const double edge = edge_px(t);
    for (size_t turn = 0; turn < 4; ++turn) {
        bool ok = true;
        for (size_t q = 0; q < 4 && ok; ++q) {
            const double e = cv::norm(u.p[(q + turn) % 4] - pred[q]) / edge;
            ok = e <= (near[q] ? kTagTolerance : 0.5 * (1 + board.spacing));
        }
        if (!ok) continue;
        for (size_t q = 0; q < 4; ++q) {
            slot.p[q] = u.p[(q + turn) % 4];
            slot.refined[q] = u.refined[(q + turn) % 4];
        }
        return true;
    }
    return false;
}

// How far neighbour n's corners next to tag t are from where t's own
// homography (its four corners, exact) puts them, in t's edges. Only the
// corners across the gap are predicted (spacing x sqrt 2 tag edges away at
// most): so short a reach that a fisheye's bending does not matter, while a
// tag with a wrong id or from elsewhere is a whole pitch or more off.
double gap_error(const TagSeen& t, const TagSeen& n, const BoardSpec& board)
{
    cv::Point2f chart_t[4];
    for (int q = 0; q < 4; ++q) chart_t[q] = cv::Point2f(tag_corner(board, t.c, t.r, q));
    const cv::Mat H = cv::getPerspectiveTransform(chart_t, t.p.data());
    std::vector<cv::Point2f> near, seen;
    for (size_t q = 0; q < 4; ++q) {
        const cv::Point2f c(tag_corner(board, n.c, n.r, int(q)));
        double d = 1e9;
        for (const cv::Point2f& k : chart_t) d = std::min(d, cv::norm(c - k));
        if (d > board.spacing * std::sqrt(2.0) + 1e-6) continue;
        near.push_back(c);
        seen.push_back(n.p[q]);
    }
    std::vector<cv::Point2f> pred;
    cv::perspectiveTransform(near, pred, H);
    double worst = 0;
    for (size_t k = 0; k < pred.size(); ++k) worst = std::max(worst, cv::norm(pred[k] - seen[k]));
    return worst / edge_px(t);
}

// Labels unread tags by their place: an unread quad whose corners lie where a
// read tag's homography puts the corners of an empty neighbouring place of
// the board — those across the gap within the check's tolerance, the far ones
// within half a pitch — is the tag of that place. Repeated until no place
// fills (a place labelled so lets its own neighbours be found).
void label_by_place(std::vector<TagSeen>& tags, std::vector<TagSeen>& unread, const BoardSpec& board)
{
    const int tags_c = board.cols / 2, tags_r = board.rows / 2;
    auto taken = [&](int c, int r) {
        return std::any_of(tags.begin(), tags.end(), [&](const TagSeen& t) { return t.c == c && t.r == r; });
    };
    for (bool grown = true; grown;) {
        grown = false;
        for (size_t k = 0; k < tags.size(); ++k)
            for (int dr = -1; dr <= 1; ++dr)
                for (int dc = -1; dc <= 1; ++dc) {
                    TagSeen slot;
                    slot.c = tags[k].c + dc;
                    slot.r = tags[k].r + dr;
                    if (slot.c < 0 || slot.r < 0 || slot.c >= tags_c || slot.r >= tags_r || taken(slot.c, slot.r))
                        continue;
                    slot.id = board.tag_id(slot.c, slot.r);
                    for (size_t u = 0; u < unread.size(); ++u)
                        if (fits_place(tags[k], unread[u], slot, board)) {
                            slot.by_place = true;
                            tags.push_back(slot);
                            unread.erase(unread.begin() + long(u));
                            grown = true;
                            break;
                        }
                }
    }
}

// Groups of tags linked by neighbourhood; all but the largest dropped (tags
// that no neighbour links to the rest cannot be checked against it: a stray
// or misread tag, part of a second board). False with `reason` if two groups
// are equally large.
bool keep_largest_group(std::vector<TagSeen>& tags, std::string& reason)
{
    std::vector<int> group(tags.size(), -1);
    std::vector<size_t> sizes;
    for (size_t s = 0; s < tags.size(); ++s) {
        if (group[s] >= 0) continue;
        const int g = int(sizes.size());
        std::vector<size_t> todo{s};
        group[s] = g;
        size_t n = 0;
        while (!todo.empty()) {
            const size_t k = todo.back();
            todo.pop_back();
            ++n;
            for (size_t m = 0; m < tags.size(); ++m)
                if (group[m] < 0 && neighbours(tags[k], tags[m])) group[m] = g, todo.push_back(m);
        }
        sizes.push_back(n);
    }
    if (sizes.empty()) return true;
    const size_t best = size_t(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
    if (std::count(sizes.begin(), sizes.end(), sizes[best]) > 1 && sizes[best] > 1) {
        reason = "validation: the tags form " + std::to_string(sizes.size()) + " separate groups, the largest two of " +
                 std::to_string(sizes[best]) + " tags each";
        return false;
    }
    std::vector<TagSeen> kept;
    for (size_t k = 0; k < tags.size(); ++k)
        if (group[k] == int(best)) kept.push_back(tags[k]);
    tags.swap(kept);
    return true;
}

std::vector<Corner> tag_corners(const std::vector<TagSeen>& tags, const BoardSpec& board)
{
    std::map<int, Corner> by_id;
    static const int di[4] = {0, 1, 1, 0}, dj[4] = {0, 0, 1, 1};
    for (size_t k = 0; k < tags.size(); ++k)
        for (size_t q = 0; q < 4; ++q) {
            if (!tags[k].refined[q]) continue;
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
    for (const TagSeen& t : tags)
        for (const TagSeen& n : tags) {
            if (!neighbours(t, n)) continue;
            const double err = gap_error(t, n, board);
            if (!(err <= tolerance)) {
                char buf[200];
                std::snprintf(buf, sizeof buf,
                              "validation: tag %d is %.2f tag edges off where its neighbour tag %d puts it", n.id,
                              err, t.id);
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
    std::vector<TagSeen> unread;
    std::vector<TagSeen> tags = find_tags(grey, board, o.subpix_window, unread);
    if (tags.empty()) {
        reason = "board not found (no tag of the board)";
        return false;
    }
    if (!drop_repeated_tags(tags, reason)) return false;
    if (tags.empty()) {
        reason = "board not found (every tag of the board seen more than once)";
        return false;
    }
    label_by_place(tags, unread, board);
    if (!keep_largest_group(tags, reason)) return false;
    // Tags labelled by their place follow the read ones; one read tag alone
    // (perhaps a misread one, in a mirrored view) must not label a board.
    const long read = std::count_if(tags.begin(), tags.end(), [](const TagSeen& t) { return !t.by_place; });
    if (read < 2 && tags.size() > 1) {
        reason = "board not found (" + std::to_string(read) + " tag(s) read, " + std::to_string(tags.size() - 1) +
                 " more by their place: at least 2 must be read)";
        return false;
    }
    corners = tag_corners(tags, board);
    if (!validate_tags(tags, board, kTagTolerance, reason)) return false;
    return corners_usable(corners, grey, board, o, reason);
}

}  // namespace axcam
