// charuco_labels.cpp — see charuco_labels.hpp.
#include "vision/charuco_labels.hpp"
#include "vision/grid_growth.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <numeric>

#include <opencv2/imgproc.hpp>

namespace axcam {

namespace {

constexpr double kLineTol = 25 * CV_PI / 180;  // the candidate's edge against the step
constexpr double kSearch = 0.2;                // of the step: how far from the prediction
constexpr double kSeedSearch = 0.25;           // of the square: a marker's own corners

double dot(cv::Point2f a, cv::Point2f b) { return double(a.x) * b.x + double(a.y) * b.y; }
cv::Point2f unit(double a) { return {float(std::cos(a)), float(std::sin(a))}; }
cv::Point2f normalised(cv::Point2f a)
{
    const double n = cv::norm(a);
    return n > 0 ? a * float(1 / n) : a;
}
double off_line(cv::Point2f d, double line) { return std::fabs(std::remainder(std::atan2(d.y, d.x) - line, CV_PI)); }

// A labelling of the board's corners: candidate index per corner id (-1: none).
using Labels = std::vector<int>;

struct Node {
    cv::Point2f p, eu, ev;  // position, unit +i and +j directions
};

class LabelGrower {
public:
    LabelGrower(const std::vector<SaddlePoint>& pts, const cv::Mat& g, const BoardSpec& b)
        : pts_(pts), g_(g), b_(b), margin_(0.5 * (1 - b.marker_m / b.square_m))
    {
    }
    Labels grow(const CharucoLayout& layout, const ReadMarker& m);

private:
    const std::vector<SaddlePoint>& pts_;
    const cv::Mat& g_;
    const BoardSpec& b_;
    double margin_;  // white between a marker and its square's edge, squares
    std::map<int, Node> nodes_;
    std::vector<char> used_;

