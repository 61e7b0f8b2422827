// model_selection.hpp — the model chosen by the data: a search over the
// candidates (central / non-central, distortion orders 4-8, shift orders
// 0-2, affine and homography sensor; Scaramuzza's model) scored by K-fold
// leave-views-out cross-validation (compare.hpp's kernel), and the
// one-standard-error rule: the candidate with the fewest parameters whose
// held-out RMS is within one standard error of the best. Derivation, search
// and timing: docs/calibration.md, "Model choice".
#pragma once

#include <string>
#include <vector>

#include "calib/calibrate.hpp"
#include "calib/compare.hpp"
#include "core/session.hpp"

namespace axcam {

// A point of the lattice (dist 4..8, shift 0..2: shift 0 is the central
// model; sensor), or Scaramuzza's model (model ocam, the other fields unused).
struct Candidate {
    ModelKind model = ModelKind::noncentral;
    int dist = 6, shift = 2;
    SensorKind sensor = SensorKind::affine;

    std::string label() const;   // "noncentral 6+2 affine", "central 6 homography", "ocam (Scaramuzza)"
    int parameters() const;      // free intrinsics
    CalibrationOptions options(const CalibrationOptions& base) const;  // base's cost, loss, ... kept
    bool operator==(const Candidate& o) const;
};

struct SelectionOptions {
    int folds = 5;
    CalibrationOptions base;     // cost, loss, start, ... of every candidate
    bool restrict_sensor = false;  // only base.sensor's candidates (and no ocam for homography)
    // The lattice's shift orders, ascending, 0 (central) first. Order 1 is
    // left out by default: held-out views cannot tell it from order 2 (the
    // pose re-fit absorbs its axial error), true poses can (docs/calibration.md).
    std::vector<int> shift_orders{0, 2};
    double prune_ratio = 1.05;   // after the first two folds: held-out RMS above this x the best's
                                 // on the same views ends a candidate's folds
    double prune_se = 4.0;       // ... as does an excess over the best's above this x its paired SE
};

struct ScoredCandidate {
    Candidate candidate;
    std::string label;
    int parameters = 0;
    double fit_rms_px = NAN;     // all views
    double heldout_rms_px = NAN, heldout_se_px = NAN;  // over the folds run
    // held-out RMS minus the best's on the same views, and its paired SE
    double excess_px = NAN, excess_se_px = NAN;
    int heldout_corners = 0, heldout_views = 0;
    int folds_run = 0, folds_failed = 0;
    bool pruned = false;         // folds stopped: clearly worse than the best
    std::string error;           // the all-views fit failed: why
    CalibrationResult fit;       // the all-views fit (no uncertainty)
    bool scored() const { return error.empty() && !pruned; }
};

struct ModelSelection {
    std::vector<ScoredCandidate> table;  // by held-out RMS, failed and pruned last
    int best = -1, chosen = -1;          // indices into table; -1: nothing could be scored
    std::string why;                     // "simplest within 1 SE of the best", ...
    int folds = 0;
    double seconds = 0;
    int corners_left_out = 0;            // gross errors by the reference fit: no candidate saw them
};

// On observations_for_selection(obs, options.base), each candidate without
// dropping corners. Throws std::invalid_argument for folds < 2,
// std::runtime_error for fewer than folds + 2 views or if no candidate can be
// scored. The final fit: calibrate(obs, chosen_options(...)), which drops
// the gross errors again and reports them.
ModelSelection select_model(const Observations& obs, const SelectionOptions& options);

// The options of the chosen candidate (base's cost, loss, ... kept), started
// from its all-views fit: *warm, which must outlive them.
CalibrationOptions chosen_options(const ModelSelection& m, const CalibrationOptions& base, WarmStart* warm);

// The reference fit's model (non-central 6+2 affine): it decides which
// corners are gross errors for every candidate.
Candidate lattice_reference();

// The observations the candidates are fitted and scored on, the same corners
// for every candidate: obs without the corners the reference fit (base's
// drop_gross_errors or outlier_px) drops; obs itself if base drops none.
// The search then fits each candidate with dropping off (select_model).
Observations observations_for_selection(const Observations& obs, const CalibrationOptions& base);

}  // namespace axcam
