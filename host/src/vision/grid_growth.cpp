// grid_growth.cpp — see grid_growth.hpp.
#include "vision/grid_growth.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>

namespace axcam {

int GrownGrid::count() const { return int(std::count_if(point.begin(), point.end(), [](int k) { return k >= 0; })); }

namespace {

constexpr double kLineTol = 25 * CV_PI / 180;  // chord against edge direction
constexpr double kRayTol = 15 * CV_PI / 180;   // first step: off the edge line
constexpr double kSearch = 0.3;                // predicted step: radius, of the step

cv::Point2f unit(double a) { return {float(std::cos(a)), float(std::sin(a))}; }
double dot(cv::Point2f a, cv::Point2f b) { return double(a.x) * b.x + double(a.y) * b.y; }
cv::Point2f normalised(cv::Point2f a)
{
    const double n = cv::norm(a);
    return n > 0 ? a * float(1 / n) : a;
}

// Angle between a direction and a line (mod pi), radians in [0, pi/2].
double off_line(cv::Point2f d, double line)
{
    const double a = std::fabs(std::remainder(std::atan2(d.y, d.x) - line, CV_PI));
    return a;
}

// Sign of the colour pattern at p in the frame (e1, e2): the quadrants
// (+e1,+e2) and (-e1,-e2) against the other two. Along a grid line the
// next corner has the opposite sign (its squares alternate).
double quadrants(const cv::Mat& g, cv::Point2f p, cv::Point2f e1, cv::Point2f e2, float r)
{
    const cv::Point2f a = normalised(e1 + e2) * r, b = normalised(e1 - e2) * r;
    return sample_bilinear(g, p + a) + sample_bilinear(g, p - a) - sample_bilinear(g, p + b) - sample_bilinear(g, p - b);
}

// Candidates by 16 px cells, for the neighbour searches (a board of
// thousands of corners, or a tiled background, must not cost N^2).
class CellIndex {
public:
    explicit CellIndex(const std::vector<SaddlePoint>& pts) : pts_(pts)
    {
        for (const SaddlePoint& p : pts) {
            x1_ = std::max(x1_, cell(p.p.x));
            y1_ = std::max(y1_, cell(p.p.y));
        }
        cells_.resize(size_t(x1_ + 1) * size_t(y1_ + 1));
        for (size_t k = 0; k < pts.size(); ++k) cells_[index(cell(pts[k].p.x), cell(pts[k].p.y))].push_back(int(k));
    }
    static constexpr float kCell = 16;
    static int cell(float v) { return std::max(0, int(v / kCell)); }
    // Calls f(k) for every candidate in the cells of ring r (Chebyshev distance
    // r) around p's cell; false once the ring lies wholly outside.
    template <class F>
    bool ring(cv::Point2f p, int r, F f) const
    {
        const int cx = cell(p.x), cy = cell(p.y);
        if (cx - r < 0 && cy - r < 0 && cx + r > x1_ && cy + r > y1_) return false;
        auto visit = [&](int x, int y) {
            if (x >= 0 && y >= 0 && x <= x1_ && y <= y1_)
                for (int k : cells_[index(x, y)]) f(k);
        };
        if (r == 0) visit(cx, cy);
        for (int x = cx - r; r > 0 && x <= cx + r; ++x) visit(x, cy - r), visit(x, cy + r);
        for (int y = cy - r + 1; r > 0 && y <= cy + r - 1; ++y) visit(cx - r, y), visit(cx + r, y);
        return true;
    }

private:
    const std::vector<SaddlePoint>& pts_;
    int x1_ = 0, y1_ = 0;
    std::vector<std::vector<int>> cells_;
    size_t index(int x, int y) const { return size_t(y) * size_t(x1_ + 1) + size_t(x); }
};

struct Node {
    int point = -1;
    cv::Point2f p, eu, ev;  // position and its grid frame (+i, +j directions)
};

class Grower {
public:
    Grower(const std::vector<SaddlePoint>& pts, const cv::Mat& g, std::vector<char>& taken)
        : pts_(pts), g_(g), taken_(taken), index_(pts)
    {
    }
    GrownGrid grow(int seed);

private:
    const std::vector<SaddlePoint>& pts_;
    const cv::Mat& g_;
    std::vector<char>& taken_;  // in a kept grid already
    CellIndex index_;
    std::map<std::pair<int, int>, Node> nodes_;
    std::vector<char> here_;  // in this grid

