// grid.cpp — see grid.hpp.
#include "vision/grid.hpp"

#include <cmath>
#include <cstdio>

namespace axcam {

namespace {

double cross(const cv::Point2f& a, const cv::Point2f& b) { return double(a.x) * b.y - double(a.y) * b.x; }

// Predictions of the corner c = (i, j) from its neighbours along the grid
// line of step a = (ai, aj), the other step being b = (aj, ai); none uses c
// itself, so a displaced corner is off in every one by its displacement,
// while fisheye distortion, which bends the lines and changes the square size
// smoothly, is followed by at least one:
//  - neighbours on both sides of c on the line: the midpoint, corrected by
//    the line's bending (second difference) taken from the parallel lines
//    across (their mean, or extrapolated linearly from one side); and
//    Lagrange interpolation along the line alone (exact for a cubic with two
//    neighbours on each side, a quadratic with three);
//  - the line ends at c (board edge): its last step, taken from the same
//    steps of the parallel lines (their mean, or extrapolated linearly); and
//    quadratic extrapolation along the line.
std::vector<cv::Point2f> predict_along(const Grid& g, int i, int j, int ai, int aj)
{
    const int bi = aj, bj = ai;
    auto has = [&](int ka, int kb) { return g.in(i + ka * ai + kb * bi, j + ka * aj + kb * bj); };
    auto at = [&](int ka, int kb) { return g.at(i + ka * ai + kb * bi, j + ka * aj + kb * bj); };
    // f(kb) of the parallel lines, at c's line: mean, else linear from one side
    auto across = [&](auto ok, auto f, std::vector<cv::Point2f>& out, auto use) {
        if (ok(-1) && ok(1)) out.push_back(use((f(-1) + f(1)) * 0.5f));
        for (int t = -1; t <= 1; t += 2)
            if (ok(t)) out.push_back(use(ok(2 * t) ? 2.0f * f(t) - f(2 * t) : f(t)));
    };
    std::vector<cv::Point2f> out;
    if (has(-1, 0) && has(1, 0)) {
        auto line = [&](int kb) { return has(-1, kb) && has(0, kb) && has(1, kb); };
        auto bend = [&](int kb) { return at(-1, kb) - 2.0f * at(0, kb) + at(1, kb); };
        across(line, bend, out, [&](cv::Point2f D) { return (at(-1, 0) + at(1, 0) - D) * 0.5f; });
        if (has(-2, 0) && has(2, 0)) out.push_back((4.0f * (at(-1, 0) + at(1, 0)) - at(-2, 0) - at(2, 0)) * (1.0f / 6));
        if (has(2, 0)) out.push_back(at(-1, 0) * (1.0f / 3) + at(1, 0) - at(2, 0) * (1.0f / 3));
        if (has(-2, 0)) out.push_back(at(1, 0) * (1.0f / 3) + at(-1, 0) - at(-2, 0) * (1.0f / 3));
        if (out.empty()) out.push_back((at(-1, 0) + at(1, 0)) * 0.5f);
        return out;
    }
    const int s = has(-1, 0) ? 1 : has(1, 0) ? -1 : 0;  // the line runs from c towards -s a
    if (!s) return out;
    auto line = [&](int kb) { return has(0, kb) && has(-s, kb); };
    auto step = [&](int kb) { return at(0, kb) - at(-s, kb); };
    across(line, step, out, [&](cv::Point2f d) { return at(-s, 0) + d; });
    if (has(-2 * s, 0) && has(-3 * s, 0)) out.push_back(3.0f * (at(-s, 0) - at(-2 * s, 0)) + at(-3 * s, 0));
    return out;
}

}  // namespace

std::vector<cv::Point2f> predict_on_line(const Grid& g, int i, int j, int axis)
{
    return predict_along(g, i, j, axis == 0, axis == 1);
}

int line_ends(const Grid& g, int i, int j)
{
    return int(!(g.in(i - 1, j) && g.in(i + 1, j))) + int(!(g.in(i, j - 1) && g.in(i, j + 1)));
}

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
            m.sigma[size_t(j) * g.cols + i] = g.sigma[size_t(jj) * g.cols + i];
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
            out.sigma[size_t(j) * out.cols + i] = m.sigma[size_t(sj) * m.cols + si];
        }
    return out;
}

bool validate_grid(const Grid& g, double tolerance, std::string& reason, double* worst_out, int* worst_corner)
{
    if (worst_corner) *worst_corner = -1;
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
    double worst = 0, worst_over = 1;  // the corner furthest over its limit is named
    for (int j = 0; j < g.rows; ++j)
        for (int i = 0; i < g.cols; ++i) {
            if (!g.in(i, j)) continue;
            const double square = local_square(g, i, j);
            // on the board's edge (a line ends at the corner) the prediction
            // leans on one side: twice the tolerance per such axis
            const int ends = line_ends(g, i, j);
            for (int axis = 0; axis < 2; ++axis) {
                const std::vector<cv::Point2f> preds = predict_on_line(g, i, j, axis);
                if (preds.empty()) continue;  // too few neighbours to judge (sparse partial board)
                double err = 1e30;
                for (const cv::Point2f& q : preds) err = std::min(err, cv::norm(q - g.at(i, j)));
                const double rel = square > 0 ? err / square : 1e9;
                const double scale = double(1 << ends);
                worst = std::max(worst, rel / scale);
                if (!(rel <= tolerance * scale) && !(rel / (tolerance * scale) <= worst_over)) {
                    worst_over = rel / (tolerance * scale);
                    char buf[200];
                    std::snprintf(buf, sizeof buf,
                                  "validation: corner (%d, %d) is %.2f px (%.2f squares) off its neighbours along "
                                  "grid %s %d",
                                  i, j, err, rel, axis == 0 ? "row" : "column", axis == 0 ? j : i);
                    reason = buf;
                    if (worst_corner) *worst_corner = j * g.cols + i;
                }
            }
        }
    if (worst_over > 1) return false;
    if (worst_out) *worst_out = worst;
    return true;
}

}  // namespace axcam
