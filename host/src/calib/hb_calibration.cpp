// hb_calibration.cpp — Tardif et al. §III-B, "HB", in Axcam's conventions
// (P_cam = R P_chart + t, x right, y down, z forward; ray (0,0,g) + s (x,y,f)).
//
// Per view: the radial constraint (11) gives M̄ = [R11 R12 t1; R21 R22 t2] up
// to scale (SVD); (12): the scale is 1/σ1 of its 2×2 block, (r31, r32) =
// ±sqrt(1 - (σ2/σ1)²) v2 (Tezaur (21) corrected, docs/calibration.md "Completing
// the rotation"); the sign of the first two rows from s > 0 (points in front
// along their rays), the sign of (r31, r32) — the 4 rotations R, DR, RD, DRD reduce to these two signs — from
// the joint system. (11)-(12) are radial_constraint.hpp's, shared with
// Tezaur's start (linear_init.cpp). Then the first two rows of (14c), with g = t_d:
//     f_d S1 − x t3 + x g_d = x S3,   f_d S2 − y t3 + y g_d = y S3,
// S = (R11 X + R12 Y + t1, R21 X + R22 Y + t2, r31 X + r32 Y), t3 = μ_v − (r31 X0 + r32 Y0),
// one linear least-squares problem for every f_d, g_d and t3 (i.e. μ_v).
// See docs/hb-calibration.md.
#include "calib/hb_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

// GCC 12 reports false -Wmaybe-uninitialized inside Eigen's triangular products.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Dense>
#pragma GCC diagnostic pop

#include "calib/radial_constraint.hpp"
#include "core/model_math.hpp"

