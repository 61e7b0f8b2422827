// hb_result.cpp — HB's result read back (hb_calibration.hpp): f and g at a
// radius, and the result as the start of the refinement or as runtime
// parameters.
#include "calib/hb_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

// GCC 12 reports false -Wmaybe-uninitialized inside Eigen's triangular products.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Dense>
#pragma GCC diagnostic pop

#include "core/model_math.hpp"

namespace axcam {

namespace {

double interpolate(const std::vector<double>& xs, const std::vector<double>& ys, double x)
{
    if (xs.empty()) return 0;
    if (x <= xs.front()) return ys.front();
    if (x >= xs.back()) return ys.back();
    const size_t i = (size_t)(std::upper_bound(xs.begin(), xs.end(), x) - xs.begin());
    const double w = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
    return (1 - w) * ys[i - 1] + w * ys[i];
}

double polynomial(const std::vector<int>& powers, const std::vector<double>& c, double t)
{
    double s = 0;
    for (size_t k = 0; k < powers.size() && k < c.size(); ++k) s += c[k] * std::pow(t, powers[k]);
    return s;
}

// f at rho = 0 from the innermost bins: least squares a + b rho^2 (even).
double f_at_centre(const HbResult& hb)
{
    const size_t n = std::min<size_t>(hb.bin_rho.size(), 8);
    if (n < 2) return hb.bin_f.empty() ? 0.0 : hb.bin_f.front();
    Eigen::MatrixXd A((Eigen::Index)n, 2);
    Eigen::VectorXd b((Eigen::Index)n);
    const double r0 = hb.bin_rho[n - 1];
    for (size_t i = 0; i < n; ++i) {
        A((Eigen::Index)i, 0) = 1;
        A((Eigen::Index)i, 1) = (hb.bin_rho[i] / r0) * (hb.bin_rho[i] / r0);
        b((Eigen::Index)i) = hb.bin_f[i];
    }
    return A.colPivHouseholderQr().solve(b)(0);
}

}  // namespace

double HbResult::focal_length(double rho) const
{
    if (form == HbOptions::Form::polynomial) return polynomial(f_powers, f_coeffs, rho / rho_ref);
    return interpolate(bin_rho, bin_f, rho);
}

double HbResult::shift(double rho) const
{
    if (!noncentral) return 0;
    if (form == HbOptions::Form::polynomial) return polynomial(shift_powers, shift_coeffs, rho / rho_ref);
    return interpolate(bin_rho, bin_shift, rho);
}

LinearInit hb_to_linear_init(const HbResult& hb, const std::vector<int>& f_powers,
                             const std::vector<int>& shift_powers)
{
    LinearInit init;
    init.centre[0] = hb.centre[0];
    init.centre[1] = hb.centre[1];
    init.rho_ref = hb.rho_ref;
    init.poses = hb.poses;
    init.view_used = hb.view_used;
    init.warnings = hb.warnings;
    if (hb.form == HbOptions::Form::polynomial) {
        init.distortion_powers = hb.f_powers;
        init.distortion = hb.f_coeffs;
        init.shift_powers = hb.shift_powers;
        init.viewpoint_shift = hb.shift_coeffs;
        return init;
    }
    // Weighted least squares over the knots, in t = rho / rho_ref.
    const size_t K = hb.bin_rho.size();
    if (K < f_powers.size() + 1 || (hb.noncentral && K < shift_powers.size() + 1))
        throw std::invalid_argument("hb_to_linear_init: " + std::to_string(K) + " circles are too few for the fit");
    auto fit = [&](const std::vector<int>& powers, const std::vector<double>& values) {
        Eigen::MatrixXd A((Eigen::Index)K, (Eigen::Index)powers.size());
        Eigen::VectorXd b((Eigen::Index)K);
        for (size_t k = 0; k < K; ++k) {
            const double w = std::sqrt((double)std::max(1, hb.bin_count[k])), t = hb.bin_rho[k] / hb.rho_ref;
            for (size_t p = 0; p < powers.size(); ++p) A((Eigen::Index)k, (Eigen::Index)p) = w * std::pow(t, powers[p]);
            b((Eigen::Index)k) = w * values[k];
        }
        const Eigen::VectorXd c = A.colPivHouseholderQr().solve(b);
        return std::vector<double>(c.data(), c.data() + c.size());
    };
    init.distortion_powers = f_powers;
    init.distortion = fit(f_powers, hb.bin_f);
    init.shift_powers = shift_powers;
    init.viewpoint_shift.assign(shift_powers.size(), 0.0);
    if (hb.noncentral && !shift_powers.empty()) {
        // The knots' gauge (t_d = 0 at gauge_rho) moved to g(0) = 0: a
        // constant in g is the poses' displacement along the axis.
        std::vector<int> with_constant = {0};
        with_constant.insert(with_constant.end(), shift_powers.begin(), shift_powers.end());
        const std::vector<double> g = fit(with_constant, hb.bin_shift);
        std::copy(g.begin() + 1, g.end(), init.viewpoint_shift.begin());
        for (size_t j = 0; j < init.poses.size(); ++j)
            if (init.view_used[j]) init.poses[j].t[2] -= g[0];
    }
    return init;
}

int hb_to_params(const HbResult& hb, int image_width, int image_height, axc_params* out, int samples)
{
    if (!out || image_width <= 0 || image_height <= 0) return AXC_E_ARGUMENT;
    axc_params_defaults(out, (uint32_t)image_width, (uint32_t)image_height, hb.centre[0], hb.centre[1]);
    out->rho_ref = hb.rho_ref;
    out->rho_max = 1.02 * hb.rho_data;
    axc_radial_params& f = out->distortion;
    axc_radial_params& g = out->viewpoint_shift;
    if (hb.form == HbOptions::Form::polynomial) {
        set_radial_poly(f, hb.f_powers, hb.f_coeffs.data());
        if (hb.noncentral) set_radial_poly(g, hb.shift_powers, hb.shift_coeffs.data());
    } else {
        if (samples < 2 || samples > AXC_TABLE_MAX_SAMPLES) return AXC_E_ARGUMENT;
        if (hb.bin_rho.empty()) return AXC_E_ARGUMENT;
        // Table samples at i rho_max / (n - 1), from the bins; inside the
        // innermost bin f follows the even fit through the inner bins, so
        // f(0) is not the first bin's value carried inwards.
        const double f0 = f_at_centre(hb), r_in = hb.bin_rho.front();
        f.kind = AXC_RADIAL_TABLE;
        f.count = samples;
        f.table_rho_max = out->rho_max;
        g.kind = hb.noncentral ? AXC_RADIAL_TABLE : AXC_RADIAL_ZERO;
        g.count = hb.noncentral ? samples : 0;
        g.table_rho_max = hb.noncentral ? out->rho_max : 0;
        for (int i = 0; i < samples; ++i) {
            const double rho = i * out->rho_max / (samples - 1);
            f.value[i] = rho < r_in ? f0 + (hb.bin_f.front() - f0) * (rho / r_in) * (rho / r_in)
                                    : hb.focal_length(rho);
            if (hb.noncentral) g.value[i] = hb.shift(rho);
        }
    }
    axc_model m;
    return axc_model_init(&m, out);
}

}  // namespace axcam
