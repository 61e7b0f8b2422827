// report.cpp — see report.hpp and docs/report.md.
#include "report/report.hpp"

#include <filesystem>
#include <stdexcept>

#include "calib/model_selection_table.hpp"
#include "io/output_set.hpp"
#include "report/advice_figure.hpp"
#include "report/report_data.hpp"
#include "report/report_figures.hpp"
#include "report/report_files.hpp"

namespace axcam {

ReportResult write_report(const ReportInput& in, const std::string& dir, OutputSet& outputs)
{
    ReportData d = report_data(in);
    const std::string nothing = nothing_measured(d);
    if (!nothing.empty()) throw std::runtime_error("nothing could be measured: " + nothing);  // and nothing written
    ReportResult out;
    auto file = [&](const std::string& name) {
        out.files.push_back((std::filesystem::path(dir) / name).string());
        return out.files.back();
    };
    draw_residuals(d, outputs, file("residuals.png"));
    draw_residual_histogram(d, outputs, file("residual_histogram.png"));
    draw_coverage(d, outputs, file("coverage.png"));
    draw_distortion(d, outputs, file("distortion.png"));
    draw_viewpoint_shift(d, outputs, file("viewpoint_shift.png"));
    draw_views(d, outputs, file("views.png"));
    // capture advice (advice_figure.hpp): with a result that has a covariance
    const ReportAdvice advice = report_advice(d);
    if (advice.advice) draw_advice(d, *advice.advice, outputs, file("advice.png"));
    if (const auto flag = advice_flag(advice)) d.flags.push_back(*flag);
    const std::string json_path = file("report.json"), summary_path = file("summary.txt");
    out.json = report_json(d, out.files);
    out.json["advice"] = advice_json(advice);
    out.summary = report_summary(d) + advice_summary(advice);
    if (in.model_selection) {  // the model search's ranking
        out.json["model_selection"] = selection_json(*in.model_selection);
        out.summary += "\nmodel search:\n" + selection_table(*in.model_selection);
    }
    for (const Flag& f : d.flags) out.flags.push_back(f.id);
    outputs.add(json_path, out.json.dump(2) + "\n");
    outputs.add(summary_path, out.summary);
    return out;
}

ReportResult write_report(const ReportInput& in, const std::string& dir)
{
    OutputSet outputs;
    ReportResult out = write_report(in, dir, outputs);
    outputs.commit();
    return out;
}

}  // namespace axcam
