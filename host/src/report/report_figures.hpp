// report_figures.hpp — the calibration report's pictures (docs/report.md),
// one function each: it draws the report's data (report_data.hpp) and stages
// the PNG for path in outputs. Throws std::runtime_error if the file cannot be
// staged.
#pragma once

#include <string>

#include "io/output_set.hpp"
#include "report/report_data.hpp"

namespace axcam {

// residuals.png: every residual as an arrow at its corner, magnified.
void draw_residuals(const ReportData& d, OutputSet& outputs, const std::string& path);
// residual_histogram.png: the residual magnitudes against a Rayleigh curve.
void draw_residual_histogram(const ReportData& d, OutputSet& outputs, const std::string& path);
// coverage.png: corners, the charts' hulls and the rings of incidence angle.
void draw_coverage(const ReportData& d, OutputSet& outputs, const std::string& path);
// distortion.png: f(rho) and the incidence angle.
void draw_distortion(const ReportData& d, OutputSet& outputs, const std::string& path);
// viewpoint_shift.png: g against the incidence angle.
void draw_viewpoint_shift(const ReportData& d, OutputSet& outputs, const std::string& path);
// views.png: the RMS of each view, outliers in red.
void draw_views(const ReportData& d, OutputSet& outputs, const std::string& path);

}  // namespace axcam
