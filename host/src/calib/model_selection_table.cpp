// model_selection_table.cpp — see model_selection_table.hpp.
#include "calib/model_selection_table.hpp"

#include <cmath>
#include <cstdarg>
#include <cstdio>

namespace axcam {

namespace {

std::string fmt(const char* f, ...)
{
    char buf[512];
    va_list ap;
    va_start(ap, f);
    std::vsnprintf(buf, sizeof buf, f, ap);
    va_end(ap);
    return buf;
}

std::string row_text(const ModelSelection& m, int i)
{
    const ScoredCandidate& s = m.table[i];
    std::string line = fmt("%-26s %6d", s.label.c_str(), s.parameters);
    if (!s.error.empty()) return line + "  failed: " + s.error + "\n";
    if (s.folds_run == 0 || !std::isfinite(s.heldout_rms_px))  // pruned by its fit: no fold was run
        line += fmt(" %10.4f %21s %22s %5d of %d", s.fit_rms_px, "-", "-", s.folds_failed, s.folds_run);
    else
        line += fmt(" %10.4f %10.4f +- %.4f %+10.5f +- %.5f %5d of %d", s.fit_rms_px, s.heldout_rms_px,
                    s.heldout_se_px, s.excess_px, s.excess_se_px, s.folds_failed, s.folds_run);
    if (s.pruned)
        line += s.folds_run ? "  pruned: clearly worse after " + std::to_string(s.folds_run) + " folds"
                            : std::string("  pruned: its fit RMS alone is clearly worse");
    if (i == m.chosen) line += "  <- chosen: " + m.why;
    else if (i == m.best) line += "  <- best";
    return line + "\n";
}

}  // namespace

std::string selection_table(const ModelSelection& m)
{
    std::string out = fmt("%-26s %6s %10s %21s %22s %11s\n", "model", "params", "fit RMS", "held-out RMS +- SE",
                          "vs best +- SE", "folds lost");
    for (int i = 0; i < (int)m.table.size(); ++i) out += row_text(m, i);
    out += fmt("(px; %d-fold leave-views-out cross-validation, poses of the left-out views re-fitted; SE over the "
               "held-out views, \"vs best\" paired over the same views; folds lost: both fits threw; %zu candidates in "
               "%.1f s)\n",
               m.folds, m.table.size(), m.seconds);
    if (m.corners_left_out)
        out += fmt("(%d corners the reference fit, %s, found to be gross errors were left out of every candidate)\n",
                   m.corners_left_out, lattice_reference().label().c_str());
    return out;
}

nlohmann::json selection_json(const ModelSelection& m)
{
    nlohmann::json rows = nlohmann::json::array();
    for (int i = 0; i < (int)m.table.size(); ++i) {
        const ScoredCandidate& s = m.table[i];
        nlohmann::json r = {{"model", s.label}, {"parameters", s.parameters}};
        if (!s.error.empty()) {
            r["error"] = s.error;
        } else {
            r.update({{"fit_rms_px", s.fit_rms_px},
                      {"heldout_rms_px", s.heldout_rms_px},
                      {"heldout_se_px", s.heldout_se_px},
                      {"excess_px", s.excess_px},
                      {"excess_se_px", s.excess_se_px},
                      {"heldout_corners", s.heldout_corners},
                      {"heldout_views", s.heldout_views},
                      {"folds_run", s.folds_run},
                      {"folds_failed", s.folds_failed},
                      {"pruned", s.pruned}});
        }
        r["chosen"] = i == m.chosen;
        r["best"] = i == m.best;
        rows.push_back(r);
    }
    auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
    for (auto& r : rows)
        for (const char* k : {"heldout_rms_px", "heldout_se_px", "excess_px", "excess_se_px", "fit_rms_px"})
            if (r.contains(k)) r[k] = num(r[k].get<double>());
    return {{"folds", m.folds},
            {"rule", "the fewest parameters within one standard error of the lowest held-out RMS"},
            {"chosen", m.table[m.chosen].label},
            {"why", m.why},
            {"seconds", m.seconds},
            {"corners_left_out", m.corners_left_out},
            {"candidates", rows}};
}

}  // namespace axcam
