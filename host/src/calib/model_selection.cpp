// model_selection.cpp — see model_selection.hpp.
//
// The search: a few starts on the (dist, shift, sensor) lattice, then rounds
// that score the unscored neighbours of the best candidate and the simpler
// neighbours of the one the rule chooses, until a round adds none. Each round
// runs its candidates' all-views fits, then their first two folds, then (for
// those not pruned) the other folds, each stage on all cores.
#include "calib/model_selection.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace axcam {

std::string Candidate::label() const
{
    if (model == ModelKind::ocam) return "ocam (Scaramuzza)";
    const std::string terms = shift ? std::to_string(dist) + "+" + std::to_string(shift) : std::to_string(dist);
    return std::string(shift ? "noncentral " : "central ") + terms + " " + to_string(sensor);
}

int Candidate::parameters() const
{
    if (model == ModelKind::ocam) return 8;
    return (sensor == SensorKind::homography ? 6 : 4) + dist + shift;
}

CalibrationOptions Candidate::options(const CalibrationOptions& base) const
{
    CalibrationOptions o = base;
    o.model = model;
    o.dist_params = dist;
    o.shift_params = model == ModelKind::noncentral ? shift : 0;
    o.sensor = model == ModelKind::ocam ? SensorKind::affine : sensor;
    o.warm_start = nullptr;
    return o;
}

Candidate lattice_reference()
{
    Candidate c;  // non-central 6+2 affine
    return c;
}

bool Candidate::operator==(const Candidate& o) const
{
    if (model == ModelKind::ocam || o.model == ModelKind::ocam) return model == o.model;
    return dist == o.dist && shift == o.shift && sensor == o.sensor;
}

Observations observations_for_selection(const Observations& obs, const CalibrationOptions& base)
{
    if (!base.drop_gross_errors && !(base.outlier_px > 0)) return obs;
    CalibrationOptions o = lattice_reference().options(base);
    o.uncertainty = false;
    o.progress = false;
    const CalibrationResult r = calibrate(obs, o);
    Observations clean = obs;
    for (size_t j = 0; j < clean.views.size() && j < r.corner_dropped.size(); ++j) {
        std::vector<Corner> kept;
        for (size_t i = 0; i < obs.views[j].corners.size(); ++i)
            if (i >= r.corner_dropped[j].size() || !r.corner_dropped[j][i]) kept.push_back(obs.views[j].corners[i]);
        clean.views[j].corners = std::move(kept);
    }
    return clean;
}

namespace {

constexpr int kMinDist = 4, kMaxDist = 8, kPruneFolds = 2, kMaxRefits = 3;

Candidate lattice(int dist, int shift, SensorKind sensor)
{
    Candidate c;
    c.model = shift ? ModelKind::noncentral : ModelKind::central;
    c.dist = dist;
    c.shift = shift;
    c.sensor = sensor;
    return c;
}

// The lattice points one step away: dist +-1, shift +-1, the other sensor.
std::vector<Candidate> neighbours(const Candidate& c, const SelectionOptions& so)
{
    std::vector<Candidate> out;
    if (c.model == ModelKind::ocam) return {lattice(kMinDist, 0, SensorKind::affine)};  // its nearest: f0, f2, f4, f6
    const SensorKind other = c.sensor == SensorKind::affine ? SensorKind::homography : SensorKind::affine;
    for (int d : {-1, 1})
        if (c.dist + d >= kMinDist && c.dist + d <= kMaxDist) out.push_back(lattice(c.dist + d, c.shift, c.sensor));
    const std::vector<int>& g = so.shift_orders;
    const auto at = std::find(g.begin(), g.end(), c.shift);
    if (at != g.end() && at != g.begin()) out.push_back(lattice(c.dist, *(at - 1), c.sensor));
    if (at != g.end() && at + 1 != g.end()) out.push_back(lattice(c.dist, *(at + 1), c.sensor));
    if (!so.restrict_sensor) out.push_back(lattice(c.dist, c.shift, other));
    return out;
}

std::vector<Candidate> starts(const SelectionOptions& so)
{
    const SensorKind s = so.restrict_sensor ? so.base.sensor : SensorKind::affine;
    const int g = so.shift_orders.back();
    std::vector<Candidate> out{lattice(6, g, s), lattice(6, 0, s)};
    if (!so.restrict_sensor) out.push_back(lattice(6, g, SensorKind::homography));
    if (!so.restrict_sensor || so.base.sensor == SensorKind::affine) out.push_back(Candidate{ModelKind::ocam, 4, 0});
    return out;
}

// One search: the scored candidates and what each round needs of them.
class Search {
public:
    Search(const Observations& obs, const SelectionOptions& so) : obs_(obs), so_(so) {}
    ModelSelection run();

private:
    void score(const std::vector<Candidate>& batch);
    void fit_all_views(const std::vector<size_t>& idx);
    void run_folds(const std::vector<size_t>& idx, int first, int last);
    void prune_by_fit(const std::vector<size_t>& idx);
    void prune(const std::vector<size_t>& idx);
    const ScoredCandidate* warm_source(const Candidate& c) const;
    bool has(const Candidate& c) const;
    int best() const;
    int chosen(int best) const;
    std::vector<Candidate> unconverged();
    std::vector<Candidate> next_round();

