// advice_figure.hpp — the capture advice in the calibration report
// (calib/capture_advice.hpp, docs/report.md "Capture advice"): advice.png,
// its lines in summary.txt, its object in report.json and the near-range flag.
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "calib/capture_advice.hpp"
#include "io/output_set.hpp"
#include "report/report_data.hpp"

namespace axcam {

// The advice for the report's calibration; none without a result that has a
// covariance (why_not then says so).
struct ReportAdvice {
    std::optional<CaptureAdvice> advice;
    std::string why_not;
};
ReportAdvice report_advice(const ReportData& d);

// The flag near_range_uncertainty, if the advice raises it.
std::optional<Flag> advice_flag(const ReportAdvice& a, const AdviceOptions& o = {});

// advice.png: the image frame, the per-region map of the best reduction one
// view there gives, the corners faint underneath, the suggestions numbered.
void draw_advice(const ReportData& d, const CaptureAdvice& a, OutputSet& outputs, const std::string& path);

// report.json "advice" (docs/report.md); {"available": false, "why_not"} without one.
nlohmann::json advice_json(const ReportAdvice& a);
// summary.txt's lines: "capture advice: ..." then the suggestions.
std::string advice_summary(const ReportAdvice& a);

}  // namespace axcam