namespace axcam {

namespace {

// Below this |(r31, r32)| (chart tilted < 3° from fronto-parallel) the two
// signs give nearly the same pose; either is accepted.
const double kSmallTilt = 0.05;
// A sign choice is clear when the other sign's cost is this many times larger.
const double kClearRatio = 4.0;

struct Term {
    int col;
    double value;
};

// Normal equations of a sparse least-squares problem, solved with Jacobi
// scaling (the columns mix px and m) and LDLT.
class NormalEquations {
public:
    explicit NormalEquations(int n) : N_(Eigen::MatrixXd::Zero(n, n)), b_(Eigen::VectorXd::Zero(n)) {}
    void add(const std::vector<Term>& row, double rhs)
    {
        for (const Term& a : row) {
            b_(a.col) += a.value * rhs;
            for (const Term& c : row) N_(a.col, c.col) += a.value * c.value;
        }
        bb_ += rhs * rhs;
        ++rows_;
    }
    // False if a column is empty or the scaled system's condition exceeds ~1e12 (1e6 for A).
    bool solve(Eigen::VectorXd& x, double* rms) const
    {
        const Eigen::Index n = N_.rows();
        Eigen::VectorXd scale(n);
        for (Eigen::Index j = 0; j < n; ++j) {
            if (!(N_(j, j) > 0)) return false;
            scale(j) = 1.0 / std::sqrt(N_(j, j));
        }
        const Eigen::MatrixXd Ns = scale.asDiagonal() * N_ * scale.asDiagonal();
        Eigen::LDLT<Eigen::MatrixXd> ldlt(Ns);
        const Eigen::VectorXd d = ldlt.vectorD();
        if (ldlt.info() != Eigen::Success || !(d.minCoeff() > 1e-12 * d.maxCoeff())) return false;
        x = scale.asDiagonal() * ldlt.solve(scale.asDiagonal() * b_);
        if (!x.allFinite()) return false;
        if (rms) {
            const double ss = x.dot(N_ * x) - 2 * x.dot(b_) + bb_;
            *rms = rows_ ? std::sqrt(std::max(0.0, ss) / (double)rows_) : 0.0;
        }
        return true;
    }

private:
    Eigen::MatrixXd N_;
    Eigen::VectorXd b_;
    double bb_ = 0;
    size_t rows_ = 0;
};

// One correspondence after (11)-(12): image point about the centre, and
// S of (14a) for the rotation with sign +1 of (r31, r32).
struct Sample {
    double x, y, rho;
    double S1, S2, S3;  // S3 for sign +1; sign -1 negates it
};

// A view after (11)-(12) (radial_constraint.hpp): M̄ scaled to a rotation's
// rows, the sign of (r31, r32) and its correspondences as Samples.
struct ViewFit {
    RadialPose radial;
    Eigen::Vector2d Q0 = Eigen::Vector2d::Zero();  // chart point on the optical axis (right null space of M̄)
    bool q0_finite = false;
    int sign = 1;
    std::vector<Sample> samples;
};

// (11)-(12) for one view. Rejected for too few correspondences (< 8), too
// few in front along their rays or away from the distortion centre, or what
// radial_pose() rejects.
Rejection fit_view(const View& view, const double centre[2], double rho_ref, ViewFit& fit)
{
    const size_t n = view.corners.size();
    if (n < 8) return "too few correspondences (" + std::to_string(n) + " < 8)";
    const Rejection why = radial_pose(view, centre, rho_ref, fit.radial);
    if (rejected(why)) return why;
    const RadialPose& r = fit.radial;
    if (r.votes < 0.8 * (double)n) return "no sign of M̄ puts the correspondences in front along their rays";
    // t_v0: B Q0 + t12 = 0. Far away (chart nearly parallel to the axis) it is
    // not needed: the system uses t3, mu only reports it.
    if (r.sigma2 > 1e-6 * r.sigma1) {
        fit.Q0 = -r.B.inverse() * r.t12;
        fit.q0_finite = true;
    }
    for (const Corner& k : view.corners) {
        Sample p;
        p.x = k.u - centre[0];
        p.y = k.v - centre[1];
        p.rho = std::hypot(p.x, p.y);
        if (!(p.rho > 1e-6 * rho_ref)) continue;  // no radial direction at the centre
        p.S1 = r.B(0, 0) * k.X + r.B(0, 1) * k.Y + r.t12(0);
        p.S2 = r.B(1, 0) * k.X + r.B(1, 1) * k.Y + r.t12(1);
        p.S3 = r.c(0) * k.X + r.c(1) * k.Y;
        fit.samples.push_back(p);
    }
    if (fit.samples.size() < 8) return "too few correspondences away from the distortion centre";
    return "";
}

// The unknowns f_d and t_d as columns: polynomial terms or bins.
struct Basis {
    HbOptions::Form form = HbOptions::Form::polynomial;
    bool noncentral = false;
    double rho_ref = 1, bin_px = 1;
    std::vector<int> f_powers, g_powers;
    std::map<int, int> f_bin, g_bin;  // knot -> column
    int gauge_knot = 0;               // DISCRETE, non-central: t_d = 0 there
    int columns = 0;

