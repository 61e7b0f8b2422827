// uncertainty.cpp — the intrinsics' covariance propagated to pixels.
#include "calib/uncertainty.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <ceres/jet.h>

namespace axcam {

namespace {

using Jet = ceres::Jet<double, kMaxIntrinsics>;

}  // namespace

bool projection_jacobian(const IntrinsicLayout& layout, const std::vector<double>& x, double rho_valid,
                         const double P[3], bool direction, std::vector<double>& J)
{
    const size_t n = x.size();
    if (n == 0 || n > (size_t)kMaxIntrinsics) return false;
    std::vector<Jet> xj(kMaxIntrinsics, Jet(0.0));
    for (size_t k = 0; k < n; ++k) xj[k] = Jet(x[k], (int)k);
    const Intrinsics<Jet> m = layout.unpack(xj.data(), rho_valid);
    const Jet Pj[3] = {Jet(P[0]), Jet(P[1]), Jet(P[2])};
    Jet uv[2];
    if (!project_point(m, Pj, uv, !direction)) return false;
    J.resize(2 * n);
    for (int c = 0; c < 2; ++c)
        for (size_t i = 0; i < n; ++i) J[c * n + i] = uv[c].v[i];
    return true;
}

double projection_sigma(const IntrinsicLayout& layout, const std::vector<double>& x, double rho_valid,
                        const std::vector<double>& covariance, const double P[3], bool direction)
{
    const size_t n = x.size();
    std::vector<double> J;
    if (covariance.size() != n * n || !projection_jacobian(layout, x, rho_valid, P, direction, J))
        return std::nan("");
    double trace = 0;
    for (int c = 0; c < 2; ++c)
        for (size_t i = 0; i < n; ++i)
            for (size_t k = 0; k < n; ++k) trace += J[c * n + i] * covariance[i * n + k] * J[c * n + k];
    return std::sqrt(std::max(0.0, trace));
}

std::vector<DepthUncertainty> projection_uncertainty(const IntrinsicLayout& layout, const std::vector<double>& x,
                                                     double rho_valid, const std::vector<double>& covariance,
                                                     int width, int height, double rho_data, int step_px)
{
    std::vector<DepthUncertainty> out;
    if (covariance.size() != x.size() * x.size() || x.empty() || step_px < 1) return out;
    const Intrinsics<double> m = layout.unpack(x.data(), rho_valid);
    const char* names[] = {"0.3", "1", "inf"};
    const double depths[] = {0.3, 1.0, 0.0};  // 0: a direction
    for (int d = 0; d < 3; ++d) {
        DepthUncertainty u;
        u.depth = names[d];
        double sum = 0;
        for (int v = step_px / 2; v < height; v += step_px) {
            for (int c = step_px / 2; c < width; c += step_px) {
                const double uv[2] = {double(c), double(v)};
                double xy[2], origin[3], dir[3];
                if (!pixel_to_ideal(m, uv, xy) || std::hypot(xy[0], xy[1]) > rho_data ||
                    !unproject(m, uv, origin, dir))
                    continue;
                double P[3];
                for (int i = 0; i < 3; ++i) P[i] = depths[d] > 0 ? origin[i] + depths[d] * dir[i] : dir[i];
                const double s = projection_sigma(layout, x, rho_valid, covariance, P, depths[d] == 0);
                if (!std::isfinite(s)) continue;
                sum += s * s;
                u.max_px = std::max(u.max_px, s);
                ++u.points;
            }
        }
        u.rms_px = u.points ? std::sqrt(sum / u.points) : std::nan("");
        out.push_back(u);
    }
    return out;
}

std::string format_uncertainty(const std::vector<DepthUncertainty>& u)
{
    std::string s;
    for (const DepthUncertainty& d : u) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "%s%s %.3f / %.3f", s.empty() ? "" : ", ",
                      d.depth == "inf" ? "infinity" : (d.depth + " m").c_str(), d.rms_px, d.max_px);
        s += buf;
    }
    return s.empty() ? s : s + " px (rms / max)";
}

}  // namespace axcam
