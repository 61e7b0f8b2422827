// json_doc.hpp — the house's JSON, both ways: a parsed document read with
// checks whose errors name the file and the field ("rig.json: cameras[2].file:
// expected a string, got number"), and the layout the writers print (one
// corner, pose or number list per line). Shared by every JSON file of io/.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/session.hpp"
#include "io/file_reader.hpp"
#include "io/json_reader.hpp"

namespace axcam {

using ojson = nlohmann::ordered_json;  // keeps the documented field order

// Checked access to a parsed document; every error names file and field.
class Doc {
public:
    Doc(std::string file, const ReadLimit& limit) : file_(std::move(file)), root_(parse_json_file(file_, limit))
    {
        if (!root_.is_object()) fail("", "expected a JSON object at the top level");
    }
    const nlohmann::json& root() const { return root_; }

    [[noreturn]] void fail(const std::string& where, const std::string& what) const
    {
        throw std::runtime_error(file_ + ": " + (where.empty() ? "" : where + ": ") + what);
    }
    const nlohmann::json& field(const nlohmann::json& obj, const std::string& where, const char* key) const
    {
        if (!obj.is_object()) fail(where, std::string("expected an object, got ") + obj.type_name());
        const auto it = obj.find(key);
        if (it == obj.end()) fail(where, std::string("missing field \"") + key + "\"");
        return *it;
    }
    static std::string at(const std::string& where, const char* key)
    {
        return where.empty() ? key : where + "." + key;
    }
    static std::string at(const std::string& where, size_t i) { return where + "[" + std::to_string(i) + "]"; }

    double number(const nlohmann::json& v, const std::string& where) const
    {
        if (!v.is_number()) fail(where, std::string("expected a number, got ") + v.type_name());
        const double d = v.get<double>();
        if (!std::isfinite(d)) fail(where, "not a finite number");
        return d;
    }
    double number(const nlohmann::json& obj, const std::string& where, const char* key) const
    {
        return number(field(obj, where, key), at(where, key));
    }
    int positive_int(const nlohmann::json& obj, const std::string& where, const char* key) const
    {
        const double d = number(obj, where, key);
        if (!(d >= 1 && d <= 1e6 && d == std::floor(d)))
            fail(at(where, key), "expected a positive integer (at most 1000000)");
        return int(d);
    }
    bool boolean(const nlohmann::json& obj, const std::string& where, const char* key) const
    {
        const nlohmann::json& v = field(obj, where, key);
        if (!v.is_boolean()) fail(at(where, key), std::string("expected true or false, got ") + v.type_name());
        return v.get<bool>();
    }
    std::string str(const nlohmann::json& obj, const std::string& where, const char* key) const
    {
        const nlohmann::json& v = field(obj, where, key);
        if (!v.is_string()) fail(at(where, key), std::string("expected a string, got ") + v.type_name());
        return v.get<std::string>();
    }
    const nlohmann::json& array(const nlohmann::json& obj, const std::string& where, const char* key) const
    {
        const nlohmann::json& v = field(obj, where, key);
        if (!v.is_array()) fail(at(where, key), std::string("expected an array, got ") + v.type_name());
        return v;
    }
    // An array of finite numbers; n > 0 demands exactly n of them.
    std::vector<double> numbers(const nlohmann::json& obj, const std::string& where, const char* key, size_t n = 0) const
    {
        const nlohmann::json& a = array(obj, where, key);
        if (n && a.size() != n)
            fail(at(where, key), "expected " + std::to_string(n) + " numbers, got " + std::to_string(a.size()));
        std::vector<double> out;
        for (size_t i = 0; i < a.size(); ++i) out.push_back(number(a[i], at(at(where, key), i)));
        return out;
    }

private:
    std::string file_;
    nlohmann::json root_;
};


// A pose {"R": [9], "t": [3]} of obj; R must be a rotation (R R^T = I to 1e-9).
Pose read_pose(const Doc& d, const nlohmann::json& obj, const std::string& where);

// ---- writing --------------------------------------------------------------------

// v, or std::invalid_argument "cannot write non-finite WHAT" (JSON has no NaN).
double finite(double v, const char* what);
ojson finite_array(const std::vector<double>& values, const char* what);
template <size_t N>
ojson finite_array(const std::array<double, N>& values, const char* what)
{
    return finite_array(std::vector<double>(values.begin(), values.end()), what);
}
// {"name": name, "R": [...], "t": [...]}
ojson named_pose_json(const Pose& pose, const std::string& name);
// The document as the house prints it, with a final newline.
std::string to_text(const ojson& j);

}  // namespace axcam
