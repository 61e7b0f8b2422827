// distortion_centre.hpp — estimating the distortion centre (Tardif, Sturm,
// Trudeau, Roy, §V) by repeated evaluation of a criterion at candidate
// centres, coarse to fine. The paper's criterion (spread of the per-circle IAC
// principal points) needs the IAC method, which Axcam does not implement; the
// default here is the residual of the radial constraint (11), which holds
// exactly only at the true centre, or HB's own residual (the default: measured
// to be the more accurate of the two). See docs/distortion-centre.md.
#pragma once

#include <limits>
#include <vector>

#include "calib/hb_calibration.hpp"
#include "core/session.hpp"

namespace axcam {

enum class CentreCriterion {
    radial,  // RMS distance of the corners from their radial lines (11), px; cheap, weak
    hb_rms   // HbResult::rms of hb_calibrate() at the candidate centre (default: more accurate)
};

struct CentreSearchOptions {
    CentreCriterion criterion = CentreCriterion::hb_rms;
    // Start of the search, px; NaN: the image centre ((w - 1) / 2, (h - 1) / 2).
    double start[2] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
    // Grids of (2 k + 1)^2 candidates: half-width and step per level, each
    // level centred on the best candidate of the one before.
    std::vector<double> half_widths = {32, 8, 2, 0.5};
    std::vector<double> steps = {8, 2, 0.5, 0.125};
    bool quadratic_refine = true;  // sub-step minimum from the last 3 x 3 neighbourhood
};

struct CentreSearchResult {
    double centre[2] = {0, 0};        // px
    double criterion = 0;             // value at centre
    double seconds = 0;               // wall time of the search
    int evaluations = 0;
    // The first (coarsest) grid, row-major, y outer: surface_n x surface_n
    // values with spacing surface_step around surface_origin (its centre).
    std::vector<double> surface;
    int surface_n = 0;
    double surface_step = 0;
    double surface_origin[2] = {0, 0};
};

// RMS distance (px) of every corner from the radial line through `centre`
// towards the chart point mapped by the view's fitted (11), with n - 5 degrees
// of freedom per view. Views with fewer than 8 corners or collinear chart
// points are left out. Throws std::invalid_argument for no views,
// std::runtime_error when no view is usable.
double radial_criterion(const Observations& obs, const double centre[2]);

// The criterion chosen in `options` at one centre (hb_rms: base with centre
// replaced; a failed HB solve counts as +infinity).
double centre_criterion(const Observations& obs, const HbOptions& base, CentreCriterion criterion,
                        const double centre[2]);

// Coarse-to-fine grid search. Throws std::invalid_argument for no views or
// inconsistent grid options, std::runtime_error when the criterion is not
// finite anywhere on the first grid.
CentreSearchResult find_distortion_centre(const Observations& obs, const HbOptions& base,
                                          const CentreSearchOptions& options = CentreSearchOptions());

// Dense input thinned to about `per_view` correspondences a view (every
// k-th, so spread over the image as the input is): keeps the search to
// seconds and its criterion smooth. Sparse views are kept as they are.
Observations thin_for_centre_search(const Observations& obs, size_t per_view = 2000);

// The criterion on an n x n grid of the given step around `centre`
// (row-major, y outer), e.g. to plot it.
std::vector<double> criterion_surface(const Observations& obs, const HbOptions& base, CentreCriterion criterion,
                                      const double centre[2], int n, double step);

}  // namespace axcam