    int bin(double rho) const { return (int)std::floor(rho / bin_px); }
    // False if the radius falls in a bin that is not part of the model.
    bool terms(double rho, std::vector<Term>& f, std::vector<Term>& g) const
    {
        f.clear();
        g.clear();
        if (form == HbOptions::Form::polynomial) {
            const double t = rho / rho_ref;
            for (size_t k = 0; k < f_powers.size(); ++k) f.push_back({(int)k, std::pow(t, f_powers[k])});
            if (noncentral)
                for (size_t k = 0; k < g_powers.size(); ++k)
                    g.push_back({(int)(f_powers.size() + k), std::pow(t, g_powers[k])});
            return true;
        }
        // Linear interpolation between the knots k bin_px: f_d and t_d are
        // the values at the knots (no model error inside a bin).
        const double u = rho / bin_px;
        const int k = (int)std::floor(u);
        const double w = u - k;
        const auto a = f_bin.find(k), b = f_bin.find(k + 1);
        if (a == f_bin.end() || b == f_bin.end()) return false;
        f.push_back({a->second, 1 - w});
        f.push_back({b->second, w});
        if (noncentral) {
            const auto ga = g_bin.find(k), gb = g_bin.find(k + 1);  // absent: the gauge knot, t_d = 0
            if (ga != g_bin.end()) g.push_back({ga->second, 1 - w});
            if (gb != g_bin.end()) g.push_back({gb->second, w});
        }
        return true;
    }
};

// The rows (14c) of one correspondence: f_d S_i - q_i t3 + q_i g_d = q_i S3,
// i = 1, 2 (q = (x, y)), or their radial combination. Calls emit(row, rhs).
template <class Emit>
void rows_14c(const Sample& p, int sign, const std::vector<Term>& f, const std::vector<Term>& g, int t3_col,
              bool radial, Emit emit)
{
    std::vector<Term> row;
    auto one = [&](double Si, double qi) {
        row.clear();
        for (const Term& a : f) row.push_back({a.col, a.value * Si});
        for (const Term& a : g) row.push_back({a.col, a.value * qi});
        row.push_back({t3_col, -qi});
        emit(row, qi * sign * p.S3);
    };
    if (radial) {
        one((p.x * p.S1 + p.y * p.S2) / p.rho, p.rho);
    } else {
        one(p.S1, p.x);
        one(p.S2, p.y);
    }
}

// Sign of (r31, r32) from the view alone: (14c) with a central even f of
// degree 2 or 4 and the sign that gives f(0) > 0. Flipping the sign maps a
// solution (f, t3) to (-f, -t3) exactly, so one solve decides.
bool provisional_sign(ViewFit& fit, double rho_ref)
{
    Basis basis;
    basis.rho_ref = rho_ref;
    basis.f_powers = fit.samples.size() >= 12 ? std::vector<int>{0, 2, 4} : std::vector<int>{0, 2};
    basis.columns = (int)basis.f_powers.size();
    NormalEquations ne(basis.columns + 1);
    std::vector<Term> f, gt;
    for (const Sample& p : fit.samples) {
        basis.terms(p.rho, f, gt);
        rows_14c(p, 1, f, gt, basis.columns, false, [&](const std::vector<Term>& r, double b) { ne.add(r, b); });
    }
    Eigen::VectorXd x;
    if (!ne.solve(x, nullptr)) return false;
    fit.sign = x(0) > 0 ? 1 : -1;
    return true;
}

// Cost of one view's rows for a sign of (r31, r32), with f and g fixed at x
// and the view's own t3 free (1-D least squares).
double view_cost(const ViewFit& fit, int sign, const Basis& basis, const Eigen::VectorXd& x, bool radial)
{
    double aa = 0, ar = 0, rr = 0;
    std::vector<Term> f, gt;
    for (const Sample& p : fit.samples) {
        if (!basis.terms(p.rho, f, gt)) continue;
        rows_14c(p, sign, f, gt, -1, radial, [&](const std::vector<Term>& row, double b) {
            double known = 0, a = 0;
            for (const Term& t : row) {
                if (t.col < 0) a = t.value;
                else known += t.value * x(t.col);
            }
            const double r = b - known;  // a t3 = r
            aa += a * a, ar += a * r, rr += r * r;
        });
    }
    return aa > 0 ? rr - ar * ar / aa : rr;
}

double tilt(const ViewFit& fit) { return std::hypot(fit.radial.c(0), fit.radial.c(1)); }

// The DISCRETE knots: k bin_px for every interval [k, k + 1) holding at
// least min_bin_points correspondences (both ends); g columns for all but
// the gauge knot.
void choose_bins(const std::vector<ViewFit>& fits, const std::vector<size_t>& used, const HbOptions& o,
                 Basis& basis, std::vector<std::string>& warnings)
{
    std::map<int, int> count;  // interval -> correspondences
    std::map<int, double> weight;  // knot -> sum of its hat weights
    for (size_t j : used)
        for (const Sample& p : fits[j].samples) {
            const double u = p.rho / basis.bin_px;
            const int k = (int)std::floor(u);
            ++count[k];
            weight[k] += 1 - (u - k);
            weight[k + 1] += u - k;
        }
    // An interval is used if it has the points and both its knots carry half
    // of that weight (else, e.g., the innermost knot is set by a few points
    // near its far end and f_d, t_d there are noise).
    std::map<int, bool> knots;
    int dropped = 0;
    for (const auto& kv : count) {
        const double half = 0.5 * o.min_bin_points;
        if (kv.second < o.min_bin_points || weight[kv.first] < half || weight[kv.first + 1] < half) {
            ++dropped;
            continue;
        }
        knots[kv.first] = knots[kv.first + 1] = true;
    }
    // Gauge knot: the best-supported one. The innermost knot would be the
    // natural choice (g(0) = 0), but it has the fewest correspondences and its
    // f_d - t_d ambiguity (§II-B) then shifts every t_d and mu_v together.
    int gauge = knots.empty() ? 0 : knots.begin()->first, best = -1;
    for (const auto& kv : knots) {
        const int n = count[kv.first] + count[kv.first - 1];
        if (n > best) best = n, gauge = kv.first;
    }
    basis.gauge_knot = gauge;
    int col = 0;
    for (const auto& kv : knots) basis.f_bin[kv.first] = col++;
    if (o.noncentral)
        for (const auto& kv : knots)
            if (kv.first != gauge) basis.g_bin[kv.first] = col++;
    basis.columns = col;
    if (dropped)
        warnings.push_back(std::to_string(dropped) + " radius intervals with fewer than " +
                           std::to_string(o.min_bin_points) + " correspondences left out");
}

void check_options(const HbOptions& o)
{
    if (o.form == HbOptions::Form::polynomial) {
        if (std::find(o.f_powers.begin(), o.f_powers.end(), 0) == o.f_powers.end())
            throw std::invalid_argument("hb_calibrate: f needs the constant term (power 0)");
        for (int p : o.f_powers)
            if (p < 0 || p > AXC_POLY_MAX_DEGREE) throw std::invalid_argument("hb_calibrate: bad power of f");
        for (int p : o.shift_powers)
            if (p < 1 || p > AXC_POLY_MAX_DEGREE)
                throw std::invalid_argument("hb_calibrate: powers of the shift must be 1..19 (no t^0: the gauge)");
    } else {
        if (!(o.bin_px > 0)) throw std::invalid_argument("hb_calibrate: bin_px must be positive");
        if (o.min_bin_points < 1) throw std::invalid_argument("hb_calibrate: min_bin_points must be >= 1");
    }
}


// The columns of f_d and t_d: POLYNOMIAL's powers now; DISCRETE's bins are
// chosen with the views in use (choose_bins).
Basis unknowns(const HbOptions& o, double rho_ref)
{
    Basis basis;
    basis.form = o.form;
    basis.noncentral = o.noncentral;
    basis.rho_ref = rho_ref;
    basis.bin_px = o.bin_px;
    if (o.form == HbOptions::Form::polynomial) {
        basis.f_powers = o.f_powers;
        if (o.noncentral) basis.g_powers = o.shift_powers;
        basis.columns = (int)(basis.f_powers.size() + basis.g_powers.size());
    }
    return basis;
}

// One run of HB: each view's fit of (11)-(12), the views in use, the
// unknowns f_d, t_d and the joint solution x of (14c) (the columns of the
// basis, then one t3 per view in use).
struct HbSystem {
    HbSystem(const Observations& obs, const HbOptions& o, double rho_ref, std::vector<std::string>& warnings)
        : obs(obs), o(o), rho_ref(rho_ref), warnings(warnings), basis(unknowns(o, rho_ref))
    {
    }
    const Observations& obs;
    const HbOptions& o;
    const double rho_ref;
    std::vector<std::string>& warnings;  // one per skipped view or dropped bin
    Basis basis;
    std::vector<ViewFit> fits;           // per view
    std::vector<size_t> used;
    Eigen::VectorXd x;
    double rms = 0;

