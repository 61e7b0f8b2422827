// args.cpp — argument parsing and the helpers every subcommand shares.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/errors.hpp"
#include "io/file_reader.hpp"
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
        } else if (s == "-j") {
            key = "jobs";
        } else if (s == "-v") {
            ++a.verbosity;
            continue;
        } else if (s.size() > 1 && s[0] == '-' && std::isalpha(static_cast<unsigned char>(s[1]))) {
            throw unknown_option(s, s.substr(1), c);  // a negative number stays positional
        } else {
            a.positional.push_back(s);
            continue;
        }
        if (listed(c.flags, key) || key == "verbose") {
            if (has_value) throw std::invalid_argument(typed + " takes no value, got '" + value + "'");
            if (key == "verbose") ++a.verbosity;
            else a.options[key] = "1";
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

int integer(const Args& a, const std::string& key, int def, int lo, int hi)
{
    double v = def;
    const std::string s = a.get(key);
    Rejection why = a.has(key) ? number_rejection(s, &v) : Rejection{};
    if (!rejected(why) && v != std::floor(v)) why = "'" + s + "' is not a whole number";
    if (!rejected(why) && (v < lo || v > hi)) why = "'" + s + "' is out of range";
    if (rejected(why))
        throw std::invalid_argument("--" + key + " expects a whole number in [" + std::to_string(lo) + ", " +
                                    std::to_string(hi) + "]: " + why);
    return int(v);
}

uint64_t u64_option(const Args& a, const std::string& key, uint64_t def)
{
    if (!a.has(key)) return def;
    const std::string s = a.get(key);
    errno = 0;
    const unsigned long long v = std::strtoull(s.c_str(), nullptr, 10);
    if (s.empty() || s.size() > 20 || s.find_first_not_of("0123456789") != std::string::npos || errno == ERANGE)
        throw std::invalid_argument("--" + key + " expects a whole number in [0, 18446744073709551615], got '" + s +
                                    "'");
    return v;
}

std::vector<std::string> split_fields(const std::string& s, char sep)
{
    std::vector<std::string> out(1);
    for (char ch : s) {
        if (ch == sep) out.emplace_back();
        else out.back() += ch;
    }
    return out;
}

bool split_numbers(const std::string& s, char sep, std::vector<double>& out)
{
    out.clear();
    for (const std::string& field : split_fields(s, sep)) {
        double v;
        if (rejected(number_rejection(field, &v))) return false;
        out.push_back(v);
    }
    return true;
}

std::string file_kind_of(const std::string& bytes)
{
    const std::string head = bytes.substr(0, 512);
    const size_t n = head.size();
    // the magics of docs/parameter-file.md and docs/map-file.md, then common formats
    if (!n) return "an empty file";
    for (const char* magic : {"\x89" "AXC\r\n\x1a\n", "\x89" "AXM\r\n\x1a\n"})
        if (n < 8 && std::string(magic, n) == head) return "a truncated Axcam file (it ends inside its magic bytes)";
    if (head.rfind("\x89" "AXC\r\n\x1a\n", 0) == 0) return "an Axcam parameter file (.axc)";
    if (head.rfind("\x89" "AXM\r\n\x1a\n", 0) == 0) return "an Axcam map file (.axm)";
    if (head.rfind("\x89PNG", 0) == 0) return "a PNG image";
    if (head.rfind("\xff\xd8\xff", 0) == 0) return "a JPEG image";
    if (std::find(head.begin(), head.end(), '\0') != head.end()) return "binary data";
    const size_t first = head.find_first_not_of(" \t\r\n");
    if (first != std::string::npos && (head[first] == '{' || head[first] == '[')) return "JSON text";
    for (unsigned char c : head)
        if (c < 0x20 && c != '\t' && c != '\n' && c != '\r') return "binary data";
    return "text";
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

// A file that is not a parameter file, named for what it is (file_kind_of).
[[noreturn]] static void refuse_other_kind(const std::string& path, const std::string& head)
{
    const std::string kind = file_kind_of(head);
    if (kind == "an empty file" || kind.rfind("a truncated", 0) == 0)
        throw std::runtime_error(path + ": " + kind + ", not an Axcam parameter file");
    std::string hint;
    if (kind == "text") hint = " (an OCamCalib calib_results.txt is imported by axcam convert --from ocamcalib)";
    throw std::runtime_error(path + ": not an Axcam parameter file (bad magic): it is " + kind + hint);
}

// The file is opened and read once: a FIFO or a device (/dev/zero, a pipe
// fed by `yes`) cannot be read a second time to say what it holds. At most
// AXC_FILE_MAX_SIZE bytes are taken; the first ones are looked at before the
// rest is read, so that an endless stream of text is named as text.
axc_params read_camera(const std::string& path)
{
    // What the file is comes before its size: a 2 MiB map file (.axm) is
    // named as one, not as too large. So the cap is applied here, not by the
    // reader (which refuses a large regular file before reading it).
    const ReadLimit limit{AXC_FILE_MAX_SIZE, "a camera file (.axc)"};
    std::string bytes;
    {
        FileReader in(path, {UINT64_MAX - 1, limit.what});
        char buf[4096];
        auto take = [&](size_t upto) {
            while (bytes.size() < upto)
                if (const size_t n = in.read(buf, std::min(sizeof buf, upto - bytes.size())))
                    bytes.append(buf, n);
                else
                    return;
        };
        const size_t magic = 8;  // docs/parameter-file.md
        take(magic);
        // an empty file, or one ending inside the magic, is the runtime's "file truncated"
        if (bytes.compare(0, magic, std::string("\x89" "AXC\r\n\x1a\n", bytes.size())) != 0) {
            take(512);
            refuse_other_kind(path, bytes);
        }
        take(size_t(limit.bytes) + 1);
        if (bytes.size() > limit.bytes) throw_too_large(path, limit);
    }
    axc_params p;
    const int err = axc_params_decode(&p, bytes.data(), bytes.size());
    if (err == AXC_E_OVERSIZED)
        throw std::runtime_error(path + ": its header declares more than the " + size_text(AXC_FILE_MAX_SIZE) +
                                 " a camera file (.axc) may be");
    check_axc(err, path);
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
    // over no sample the statistics are unknown: null, never 0
    auto value = [&](double x) { return s.count ? json(x) : json(nullptr); };
    return {{"mean", value(s.mean)}, {"max", value(s.max)}, {"p90", value(s.p90)}, {"count", s.count},
            {"failed", s.failed}};
}

}  // namespace axcam::cli
