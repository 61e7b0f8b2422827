// grid.cpp — see grid.hpp.
#include "vision/grid.hpp"

#include <cmath>
#include <cstdio>

namespace axcam {

namespace {

double cross(const cv::Point2f& a, const cv::Point2f& b) { return double(a.x) * b.y - double(a.y) * b.x; }

// The corner at (i, j) predicted from its neighbours along the grid line
// (di, dj) alone: Lagrange interpolation at offset 0 from the present
// neighbours at -2..2 (exact for a cubic with two on each side, a quadratic
// with three, a line with two), else extrapolated from three on one side
// (quadratic). Fisheye distortion bends a grid line smoothly; this follows
// it while a displaced corner stands out by its full displacement. False if
// the line holds too few neighbours; *open: extrapolated.
bool predict_on_line(const Grid& g, int i, int j, int di, int dj, cv::Point2f& pred, bool& open)
{
    auto has = [&](int k) { return g.in(i + k * di, j + k * dj); };
    auto at = [&](int k) { return g.at(i + k * di, j + k * dj); };
    open = false;
    if (has(-1) && has(1)) {
        if (has(-2) && has(2)) pred = (4.0f * (at(-1) + at(1)) - at(-2) - at(2)) * (1.0f / 6);
        else if (has(2)) pred = at(-1) * (1.0f / 3) + at(1) - at(2) * (1.0f / 3);
        else if (has(-2)) pred = at(1) * (1.0f / 3) + at(-1) - at(-2) * (1.0f / 3);
        else pred = (at(-1) + at(1)) * 0.5f;
        return true;
    }
    open = true;
    for (int s = -1; s <= 1; s += 2)
        if (has(s) && has(2 * s) && has(3 * s)) {
            pred = 3.0f * (at(s) - at(2 * s)) + at(3 * s);
            return true;
        }
    return false;
}

}  // namespace

double local_square(const Grid& g, int i, int j)
{
    static const int d[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    double sum = 0;
    int n = 0;
    for (const auto& k : d)
        if (g.in(i + k[0], j + k[1])) {
            sum += cv::norm(g.at(i + k[0], j + k[1]) - g.at(i, j));
            ++n;
        }
    return n ? sum / n : 0;
}

double orientation(const Grid& g, int* minority)
{
    double sum = 0;
    int pos = 0, neg = 0;
    for (int j = 0; j + 1 < g.rows; ++j)
        for (int i = 0; i + 1 < g.cols; ++i)
            if (g.in(i, j) && g.in(i + 1, j) && g.in(i, j + 1)) {
                const double c = cross(g.at(i + 1, j) - g.at(i, j), g.at(i, j + 1) - g.at(i, j));
                sum += c;
                (c > 0 ? pos : neg)++;
            }
    if (minority) *minority = std::min(pos, neg);
    return sum;
}

Grid transform(const Grid& g, int rot, bool mirror)
{
    Grid m(g.cols, g.rows);
    for (int j = 0; j < g.rows; ++j)
        for (int i = 0; i < g.cols; ++i) {
            const int jj = mirror ? g.rows - 1 - j : j;
            m.p[size_t(j) * g.cols + i] = g.at(i, jj);
            m.has[size_t(j) * g.cols + i] = g.has[size_t(jj) * g.cols + i];
        }
    Grid out(rot % 2 ? g.rows : g.cols, rot % 2 ? g.cols : g.rows);
    for (int j = 0; j < out.rows; ++j)
        for (int i = 0; i < out.cols; ++i) {
            int si = i, sj = j;
            if (rot == 1) { si = j; sj = m.rows - 1 - i; }
            else if (rot == 2) { si = m.cols - 1 - i; sj = m.rows - 1 - j; }
            else if (rot == 3) { si = m.cols - 1 - j; sj = i; }
            out.p[size_t(j) * out.cols + i] = m.at(si, sj);
            out.has[size_t(j) * out.cols + i] = m.has[size_t(sj) * m.cols + si];
        }
    return out;
}

bool validate_grid(const Grid& g, double tolerance, std::string& reason, double* worst_out)
{
    int minority = 0;
    const double turn = orientation(g, &minority);
    if (minority > 0) {
        reason = "validation: " + std::to_string(minority) + " grid cell(s) folded against the others";
        return false;
    }
    if (!(turn > 0)) {
        reason = "validation: chart seen mirrored (corners labelled against the chart's handedness)";
        return false;
    }
    double worst = 0;
    for (int j = 0; j < g.rows; ++j)
        for (int i = 0; i < g.cols; ++i) {
            if (!g.in(i, j)) continue;
            const double square = local_square(g, i, j);
            for (int axis = 0; axis < 2; ++axis) {
                cv::Point2f pred;
                bool open = false;
                if (!predict_on_line(g, i, j, axis == 0, axis == 1, pred, open)) continue;  // too few to judge
                const double err = cv::norm(pred - g.at(i, j));
                const double rel = square > 0 ? err / square : 1e9;
                const double scale = open ? 2.0 : 1.0;
                worst = std::max(worst, rel / scale);
                if (!(rel <= tolerance * scale)) {
                    char buf[200];
                    std::snprintf(buf, sizeof buf,
                                  "validation: corner (%d, %d) is %.2f px (%.2f squares) off its neighbours along "
                                  "grid %s %d",
                                  i, j, err, rel, axis == 0 ? "row" : "column", axis == 0 ? j : i);
                    reason = buf;
                    return false;
                }
            }
        }
    if (worst_out) *worst_out = worst;
    return true;
}

}  // namespace axcam