    void skip(size_t j, const std::string& why)
    {
        warnings.push_back("view '" + obs.views[j].name + "' skipped: " + why);
    }

    // Per view: (11)-(12) and the provisional sign of (r31, r32).
    void fit_views(const double centre[2])
    {
        fits.assign(obs.views.size(), ViewFit());
        for (size_t j = 0; j < obs.views.size(); ++j) {
            Rejection why = fit_view(obs.views[j], centre, rho_ref, fits[j]);
            if (!rejected(why) && !provisional_sign(fits[j], rho_ref)) why = "its own system (14c) is singular";
            if (rejected(why)) {
                skip(j, why);
                continue;
            }
            used.push_back(j);
        }
    }

    // The joint system: 2n x (D + V) central, 2n x (2D - 1 + V) non-central.
    void solve()
    {
        if (used.size() < 3) {
            std::string msg = "hb_calibrate: " + std::to_string(used.size()) + " usable views, at least 3 needed";
            for (const std::string& w : warnings) msg += "\n  " + w;
            throw std::runtime_error(msg);
        }
        if (o.form == HbOptions::Form::discrete) {
            basis.f_bin.clear();
            basis.g_bin.clear();
            std::vector<std::string> notes;
            choose_bins(fits, used, o, basis, notes);
        }
        NormalEquations ne(basis.columns + (int)used.size());
        std::vector<Term> f, g;
        for (size_t u = 0; u < used.size(); ++u)
            for (const Sample& p : fits[used[u]].samples)
                if (basis.terms(p.rho, f, g))
                    rows_14c(p, fits[used[u]].sign, f, g, basis.columns + (int)u, o.radial_rows,
                             [&](const std::vector<Term>& r, double b) { ne.add(r, b); });
        if (!ne.solve(x, &rms))
            throw std::runtime_error("hb_calibrate: the joint system (14c) for f_d, t_d and mu_v is singular");
    }

