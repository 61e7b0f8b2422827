// model_selection_table.hpp — the model search's ranking as text (the
// command's table, the report's summary.txt) and as JSON (--report,
// report.json).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "calib/model_selection.hpp"

namespace axcam {

// One line per candidate (model, params, fit RMS, held-out RMS +- SE, its
// excess over the best +- the paired SE, folds failed of run), the chosen
// one marked with the reason, and a closing line on the folds and the time.
std::string selection_table(const ModelSelection& m);

nlohmann::json selection_json(const ModelSelection& m);

}  // namespace axcam