    const Observations& obs_;
    const SelectionOptions& so_;
    std::vector<ScoredCandidate> scored_;
    std::vector<HeldOut> heldout_;
    std::vector<Candidate> refitted_;  // one entry per re-fit (unconverged)
};

bool Search::has(const Candidate& c) const
{
    return std::any_of(scored_.begin(), scored_.end(), [&](const ScoredCandidate& s) { return s.candidate == c; });
}

// The all-views fit a new candidate starts from besides its linear start:
// the fitted neighbour of lowest RMS, else the fitted candidate of lowest RMS.
const ScoredCandidate* Search::warm_source(const Candidate& c) const
{
    const ScoredCandidate* out = nullptr;
    for (bool near : {true, false}) {
        const std::vector<Candidate> n = neighbours(c, so_);
        for (const ScoredCandidate& s : scored_) {
            if (!s.error.empty()) continue;
            if (near && std::find(n.begin(), n.end(), s.candidate) == n.end()) continue;
            if (!out || s.fit_rms_px < out->fit_rms_px) out = &s;
        }
        if (out) return out;
    }
    return nullptr;
}

// Every candidate from its linear start and from warm_source's fit; the
// lower RMS is kept. No uncertainty; one Ceres thread (the fits run in parallel).
void Search::fit_all_views(const std::vector<size_t>& idx)
{
    std::vector<WarmStart> warm(idx.size());
    std::vector<char> has_warm(idx.size(), 0);
    for (size_t i = 0; i < idx.size(); ++i)
        if (const ScoredCandidate* w = warm_source(scored_[idx[i]].candidate)) {
            warm[i] = warm_start_of(w->fit);
            has_warm[i] = 1;
        }
    std::vector<CalibrationResult> fits(2 * idx.size());
    std::vector<std::string> errors(2 * idx.size());
    parallel_for(2 * idx.size(), [&](size_t t) {
        const size_t i = t / 2;
        if (t % 2 && !has_warm[i]) {
            errors[t] = "no warm start";
            return;
        }
        CalibrationOptions o = scored_[idx[i]].candidate.options(so_.base);
        o.uncertainty = false;
        o.progress = false;
        o.threads = 1;
        o.gauss_newton_start = true;
        if (t % 2) o.warm_start = &warm[i];
        else o.spatial_first_stage = true;  // from the linear start: (25)'s cheap iterations first
        try {
            fits[t] = calibrate(obs_, o);
        } catch (const std::exception& e) {
            errors[t] = e.what();
        }
    });
    for (size_t i = 0; i < idx.size(); ++i) {
        ScoredCandidate& s = scored_[idx[i]];
        const bool lin = errors[2 * i].empty(), hot = errors[2 * i + 1].empty();
        if (!lin && !hot) {
            s.error = errors[2 * i];
            continue;
        }
        s.fit = std::move(fits[hot && (!lin || fits[2 * i + 1].rms_px < fits[2 * i].rms_px) ? 2 * i + 1 : 2 * i]);
        s.fit_rms_px = s.fit.rms_px;
    }
}

// Folds first..last-1 of the candidates idx that have an all-views fit.
void Search::run_folds(const std::vector<size_t>& idx, int first, int last)
{
    std::vector<std::pair<size_t, int>> tasks;
    for (size_t i : idx)
        if (scored_[i].scored())
            for (int k = first; k < last; ++k) tasks.emplace_back(i, k);
    std::vector<char> ok(tasks.size());
    parallel_for(tasks.size(), [&](size_t t) {
        const auto [i, k] = tasks[t];
        const CalibrationOptions o = scored_[i].candidate.options(so_.base);
        ok[t] = run_fold(obs_, o, scored_[i].fit, so_.folds, k, heldout_[i]);
    });
    for (size_t t = 0; t < tasks.size(); ++t) {
        HeldOut& h = heldout_[tasks[t].first];
        ++h.folds_run;
        h.folds_failed += !ok[t];
    }
}

// After the first folds: a candidate whose held-out RMS is above prune_ratio
// x the lowest one's on the same views (of the scored candidates and this
// batch) runs no more folds.
void Search::prune(const std::vector<size_t>& idx)
{
    std::vector<char> first(obs_.views.size(), 0);
    for (size_t j = 0; j < first.size(); ++j) first[j] = int(j % so_.folds) < kPruneFolds;
    double lowest = std::numeric_limits<double>::infinity();
    int lowest_at = -1;
    for (size_t i = 0; i < scored_.size(); ++i)
        if (scored_[i].scored() && heldout_[i].folds_failed == 0 && heldout_[i].rms_px(&first) < lowest) {
            lowest = heldout_[i].rms_px(&first);
            lowest_at = (int)i;
        }
    for (size_t i : idx) {
        if (!scored_[i].scored() || (int)i == lowest_at) continue;
        // Clearly worse: by the ratio, or by its excess over the lowest on the
        // same views, paired (the corner noise both share cancels), beyond
        // prune_se of its standard error; the 1-SE rule takes none beyond 1.
        double se = NAN;
        const double excess = lowest_at < 0 ? NAN : heldout_[i].difference_px(heldout_[lowest_at], &se);
        if (heldout_[i].rms_px(&first) > so_.prune_ratio * lowest || (se > 0 && excess > so_.prune_se * se))
            scored_[i].pruned = true;
    }
}

// Before any fold: a fit RMS (an optimistic held-out RMS) above prune_ratio
// x the lowest held-out RMS so far (or the batch's lowest fit RMS) is
// clearly worse.
void Search::prune_by_fit(const std::vector<size_t>& idx)
{
    double lowest = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < scored_.size(); ++i) {
        if (!scored_[i].scored()) continue;
        const bool in_batch = std::find(idx.begin(), idx.end(), i) != idx.end();
        const double rms = in_batch ? scored_[i].fit_rms_px : scored_[i].heldout_rms_px;
        if (in_batch || heldout_[i].folds_failed == 0) lowest = std::min(lowest, rms);
    }
    for (size_t i : idx)
        if (scored_[i].scored() && scored_[i].fit_rms_px > so_.prune_ratio * lowest) scored_[i].pruned = true;
}