    // Each view's sign is the one whose rows the joint f, g explain best.
    // Returns the views without a clear choice.
    std::vector<size_t> update_signs(int& changed)
    {
        std::vector<size_t> unclear;
        changed = 0;
        for (size_t j : used) {
            ViewFit& fit = fits[j];
            const double plus = view_cost(fit, 1, basis, x, o.radial_rows);
            const double minus = view_cost(fit, -1, basis, x, o.radial_rows);
            const int best = plus <= minus ? 1 : -1;
            if (best != fit.sign) ++changed;
            fit.sign = best;
            const double lo = std::min(plus, minus), hi = std::max(plus, minus);
            if (tilt(fit) > kSmallTilt && !(hi > kClearRatio * lo)) unclear.push_back(j);
        }
        return unclear;
    }

    // The 4 rotations (R, DR, RD, DRD): solve, update the signs and re-solve
    // until none changes; views without a clear choice are skipped.
    void choose_rotations()
    {
        solve();
        std::vector<size_t> unclear;
        for (int round = 0; round < 8; ++round) {
            int changed = 0;
            unclear = update_signs(changed);
            if (changed == 0) break;
            solve();
        }
        if (unclear.empty()) return;
        for (size_t j : unclear) skip(j, "no clear choice among the 4 rotations (R, DR, RD, DRD)");
        std::vector<size_t> kept;
        for (size_t j : used)
            if (std::find(unclear.begin(), unclear.end(), j) == unclear.end()) kept.push_back(j);
        used = kept;
        solve();
    }

