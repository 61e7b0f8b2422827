// args.cpp — argument parsing and the helpers every subcommand shares.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/errors.hpp"
#include "io/json_io.hpp"

#include "cli/cli.hpp"

namespace axcam::cli {

namespace {

bool listed(const std::vector<std::string>& names, const std::string& key)
{
    return std::find(names.begin(), names.end(), key) != names.end();
}

// Levenshtein distance: how many letters to insert, delete or change.
size_t edit_distance(const std::string& a, const std::string& b)
{
    std::vector<size_t> row(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
        size_t diagonal = row[0];
        row[0] = i;
        for (size_t j = 1; j <= b.size(); ++j) {
            const size_t above = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
            diagonal = above;
        }
    }
    return row[b.size()];
}

// "unknown option --modle (did you mean --model?); options: --board, ..., -o"
std::invalid_argument unknown_option(const std::string& typed, const std::string& key, const Command& c)
{
    std::vector<std::string> names = c.flags;
    names.insert(names.end(), c.options.begin(), c.options.end());
    std::sort(names.begin(), names.end());
    std::string message = "unknown option " + typed, closest;
    size_t best = 3;  // suggest a name within 2 edits only
    for (const std::string& n : names) {
        const size_t d = edit_distance(key, n);
        if (d < best) best = d, closest = n;
    }
    if (!closest.empty()) message += " (did you mean --" + closest + "?)";
    message += "; options:";
    for (size_t k = 0; k < names.size(); ++k)
        message += (k ? ", " : " ") + (names[k] == "output" ? std::string("-o") : "--" + names[k]);
    if (names.empty()) message += " none";
    return std::invalid_argument(message);
}

}  // namespace

Args parse(int argc, char** argv, const Command& c)
{
    Args a;
    for (int i = 0; i < argc; ++i) {
        const std::string s = argv[i];
        std::string typed = s, key, value;
        bool has_value = false;
        if (s.rfind("--", 0) == 0) {
            const size_t eq = s.find('=');
            has_value = eq != std::string::npos;
            typed = s.substr(0, eq);
            key = typed.substr(2);
            if (has_value) value = s.substr(eq + 1);
        } else if (s == "-o") {
            key = "output";
        } else if (s.size() > 1 && s[0] == '-' && std::isalpha(static_cast<unsigned char>(s[1]))) {
            throw unknown_option(s, s.substr(1), c);  // a negative number stays positional
        } else {
            a.positional.push_back(s);
            continue;
        }
        if (listed(c.flags, key)) {
            if (has_value) throw std::invalid_argument(typed + " takes no value, got '" + value + "'");
            a.options[key] = "1";
            continue;
        }
        if (!listed(c.options, key)) throw unknown_option(typed, key, c);
        if (!has_value) {
            // the next option is not a value: `--board --model central` lacks the board
            if (i + 1 >= argc || std::strncmp(argv[i + 1], "--", 2) == 0)
                throw std::invalid_argument(typed + " needs a value");
            value = argv[++i];
        }
        a.options[key] = value;
    }
    return a;
}

void size_option(const Args& a, const std::string& key, unsigned max, unsigned* w, unsigned* h)
{
    const std::string s = a.get(key);
    const size_t x = s.find('x');
    auto side = [&](const std::string& digits, unsigned long long* v) {
        if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) return false;
        *v = std::strtoull(digits.c_str(), nullptr, 10);  // ULLONG_MAX if it overflows: too large
        return true;
    };
    unsigned long long sw = 0, sh = 0;
    if (x == std::string::npos || !side(s.substr(0, x), &sw) || !side(s.substr(x + 1), &sh))
        throw std::invalid_argument("--" + key + " expects WxH, e.g. 1920x1080, got '" + s + "'");
    if (!sw || !sh) throw std::invalid_argument("--" + key + " " + s + ": width and height must be at least 1");
    if (sw > max || sh > max)
        throw std::invalid_argument("--" + key + " " + s + " is too large: at most " + std::to_string(max) +
                                    " px a side");
    *w = unsigned(sw);
    *h = unsigned(sh);
}

axc_params read_camera(const std::string& path)
{
    axc_params p;
    check_axc(axc_params_read_file(&p, path.c_str()), path);
    axc_model m;
    check_axc(axc_model_init(&m, &p), path);
    return p;
}

void write_camera(const axc_params& p, const std::string& path)
{
    check_axc(axc_params_write_file(&p, path.c_str()), path);
}

void write_camera(OutputSet& outputs, const axc_params& p, const std::string& path)
{
    std::string bytes(axc_params_encoded_size(&p), '\0');
    check_axc(axc_params_encode(&p, bytes.data(), bytes.size(), nullptr), path);
    outputs.add(path, bytes);
}

void refuse_same_outputs(const Args& a, const std::vector<std::string>& keys)
{
    auto name = [](const std::string& key) { return key == "output" ? std::string("-o") : "--" + key; };
    for (size_t i = 0; i < keys.size(); ++i)
        for (size_t j = i + 1; j < keys.size(); ++j)
            if (a.has(keys[i]) && a.has(keys[j]) && same_output(a.get(keys[i]), a.get(keys[j])))
                throw std::invalid_argument(name(keys[i]) + " and " + name(keys[j]) + " name the same file: " +
                                            a.get(keys[j]));
}

json stats_json(const ErrorStats& s)
{
    return {{"mean", s.mean}, {"max", s.max}, {"p90", s.p90}, {"count", s.count}, {"failed", s.failed}};
}

}  // namespace axcam::cli