void Search::score(const std::vector<Candidate>& batch)
{
    std::vector<size_t> idx;
    for (const Candidate& c : batch) {
        idx.push_back(scored_.size());
        ScoredCandidate s;
        s.candidate = c;
        s.label = c.label();
        s.parameters = c.parameters();
        scored_.push_back(std::move(s));
        heldout_.emplace_back(obs_.views.size());
    }
    fit_all_views(idx);
    prune_by_fit(idx);
    run_folds(idx, 0, kPruneFolds);
    prune(idx);
    run_folds(idx, kPruneFolds, so_.folds);
    for (size_t i : idx) {
        ScoredCandidate& s = scored_[i];
        const HeldOut& h = heldout_[i];
        s.heldout_rms_px = h.rms_px();
        s.heldout_se_px = h.se_px();
        s.heldout_corners = h.corners();
        s.heldout_views = h.views();
        s.folds_run = h.folds_run;
        s.folds_failed = h.folds_failed;
    }
}

// The lowest held-out RMS of the scored candidates, those without failed
// folds first; -1 if none.
int Search::best() const
{
    int b = -1;
    auto key = [&](int i) { return std::make_pair(scored_[i].folds_failed > 0, scored_[i].heldout_rms_px); };
    for (int i = 0; i < (int)scored_.size(); ++i)
        if (scored_[i].scored() && std::isfinite(scored_[i].heldout_rms_px) && (b < 0 || key(i) < key(b))) b = i;
    return b;
}

// The one-standard-error rule: of the candidates whose held-out RMS exceeds
// the best's by at most the standard error of that excess (paired over the
// views both measured), the fewest parameters (then the lower held-out RMS);
// one without failed folds over one with.
int Search::chosen(int b) const
{
    if (b < 0) return -1;
    int c = b;
    auto key = [&](int i) {
        return std::make_tuple(scored_[i].folds_failed > 0, scored_[i].parameters, scored_[i].heldout_rms_px);
    };
    for (int i = 0; i < (int)scored_.size(); ++i) {
        if (!scored_[i].scored() || i == b) continue;
        double se = 0;
        const double excess = heldout_[i].difference_px(heldout_[b], &se);
        if (excess <= se && key(i) < key(c)) c = i;
    }
    return c;
}