    const Node* node(int i, int j) const
    {
        if (i < 0 || j < 0 || i >= b_.cols || j >= b_.rows) return nullptr;
        const auto it = nodes_.find(j * b_.cols + i);
        return it == nodes_.end() ? nullptr : &it->second;
    }
    int nearest(cv::Point2f p, double radius) const;
    bool parity_ok(int i, int j, const Node& n, double square) const;
    bool edge_ok(int i, int j, int di, int dj, const Node& a, const Node& b, int qa, int qb) const;
    bool predict(int i, int j, int di, int dj, cv::Point2f& pred) const;
    bool accept(const Node& from, int di, int dj, int q, Node& out) const;
};

int LabelGrower::nearest(cv::Point2f p, double radius) const
{
    int best = -1;
    double best_d = radius;
    for (size_t q = 0; q < pts_.size(); ++q) {
        if (used_[q]) continue;
        const double d = cv::norm(pts_[q].p - p);
        if (d < best_d) best = int(q), best_d = d;
    }
    return best;
}

// The dark squares where corner (i, j)'s label puts them: square (a, b) of
// the board is black when a + b is even, and corner (i, j) lies between
// squares (i, j) and (i + 1, j + 1), along +-(eu + ev). Sampled inside the
// white margin around the markers.
bool LabelGrower::parity_ok(int i, int j, const Node& n, double square) const
{
    const float r = float(std::max(1.5, margin_ * square));
    const cv::Point2f a = normalised(n.eu + n.ev) * r, c = normalised(n.eu - n.ev) * r;
    const double q = sample_bilinear(g_, n.p + a) + sample_bilinear(g_, n.p - a) - sample_bilinear(g_, n.p + c) -
                     sample_bilinear(g_, n.p - c);
    return (i + j) % 2 == 0 ? q < 0 : q > 0;
}

// The step from corner (i, j) at a to (i + di, j + dj) at b runs along the
// edge between a black and a white square, the black one where the labels
// put it: sampled half the white margin to either side of its middle (the
// markers are farther in). A candidate inside a marker is not on such an edge.
bool LabelGrower::edge_ok(int i, int j, int di, int dj, const Node& a, const Node& b, int qa, int qb) const
{
    if (di < 0 || dj < 0) return edge_ok(i + di, j + dj, -di, -dj, b, a, qb, qa);
    const cv::Point2f step = b.p - a.p;
    cv::Point2f across = normalised(cv::Point2f(-step.y, step.x));
    // +across towards the square of higher index: +j for a step along i, +i along j
    if (dot(across, di ? a.ev : a.eu) < 0) across = -across;
    const float r = float(std::max(1.0, 0.5 * margin_ * cv::norm(step)));
    const cv::Point2f mid = 0.5f * (a.p + b.p);
    const double edge = sample_bilinear(g_, mid + across * r) - sample_bilinear(g_, mid - across * r);
    // the square on the + side is board square (i + 1, j + 1): black when i + j is even
    const double contrast = std::min(pts_[size_t(qa)].contrast, pts_[size_t(qb)].contrast);
    return ((i + j) % 2 == 0 ? -edge : edge) >= 0.3 * contrast;
}

// As grid_growth's prediction (predict_next_corner); else, on a lone line,
// along the node's frame.
bool LabelGrower::predict(int i, int j, int di, int dj, cv::Point2f& pred) const
{
    const auto at = [this](int a, int b) -> const cv::Point2f* {
        const Node* m = node(a, b);
        return m ? &m->p : nullptr;
    };
    if (predict_next_corner(at, i, j, di, dj, pred)) return true;
    const Node* n = node(i, j);
    // A lone line (a marker on the board's edge gives two corners): a step
    // along the node's frame as long as its step along the line.
    for (int s = -1; s <= 1; s += 2)
        if (const Node* side = node(i + s * dj, j + s * di)) {
            const cv::Point2f dir = di ? n->eu * float(di) : n->ev * float(dj);
            pred = n->p + dir * float(cv::norm(side->p - n->p));
            return true;
        }
    return false;
}

// Candidate q as the neighbour (di, dj) of `from`: one of its edges along
// the step, the other across it; its frame carried over from `from`.
bool LabelGrower::accept(const Node& from, int di, int dj, int q, Node& out) const
{
    const SaddlePoint& c = pts_[size_t(q)];
    const cv::Point2f step = c.p - from.p;
    const double len = cv::norm(step);
    if (len < 3) return false;
    const cv::Point2f s = step * float(1 / len);
    const cv::Point2f dir = di ? from.eu * float(di) : from.ev * float(dj);
    const cv::Point2f other = di ? from.ev : from.eu;
    if (std::acos(std::min(1.0, dot(s, dir))) > kLineTol) return false;
    const int along = off_line(s, c.line[0]) <= off_line(s, c.line[1]) ? 0 : 1;
    if (off_line(s, c.line[along]) > kLineTol) return false;
    cv::Point2f e1 = unit(c.line[along]), e2 = unit(c.line[1 - along]);
    if (dot(e1, dir) < 0) e1 = -e1;
    if (dot(e2, other) < 0) e2 = -e2;
    if (std::acos(std::min(1.0, dot(e2, normalised(other)))) > 2 * kLineTol) return false;
    out.p = c.p;
    // e1 runs along the step (from's +-eu or +-ev), e2 along from's other axis
    out.eu = di ? e1 * float(di) : e2;
    out.ev = di ? e2 : e1 * float(dj);
    return true;
}

// The labelling one marker gives: its square's corners (the nearest
// candidates to where the marker's homography puts them), then the grid
// grown from them breadth first.
Labels LabelGrower::grow(const CharucoLayout& layout, const ReadMarker& m)
{
    nodes_.clear();
    used_.assign(pts_.size(), 0);
    Labels labels(size_t(b_.corner_count()), -1);
    const std::vector<cv::Point2f>& obj = layout.object[size_t(m.id)];
    const cv::Mat H = cv::getPerspectiveTransform(obj, m.corners);
    auto map = [&](cv::Point2f q) {
        std::vector<cv::Point2f> in{q}, out;
        cv::perspectiveTransform(in, out, H);
        return out[0];
    };
    const cv::Point2i sq = layout.square[size_t(m.id)];
    std::deque<int> queue;
    for (int k = 0; k < 4; ++k) {
        // corner (i, j) lies at board position (i + 1, j + 1) squares
        const int i = sq.x - 1 + (k & 1), j = sq.y - 1 + (k >> 1);
        if (i < 0 || j < 0 || i >= b_.cols || j >= b_.rows) continue;
        const cv::Point2f at(float(i + 1), float(j + 1));
        Node n;
        n.p = map(at);
        n.eu = normalised(map(at + cv::Point2f(0.1f, 0)) - n.p);
        n.ev = normalised(map(at + cv::Point2f(0, 0.1f)) - n.p);
        const double square = cv::norm(map(at + cv::Point2f(0.5f, 0)) - map(at - cv::Point2f(0.5f, 0)));
        const int q = nearest(n.p, kSeedSearch * square);
        if (q < 0) continue;
        n.p = pts_[size_t(q)].p;
        if (!parity_ok(i, j, n, square)) continue;
        nodes_[j * b_.cols + i] = n;
        used_[size_t(q)] = 1;
        labels[size_t(j * b_.cols + i)] = q;
        queue.push_back(j * b_.cols + i);
    }
    static const int dirs[4][2] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
    while (!queue.empty()) {
        const int id = queue.front();
        queue.pop_front();
        const int i = id % b_.cols, j = id / b_.cols;
        for (const auto& d : dirs) {
            const int ni = i + d[0], nj = j + d[1];
            if (ni < 0 || nj < 0 || ni >= b_.cols || nj >= b_.rows || node(ni, nj)) continue;
            const Node from = *node(i, j);
            cv::Point2f pred;
            if (!predict(i, j, d[0], d[1], pred)) continue;
            const double step = cv::norm(pred - from.p);
            const int q = nearest(pred, kSearch * step);
            Node n;
            if (q < 0 || !accept(from, d[0], d[1], q, n) || !parity_ok(ni, nj, n, step) ||
                !edge_ok(i, j, d[0], d[1], from, n, labels[size_t(id)], q))
                continue;
            nodes_[nj * b_.cols + ni] = n;
            used_[size_t(q)] = 1;
            labels[size_t(nj * b_.cols + ni)] = q;
            queue.push_back(nj * b_.cols + ni);
        }
    }
    return labels;
}

// Votes of two markers' labellings on each other: *same counts the
// candidates both label alike, *other those they label otherwise. Markers of
// one board share most candidates under the same labels (a few may differ
// where one grid grew astray); a misread marker, or another board's, labels
// every shared candidate otherwise (a shift or a turn of the labels).
void vote(const Labels& a, const Labels& b, int* same, int* other)
{
    std::map<int, int> label_a;
    for (size_t id = 0; id < a.size(); ++id)
        if (a[id] >= 0) label_a[a[id]] = int(id);
    for (size_t id = 0; id < b.size(); ++id) {
        if (b[id] < 0) continue;
        const auto it = label_a.find(b[id]);
        if (it == label_a.end()) continue;
        ++(it->second == int(id) ? *same : *other);
    }
}

int root(std::vector<int>& parent, int k)
{
    while (parent[size_t(k)] != k) k = parent[size_t(k)] = parent[size_t(parent[size_t(k)])];
    return k;
}

}  // namespace

// Every corner on which the labellings of the markers in `use` agree and
// that at least two of them reach (each grown from its own marker, so a
// stray candidate next to one marker's square is not enough): a corner
// given two candidates, or a candidate two labels (the grid grown astray
// from one side), is left out.
void merge_labels(const std::vector<Labels>& labels, const std::vector<char>& use, const std::vector<SaddlePoint>& points,
                  Grid& grid)
{
    std::vector<int> pick(grid.p.size(), -1);
    std::vector<char> disputed(grid.p.size(), 0);
    std::vector<int> votes(grid.p.size(), 0);
    std::map<int, int> label_of;
    std::map<int, char> twice;  // a candidate under two labels
    for (size_t k = 0; k < labels.size(); ++k) {
        if (!use[k]) continue;
        for (size_t id = 0; id < labels[k].size(); ++id) {
            const int q = labels[k][id];
            if (q < 0) continue;
            if (pick[id] >= 0 && pick[id] != q) disputed[id] = 1;
            pick[id] = q;
            ++votes[id];
            const auto it = label_of.find(q);
            if (it != label_of.end() && it->second != int(id)) twice[q] = 1;
            label_of[q] = int(id);
        }
    }
    for (size_t k = 0; k < labels.size(); ++k)
        if (use[k])
            for (size_t id = 0; id < labels[k].size(); ++id)
                if (labels[k][id] >= 0 && twice.count(labels[k][id])) disputed[id] = 1;
    for (size_t id = 0; id < pick.size(); ++id)
        if (pick[id] >= 0 && !disputed[id] && votes[id] >= 2) {
            grid.p[id] = points[size_t(pick[id])].p;
            grid.has[id] = 1;
        }
}

bool label_charuco_grid(const std::vector<SaddlePoint>& points, const cv::Mat& smoothed, const BoardSpec& board,
                        const CharucoLayout& layout, const std::vector<ReadMarker>& markers, Grid& grid,
                        std::string& reason)
{
    grid = Grid(board.cols, board.rows);
    LabelGrower grower(points, smoothed, board);
    std::vector<Labels> labels;
    for (const ReadMarker& m : markers) labels.push_back(grower.grow(layout, m));
    const int n = int(markers.size());
    std::vector<std::pair<int, int>> conflicts, links;
    for (int a = 0; a < n; ++a)
        for (int b = a + 1; b < n; ++b) {
            int same = 0, other = 0;
            vote(labels[size_t(a)], labels[size_t(b)], &same, &other);
            // one candidate labelled otherwise is a grid grown astray, not a
            // labelling (which moves every shared candidate)
            if (other >= same && other >= 2) conflicts.push_back({a, b});
            else if (same > 2 * other) links.push_back({a, b});
        }
    std::vector<int> parent(static_cast<size_t>(n));
    std::iota(parent.begin(), parent.end(), 0);
    for (const auto& [a, b] : links) parent[size_t(root(parent, a))] = root(parent, b);
    std::map<int, int> group_size;
    for (int k = 0; k < n; ++k) group_size[root(parent, k)]++;
    // A group of two or more agreeing markers labels its grid; a lone marker
    // that disagrees with it is misread (or of another object) and is not
    // used. Two markers that both label and disagree — two groups (another
    // board, pieces of the board put together otherwise) or one group
    // inconsistent in itself — leave no label to trust.
    std::vector<char> use(size_t(n), 0);
    for (int k = 0; k < n; ++k) use[size_t(k)] = group_size[root(parent, k)] >= 2;
    for (const auto& [a, b] : conflicts)
        if (use[size_t(a)] && use[size_t(b)]) {
            reason = "validation: markers " + std::to_string(markers[size_t(a)].id) + " and " +
                     std::to_string(markers[size_t(b)].id) + " label the corner grid differently";
            return false;
        }
    merge_labels(labels, use, points, grid);
    return true;
}

}  // namespace axcam
