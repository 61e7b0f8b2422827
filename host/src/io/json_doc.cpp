// json_doc.cpp — see json_doc.hpp.
#include "io/json_doc.hpp"

namespace axcam {

Pose read_pose(const Doc& d, const nlohmann::json& obj, const std::string& where)
{
    const std::vector<double> R = d.numbers(obj, where, "R", 9), t = d.numbers(obj, where, "t", 3);
    // R R^T = I: a pose that is not a rotation would silently skew every check
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
            double s = 0;
            for (int k = 0; k < 3; ++k) s += R[3 * a + k] * R[3 * b + k];
            if (std::fabs(s - (a == b)) > 1e-9) d.fail(Doc::at(where, "R"), "not a rotation matrix");
        }
    Pose p;
    std::copy(R.begin(), R.end(), p.R.begin());
    std::copy(t.begin(), t.end(), p.t.begin());
    return p;
}

namespace {

bool is_flat(const ojson& j)
{
    for (const auto& c : j)
        if (c.is_structured()) return false;
    return true;
}

// Pretty-printing that keeps containers of plain values on one line: one
// corner, pose or test point per line instead of one number per line.
// Numbers come from nlohmann, which prints the shortest round-trip form.
void format(const ojson& j, int indent, std::string& out)
{
    if (!j.is_structured() || j.empty()) {
        out += j.dump();
        return;
    }
    const bool obj = j.is_object(), flat = is_flat(j);
    const std::string pad(indent + 2, ' ');
    out += obj ? '{' : '[';
    bool first = true;
    for (auto it = j.begin(); it != j.end(); ++it) {
        out += first ? "" : ",";
        out += flat ? (first ? "" : " ") : "\n" + pad;
        if (obj) out += ojson(it.key()).dump() + ": ";
        format(it.value(), indent + 2, out);
        first = false;
    }
    if (!flat) out += "\n" + std::string(indent, ' ');
    out += obj ? '}' : ']';
}

}  // namespace

double finite(double v, const char* what)
{
    if (!std::isfinite(v)) throw std::invalid_argument(std::string("cannot write non-finite ") + what);
    return v;
}

ojson finite_array(const std::vector<double>& values, const char* what)
{
    ojson a = ojson::array();
    for (double v : values) a.push_back(finite(v, what));
    return a;
}

std::string to_text(const ojson& j)
{
    std::string s;
    format(j, 0, s);
    return s + "\n";
}

ojson named_pose_json(const Pose& p, const std::string& name)
{
    ojson v;
    v["name"] = name;
    v["R"] = finite_array(p.R, "rotation");
    v["t"] = finite_array(p.t, "translation");
    return v;
}


}  // namespace axcam