// A candidate whose fit RMS is above a neighbour's with fewer parameters
// (which it contains, so it can fit at least as well) did not converge: it
// leaves the table to be fitted again, now also from that neighbour's fit
// (at most kMaxRefits times: a better neighbour may come later).
std::vector<Candidate> Search::unconverged()
{
    std::vector<Candidate> out;
    for (size_t i = 0; i < scored_.size();) {
        const ScoredCandidate& x = scored_[i];
        const std::vector<Candidate> n = neighbours(x.candidate, so_);
        const bool behind = x.error.empty() &&
                            std::count(refitted_.begin(), refitted_.end(), x.candidate) < kMaxRefits &&
                            std::any_of(scored_.begin(), scored_.end(), [&](const ScoredCandidate& y) {
                                return y.error.empty() && y.parameters < x.parameters &&
                                       std::find(n.begin(), n.end(), y.candidate) != n.end() &&
                                       x.fit_rms_px > 1.001 * y.fit_rms_px;
                            });
        if (!behind) {
            ++i;
            continue;
        }
        out.push_back(x.candidate);
        refitted_.push_back(x.candidate);
        scored_.erase(scored_.begin() + i);
        heldout_.erase(heldout_.begin() + i);
    }
    return out;
}

// The unconverged candidates again, the unscored neighbours of the best, and
// those of the chosen with fewer parameters than it.
std::vector<Candidate> Search::next_round()
{
    std::vector<Candidate> out = unconverged();
    auto add = [&](const Candidate& c) {
        if (!has(c) && std::find(out.begin(), out.end(), c) == out.end()) out.push_back(c);
    };
    const int b = best(), c = chosen(b);
    if (b < 0) return out;
    for (const Candidate& n : neighbours(scored_[b].candidate, so_)) add(n);
    for (const Candidate& n : neighbours(scored_[c].candidate, so_))
        if (n.parameters() < scored_[c].parameters) add(n);
    return out;
}

ModelSelection Search::run()
{
    const auto start = std::chrono::steady_clock::now();
    for (std::vector<Candidate> batch = starts(so_); !batch.empty(); batch = next_round()) score(batch);
    ModelSelection m;
    m.folds = so_.folds;
    const int b = best(), c = chosen(b);
    if (b < 0) throw std::runtime_error("model selection: no candidate could be fitted and cross-validated");
    std::vector<int> order(scored_.size());
    for (int i = 0; i < (int)order.size(); ++i) order[i] = i;
    auto key = [&](int i) {
        const ScoredCandidate& s = scored_[i];
        return std::make_tuple(!s.error.empty(), s.pruned, s.folds_failed > 0,
                               std::isfinite(s.heldout_rms_px) ? s.heldout_rms_px : HUGE_VAL);
    };
    std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return key(x) < key(y); });
    for (size_t i = 0; i < scored_.size(); ++i)
        if (scored_[i].error.empty()) scored_[i].excess_px = heldout_[i].difference_px(heldout_[b], &scored_[i].excess_se_px);
    for (int i : order) {
        if (i == b) m.best = (int)m.table.size();
        if (i == c) m.chosen = (int)m.table.size();
        m.table.push_back(std::move(scored_[i]));
    }
    m.why = c == b ? "the lowest held-out RMS, no simpler candidate within 1 SE of it"
                   : "simplest within 1 SE of the best";
    m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return m;
}

}  // namespace

CalibrationOptions chosen_options(const ModelSelection& m, const CalibrationOptions& base, WarmStart* warm)
{
    const ScoredCandidate& c = m.table.at(m.chosen);
    CalibrationOptions o = c.candidate.options(base);
    *warm = warm_start_of(c.fit);
    o.warm_start = warm;
    return o;
}

ModelSelection select_model(const Observations& obs, const SelectionOptions& options)
{
    check_folds(obs, options.folds, "model selection");
    const Observations clean = observations_for_selection(obs, options.base);
    SelectionOptions so = options;
    so.base.drop_gross_errors = false;  // every candidate on the same corners
    so.base.outlier_px = 0;
    ModelSelection m = Search(clean, so).run();
    for (size_t j = 0; j < obs.views.size(); ++j)
        m.corners_left_out += int(obs.views[j].corners.size() - clean.views[j].corners.size());
    return m;
}

}  // namespace axcam
