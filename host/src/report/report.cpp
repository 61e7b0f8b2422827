// report.cpp — see report.hpp and docs/report.md.
#include "report/report.hpp"

#include <filesystem>
#include <stdexcept>

#include "io/json_io.hpp"
#include "report/report_data.hpp"
#include "report/report_figures.hpp"
#include "report/report_files.hpp"

namespace axcam {

ReportResult write_report(const ReportInput& in, const std::string& dir)
{
    const ReportData d = report_data(in);
    const std::string nothing = nothing_measured(d);
    if (!nothing.empty()) throw std::runtime_error("nothing could be measured: " + nothing);  // and nothing written
    std::filesystem::create_directories(dir);
    ReportResult out;
    auto file = [&](const std::string& name) {
        out.files.push_back((std::filesystem::path(dir) / name).string());
        return out.files.back();
    };
    draw_residuals(d, file("residuals.png"));
    draw_residual_histogram(d, file("residual_histogram.png"));
    draw_coverage(d, file("coverage.png"));
    draw_distortion(d, file("distortion.png"));
    draw_viewpoint_shift(d, file("viewpoint_shift.png"));
    draw_views(d, file("views.png"));
    const std::string json_path = file("report.json"), summary_path = file("summary.txt");
    out.json = report_json(d, out.files);
    out.summary = report_summary(d);
    for (const Flag& f : d.flags) out.flags.push_back(f.id);
    write_text_atomic(json_path, out.json.dump(2) + "\n");
    write_text_atomic(summary_path, out.summary);
    return out;
}

}  // namespace axcam
