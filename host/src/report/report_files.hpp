// report_files.hpp — the calibration report's numbers as text: report.json and
// summary.txt (docs/report.md), from the report's data (report_data.hpp).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "report/report_data.hpp"

namespace axcam {

// What report.json holds; files: the report's files (paths; their names are listed).
nlohmann::json report_json(const ReportData& d, const std::vector<std::string>& files);

// What summary.txt holds.
std::string report_summary(const ReportData& d);

}  // namespace axcam