    const Node* node(int i, int j) const
    {
        const auto it = nodes_.find({i, j});
        return it == nodes_.end() ? nullptr : &it->second;
    }
    bool predict(int i, int j, int di, int dj, cv::Point2f& pred) const;
    int search_ray(const Node& n, cv::Point2f dir) const;
    int search_near(cv::Point2f pred, double radius) const;
    bool accept(const Node& n, cv::Point2f dir, cv::Point2f other, int q, Node& out) const;
};

// The next corner from (i, j) by (di, dj) (predict_next_corner).
bool Grower::predict(int i, int j, int di, int dj, cv::Point2f& pred) const
{
    const auto at = [this](int a, int b) -> const cv::Point2f* {
        const Node* m = node(a, b);
        return m ? &m->p : nullptr;
    };
    return predict_next_corner(at, i, j, di, dj, pred);
}

// The nearest candidate from n along dir, within kRayTol of it (rings of
// cells outwards until no nearer one can come).
int Grower::search_ray(const Node& n, cv::Point2f dir) const
{
    int best = -1;
    double best_d = 1e30;
    auto consider = [&](int q) {
        if (taken_[size_t(q)] || here_[size_t(q)]) return;
        const cv::Point2f d = pts_[size_t(q)].p - n.p;
        const double len = cv::norm(d);
        if (len < 4 || len >= best_d || dot(d, dir) <= 0) return;
        if (std::acos(std::min(1.0, dot(d, dir) / len)) > kRayTol) return;
        best = q;
        best_d = len;
    };
    for (int r = 0; index_.ring(n.p, r, consider); ++r)
        if (best >= 0 && best_d < (r - 1) * CellIndex::kCell) break;
    return best;
}

int Grower::search_near(cv::Point2f pred, double radius) const
{
    int best = -1;
    double best_d = radius;
    auto consider = [&](int q) {
        if (taken_[size_t(q)] || here_[size_t(q)]) return;
        const double d = cv::norm(pts_[size_t(q)].p - pred);
        if (d < best_d) best = q, best_d = d;
    };
    for (int r = 0; r <= int(radius / CellIndex::kCell) + 1 && index_.ring(pred, r, consider); ++r) {
    }
    return best;
}

// Is candidate q the neighbour of n along dir (n's frame vector of the
// step; `other` its other one)? Both must have an edge along the step, the
// step must run along an edge between a dark and a bright square, and the
// squares must alternate. Fills q's node, its frame aligned with n's.
bool Grower::accept(const Node& n, cv::Point2f dir, cv::Point2f other, int q, Node& out) const
{
    const SaddlePoint& c = pts_[size_t(q)];
    const cv::Point2f step = c.p - n.p;
    const double len = cv::norm(step);
    if (len < 4) return false;
    const cv::Point2f s = step * float(1 / len);
    const int along = off_line(s, c.line[0]) <= off_line(s, c.line[1]) ? 0 : 1;  // q's edge along the step
    if (off_line(s, c.line[along]) >= kLineTol || std::acos(std::min(1.0, std::fabs(dot(s, dir)))) > kLineTol)
        return false;
    cv::Point2f e1 = unit(c.line[along]), e2 = unit(c.line[1 - along]);
    if (dot(e1, dir) < 0) e1 = -e1;
    if (dot(e2, other) < 0) e2 = -e2;
    if (std::acos(std::min(1.0, std::fabs(dot(e2, normalised(other))))) > 2 * kLineTol) return false;
    const float r = float(std::max(1.5, 0.25 * len));
    const double a = quadrants(g_, n.p, dir, other, r), b = quadrants(g_, c.p, e1, e2, r);
    const double contrast = std::min(pts_[size_t(n.point)].contrast, c.contrast);
    if (!(a * b < 0) || std::fabs(a) < 0.5 * contrast || std::fabs(b) < 0.5 * contrast) return false;
    // an edge along the step: dark on one side, bright on the other
    const cv::Point2f m = (n.p + c.p) * 0.5f, nrm(-s.y, s.x);
    const double edge = sample_bilinear(g_, m + nrm * r) - sample_bilinear(g_, m - nrm * r);
    if (std::fabs(edge) < 0.3 * contrast) return false;
    out.point = q;
    out.p = c.p;
    out.eu = e1;
    out.ev = e2;
    return true;
}

GrownGrid Grower::grow(int seed)
{
    nodes_.clear();
    here_.assign(pts_.size(), 0);
    Node s;
    s.point = seed;
    s.p = pts_[size_t(seed)].p;
    s.eu = unit(pts_[size_t(seed)].line[0]);
    s.ev = unit(pts_[size_t(seed)].line[1]);
    nodes_[{0, 0}] = s;
    here_[size_t(seed)] = 1;
    std::deque<std::pair<int, int>> queue{{0, 0}};
    static const int dirs[4][2] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
    while (!queue.empty()) {
        const auto [i, j] = queue.front();
        queue.pop_front();
        for (const auto& d : dirs) {
            if (node(i + d[0], j + d[1])) continue;
            const Node n = *node(i, j);
            const cv::Point2f dir = d[0] ? n.eu * float(d[0]) : n.ev * float(d[1]);
            const cv::Point2f other = d[0] ? n.ev * float(d[0]) : n.eu * float(d[1]);
            cv::Point2f pred;
            int q = -1;
            if (predict(i, j, d[0], d[1], pred)) {
                const cv::Point2f step = pred - n.p;
                q = search_near(pred, kSearch * cv::norm(step));
                if (q >= 0 && dot(pts_[size_t(q)].p - n.p, step) <= 0) q = -1;
            } else {
                q = search_ray(n, dir);
            }
            // accept() works in the step's frame: `dir` along the step,
            // `other` the corner's other frame vector, signed alike
            Node m;
            if (q < 0 || !accept(n, dir, other, q, m)) continue;
            // back in the grid's frame: eu along i, ev along j
            Node g = m;
            if (d[0]) {
                g.eu = m.eu * float(d[0]);
                g.ev = m.ev * float(d[0]);
            } else {
                g.ev = m.eu * float(d[1]);
                g.eu = m.ev * float(d[1]);
            }
            nodes_[{i + d[0], j + d[1]}] = g;
            here_[size_t(q)] = 1;
            queue.push_back({i + d[0], j + d[1]});
        }
    }
    int i0 = 0, i1 = 0, j0 = 0, j1 = 0;
    for (const auto& e : nodes_) {
        i0 = std::min(i0, e.first.first), i1 = std::max(i1, e.first.first);
        j0 = std::min(j0, e.first.second), j1 = std::max(j1, e.first.second);
    }
    GrownGrid out;
    out.cols = i1 - i0 + 1;
    out.rows = j1 - j0 + 1;
    out.point.assign(size_t(out.cols) * out.rows, -1);
    out.p.assign(out.point.size(), cv::Point2f(0, 0));
    for (const auto& e : nodes_) {
        const size_t k = size_t(e.first.second - j0) * out.cols + size_t(e.first.first - i0);
        out.point[k] = e.second.point;
        out.p[k] = e.second.p;
    }
    return out;
}

// Drops border lines (rows or columns) less than half full, repeatedly: a
// stray candidate beyond the board's edge (where an outer square meets a
// darker background) is not a line of the board.
void trim_sparse_border(GrownGrid& g)
{
    for (bool again = true; again && g.cols > 0 && g.rows > 0;) {
        again = false;
        auto line_count = [&](bool row, int k) {
            int n = 0;
            for (int t = 0; t < (row ? g.cols : g.rows); ++t)
                n += g.point[row ? size_t(k) * g.cols + t : size_t(t) * g.cols + k] >= 0;
            return n;
        };
        int i0 = 0, i1 = g.cols, j0 = 0, j1 = g.rows;
        if (2 * line_count(false, 0) < g.rows) i0 = 1;
        else if (2 * line_count(false, g.cols - 1) < g.rows) i1 = g.cols - 1;
        else if (2 * line_count(true, 0) < g.cols) j0 = 1;
        else if (2 * line_count(true, g.rows - 1) < g.cols) j1 = g.rows - 1;
        else break;
        GrownGrid t;
        t.cols = i1 - i0;
        t.rows = j1 - j0;
        for (int j = j0; j < j1; ++j)
            for (int i = i0; i < i1; ++i) {
                t.point.push_back(g.point[size_t(j) * g.cols + i]);
                t.p.push_back(g.p[size_t(j) * g.cols + i]);
            }
        g = std::move(t);
        again = true;
    }
}

}  // namespace

std::vector<GrownGrid> grow_grids(const std::vector<SaddlePoint>& points, const cv::Mat& smoothed,
                                  const GrowOptions& o)
{
    std::vector<char> taken(points.size(), 0);
    Grower grower(points, smoothed, taken);
    std::vector<GrownGrid> grids;
    for (size_t s = 0; s < points.size() && int(s) < o.max_seeds; ++s) {
        if (taken[s]) continue;
        GrownGrid g = grower.grow(int(s));
        trim_sparse_border(g);
        if (g.count() < o.min_corners) continue;
        for (int k : g.point)
            if (k >= 0) taken[size_t(k)] = 1;
        grids.push_back(std::move(g));
    }
    std::sort(grids.begin(), grids.end(), [](const GrownGrid& a, const GrownGrid& b) { return a.count() > b.count(); });
    return grids;
}

}  // namespace axcam
