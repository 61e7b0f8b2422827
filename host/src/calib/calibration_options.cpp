// calibration_options.cpp — one table of names per enum; to_string, parse and
// accepted_names read it.
#include "calib/calibration_options.hpp"

#include <cmath>
#include <iterator>
#include <stdexcept>
#include <utility>

namespace axcam {

namespace {

// The names of each enum's values, as the command line and report.json spell them.
using std::pair;
constexpr pair<ModelKind, const char*> kModelNames[] = {
    {ModelKind::ocam, "ocam"}, {ModelKind::central, "central"}, {ModelKind::noncentral, "noncentral"}};
constexpr pair<SensorKind, const char*> kSensorNames[] = {{SensorKind::homography, "homography"},
                                                          {SensorKind::affine, "affine"}};
constexpr pair<CostKind, const char*> kCostNames[] = {{CostKind::reprojection, "reprojection"},
                                                      {CostKind::spatial, "spatial"}};
constexpr pair<LossKind, const char*> kLossNames[] = {
    {LossKind::none, "none"}, {LossKind::huber, "huber"}, {LossKind::cauchy, "cauchy"}};
constexpr pair<InitMethod, const char*> kInitNames[] = {
    {InitMethod::tezaur, "tezaur"}, {InitMethod::hb, "hb"}, {InitMethod::rcc, "rcc"}};

// names(Kind{}): the table of Kind.
const auto& names(ModelKind) { return kModelNames; }
const auto& names(SensorKind) { return kSensorNames; }
const auto& names(CostKind) { return kCostNames; }
const auto& names(LossKind) { return kLossNames; }
const auto& names(InitMethod) { return kInitNames; }

// nullptr for a value outside the enum.
template <typename Kind>
const char* name_of(Kind k)
{
    for (const auto& [value, name] : names(Kind{}))
        if (value == k) return name;
    return nullptr;
}

template <typename Kind>
bool value_of(const std::string& s, Kind* k)
{
    for (const auto& [value, name] : names(Kind{}))
        if (s == name) {
            *k = value;
            return true;
        }
    return false;
}

// "calibrate: model must be ocam, central or noncentral, not value 7" for a
// value cast from outside the enum.
template <typename Kind>
void check_kind(Kind k, const char* what)
{
    if (!name_of(k))
        throw std::invalid_argument(std::string("calibrate: ") + what + " must be " + accepted_names<Kind>() +
                                    ", not value " + std::to_string((int)k));
}

}  // namespace

template <typename Kind>
std::string accepted_names()
{
    const auto& table = names(Kind{});
    const size_t n = std::size(table);
    std::string s;
    for (size_t i = 0; i < n; ++i) s += (i == 0 ? "" : i + 1 < n ? ", " : " or ") + std::string(table[i].second);
    return s;
}

template std::string accepted_names<ModelKind>();
template std::string accepted_names<SensorKind>();
template std::string accepted_names<CostKind>();
template std::string accepted_names<LossKind>();
template std::string accepted_names<InitMethod>();

const char* to_string(ModelKind k) { return name_of(k) ? name_of(k) : "unknown"; }
const char* to_string(SensorKind k) { return name_of(k) ? name_of(k) : "unknown"; }
const char* to_string(CostKind k) { return name_of(k) ? name_of(k) : "unknown"; }
const char* to_string(LossKind k) { return name_of(k) ? name_of(k) : "unknown"; }
const char* to_string(InitMethod k) { return name_of(k) ? name_of(k) : "unknown"; }

bool parse(const std::string& name, ModelKind* k) { return value_of(name, k); }
bool parse(const std::string& name, SensorKind* k) { return value_of(name, k); }
bool parse(const std::string& name, CostKind* k) { return value_of(name, k); }
bool parse(const std::string& name, LossKind* k) { return value_of(name, k); }
bool parse(const std::string& name, InitMethod* k) { return value_of(name, k); }

void check_options(const CalibrationOptions& o)
{
    check_kind(o.model, "model");
    check_kind(o.sensor, "sensor");
    check_kind(o.cost, "cost");
    check_kind(o.loss, "loss");
    auto bad = [](const std::string& why) { throw std::invalid_argument("calibrate: " + why); };
    if (o.loss != LossKind::none && !(o.loss_scale > 0)) bad("loss_scale must be positive");
    if (!(o.outlier_px >= 0)) bad("outlier_px must be >= 0");
    check_kind(o.init, "init");
    if (std::isfinite(o.centre[0]) != std::isfinite(o.centre[1])) bad("centre needs both coordinates");
}

}  // namespace axcam