    // The joint choice is symmetric under flipping every view (f, t3, g -> -f,
    // -t3, -g): the axis looks forward, f > 0 in the innermost circle.
    void look_forward()
    {
        std::vector<Term> f0, g0;
        double rho_min = 1e300;
        for (size_t j : used)
            for (const Sample& p : fits[j].samples)
                if (basis.terms(p.rho, f0, g0)) rho_min = std::min(rho_min, p.rho);
        basis.terms(o.form == HbOptions::Form::polynomial ? 0.0 : rho_min, f0, g0);
        double f_inner = 0;
        for (const Term& t : f0) f_inner += t.value * x(t.col);
        if (f_inner < 0) {
            x = -x;
            for (size_t j : used) fits[j].sign = -fits[j].sign;
        }
        if (!(std::fabs(f_inner) > 0)) throw std::runtime_error("hb_calibrate: f at the centre is 0");
    }
};

// Poses (t3 from the system; mu_v = t3 + r31 X0 + r32 Y0) and rho_data.
void store_views(const HbSystem& hb, HbResult& out)
{
    for (size_t u = 0; u < hb.used.size(); ++u) {
        const size_t j = hb.used[u];
        const ViewFit& fit = hb.fits[j];
        const double t3 = hb.x(hb.basis.columns + (Eigen::Index)u);
        out.poses[j] = fit.radial.pose(fit.sign, t3);
        const Eigen::Vector2d& c = fit.radial.c;
        if (fit.q0_finite) out.mu[j] = t3 + fit.sign * (c(0) * fit.Q0(0) + c(1) * fit.Q0(1));
        out.view_used[j] = true;
        for (const Sample& s : fit.samples) out.rho_data = std::max(out.rho_data, s.rho);
    }
}

// f_d and t_d: POLYNOMIAL's coefficients, or DISCRETE's knots.
void store_functions(HbSystem& hb, HbResult& out)
{
    const Basis& basis = hb.basis;
    const Eigen::VectorXd& x = hb.x;
    if (hb.o.form == HbOptions::Form::polynomial) {
        out.f_powers = basis.f_powers;
        out.shift_powers = basis.g_powers;
        out.f_coeffs.assign(x.data(), x.data() + basis.f_powers.size());
        out.shift_coeffs.assign(x.data() + basis.f_powers.size(), x.data() + basis.columns);
        return;
    }
    std::map<int, int> count;  // knot -> correspondences in its two intervals
    for (size_t j : hb.used)
        for (const Sample& s : hb.fits[j].samples) {
            const int k = basis.bin(s.rho);
            ++count[k], ++count[k + 1];
        }
    out.gauge_rho = basis.gauge_knot * hb.o.bin_px;
    for (const auto& kv : basis.f_bin) {
        out.bin_rho.push_back(kv.first * hb.o.bin_px);
        out.bin_count.push_back(count[kv.first]);
        out.bin_f.push_back(x(kv.second));
        const auto jt = basis.g_bin.find(kv.first);
        out.bin_shift.push_back(jt == basis.g_bin.end() ? 0.0 : x(jt->second));
    }
    choose_bins(hb.fits, hb.used, hb.o, hb.basis, out.warnings);  // only to report dropped bins
}

}  // namespace

HbResult hb_calibrate(const Observations& obs, const HbOptions& o)
{
    check_options(o);
    HbResult out;
    out.form = o.form;
    out.noncentral = o.noncentral;
    out.rho_ref = correspondence_radius(obs, o.centre, o.rho_ref, "hb_calibrate", out.centre);
    const size_t V = obs.views.size();
    out.view_used.assign(V, false);
    out.poses.assign(V, Pose());
    out.mu.assign(V, std::numeric_limits<double>::quiet_NaN());

    HbSystem hb(obs, o, out.rho_ref, out.warnings);
    hb.fit_views(out.centre);
    hb.choose_rotations();
    hb.look_forward();
    out.rms = hb.rms;
    store_views(hb, out);
    store_functions(hb, out);
    return out;
}

}  // namespace axcam
