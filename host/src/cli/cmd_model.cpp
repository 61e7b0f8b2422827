// cmd_model.cpp — the runtime's model from the command line: axcam project, unproject, info and convert.
#include <algorithm>
#include <cerrno>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <fstream>
#include <iostream>
#include <sstream>


#include "cli/cli.hpp"
#include "io/file_reader.hpp"
#include "core/errors.hpp"

namespace axcam::cli {

const char* const project_help =
    "usage: axcam project CAM.axc [--rig] < points\n"
    "  Reads lines 'X Y Z' (camera frame: x right, y down, z forward, metres) and\n"
    "  prints 'u v', or 'nan nan REASON' for points the model cannot project.\n"
    "  --rig  the points are in the rig frame (the camera's pose in its rig, from\n"
    "         the file's RIG_POSE record; docs/rig.md)\n";

const char* const unproject_help =
    "usage: axcam unproject CAM.axc [--rig] < pixels\n"
    "  Reads lines 'u v' and prints the ray 'ox oy oz dx dy dz' (origin in metres,\n"
    "  unit direction), or six nan and the reason.\n"
    "  --rig  the ray in the rig frame (the camera's pose in its rig, from the\n"
    "         file's RIG_POSE record; docs/rig.md)\n";

static axc_model model_of(const std::string& path)
{
    const axc_params p = read_camera(path);
    axc_model m;
    axc_model_init(&m, &p);
    return m;
}

// One input line's `want` numbers, each finite and within float range (the
// runtime's type): empty, or why not.
static Rejection read_numbers(const std::string& line, int want, double* v)
{
    std::istringstream in(line);
    int got = 0;
    for (std::string word; in >> word; ++got) {
        if (got == want) return "expected " + std::to_string(want) + " numbers, got more";
        const Rejection why = number_rejection(word, &v[got]);
        if (rejected(why)) return why;
        if (std::fabs(v[got]) > FLT_MAX) return word + " is out of the float range (magnitude at most 3.4e38)";
    }
    return got == want ? Rejection{} : "expected " + std::to_string(want) + " numbers";
}

int cmd_project(const Args& a, bool inverse)
{
    if (a.positional.size() != 1) throw std::invalid_argument("one CAM.axc expected");
    const axc_model m = model_of(a.positional[0]);
    const bool rig = a.has("rig");
    if (rig && !m.has_pose)
        throw std::runtime_error(a.positional[0] + ": no rig pose in the file (a camera calibrated alone); "
                                 "axcam calibrate --rig writes cameras with their poses");
    std::string line;
    long n = 0;
    while (std::getline(std::cin, line)) {
        ++n;
        double v[3];
        const Rejection why = read_numbers(line, inverse ? 2 : 3, v);
        if (rejected(why)) {
            std::fprintf(stderr, "line %ld: %s\n", n, why.c_str());
            std::printf(inverse ? "nan nan nan nan nan nan bad-input\n" : "nan nan bad-input\n");
            continue;
        }
        if (inverse) {
            const float uv[2] = {float(v[0]), float(v[1])};
            float o[3], d[3];
            const int err = rig ? axc_unproject_rig(&m, uv, o, d) : axc_unproject(&m, uv, o, d);
            if (err) std::printf("nan nan nan nan nan nan %s\n", axc_strerror(err));
            else std::printf("%.9g %.9g %.9g %.9g %.9g %.9g\n", o[0], o[1], o[2], d[0], d[1], d[2]);
        } else {
            const float P[3] = {float(v[0]), float(v[1]), float(v[2])};
            float uv[2];
            const int err = rig ? axc_project_rig(&m, P, uv, nullptr) : axc_project(&m, P, uv, nullptr);
            if (err) std::printf("nan nan %s\n", axc_strerror(err));
            else std::printf("%.6f %.6f\n", uv[0], uv[1]);
        }
    }
    return 0;
}

const char* const info_help = "usage: axcam info CAM.axc [--json]\n  Prints the model in the file.\n";

static json radial_json(const axc_radial_params& r)
{
    if (r.kind == AXC_RADIAL_ZERO) return {{"kind", "zero"}};
    if (r.kind == AXC_RADIAL_TABLE)
        return {{"kind", "table"}, {"table_rho_max", r.table_rho_max},
                {"samples", std::vector<double>(r.value, r.value + r.count)}};
    json c = json::object();
    for (int k = 0; k <= AXC_POLY_MAX_DEGREE; ++k)
        if ((r.power_mask >> k) & 1u) c[std::to_string(k)] = r.value[k];
    return {{"kind", "polynomial"}, {"coefficients_of_t_power", c}};
}

int cmd_info(const Args& a)
{
    if (a.positional.size() != 1) throw std::invalid_argument("info: one CAM.axc expected");
    const axc_params p = read_camera(a.positional[0]);
    axc_model m;
    axc_model_init(&m, &p);
    float s, c;
    axc_field_of_view(&m, &s, &c);
    const char* sensor = p.sensor_kind == AXC_SENSOR_IDENTITY ? "identity"
                         : p.sensor_kind == AXC_SENSOR_AFFINE ? "affine" : "homography";
    const json j = {{"image_width", p.image_width}, {"image_height", p.image_height},
                    {"sensor", {{"kind", sensor}, {"centre", p.centre}, {"stretch", p.stretch},
                                {"projective", p.projective}}},
                    {"rho_ref", p.rho_ref}, {"rho_max", p.rho_max}, {"rho_valid", m.rho_valid},
                    {"field_of_view_deg", 2 * std::atan2(s, c) * 180 / M_PI},
                    {"central", bool(m.central)},
                    {"distortion", radial_json(p.distortion)},
                    {"viewpoint_shift", radial_json(p.viewpoint_shift)}};
    json out = j;
    if (p.has_pose)
        out["rig_pose"] = {{"rig_index", p.rig_index},
                           {"R", std::vector<double>(p.pose.rotation, p.pose.rotation + 9)},
                           {"t", std::vector<double>(p.pose.translation, p.pose.translation + 3)}};
    if (a.has("json")) {
        std::printf("%s\n", out.dump(2).c_str());
        return 0;
    }
    std::printf("image %ux%u, sensor %s, centre (%.4f, %.4f) px\n", p.image_width, p.image_height, sensor,
                p.centre[0], p.centre[1]);
    std::printf("stretch [%.6g %.6g; %.6g %.6g], projective (%.6g, %.6g)\n", p.stretch[0], p.stretch[1],
                p.stretch[2], p.stretch[3], p.projective[0], p.projective[1]);
    std::printf("valid radius %.2f px (rho_max %.2f), field of view %.2f deg, %s\n", m.rho_valid, p.rho_max,
                2 * std::atan2(s, c) * 180 / M_PI, m.central ? "central" : "non-central");
    std::printf("distortion f:      %s\n", radial_json(p.distortion).dump().c_str());
    std::printf("viewpoint shift g: %s\n", radial_json(p.viewpoint_shift).dump().c_str());
    if (p.has_pose) {
        const double* R = p.pose.rotation;
        const double angle = std::acos(std::clamp((R[0] + R[4] + R[8] - 1) / 2, -1.0, 1.0)) * 180 / M_PI;
        std::printf("rig pose (camera %u -> rig): rotation %.4f deg, translation (%.6f, %.6f, %.6f) m\n",
                    p.rig_index, angle, p.pose.translation[0], p.pose.translation[1], p.pose.translation[2]);
    } else {
        std::printf("rig pose: none (a camera alone)\n");
    }
    return 0;
}

const char* const convert_help =
    "usage: axcam convert --from ocamcalib calib_results.txt -o CAM.axc\n"
    "  Imports an OCamCalib calibration exactly (see docs/model.md).\n";

// OCamCalib's calib_results.txt: '#' comment lines, then numbers, the first
// the length of the polynomial ss.
static bool starts_with_number(const std::string& text)
{
    size_t at = 0;
    for (;;) {
        at = text.find_first_not_of(" \t\r\n", at);
        if (at == std::string::npos || text[at] != '#') break;
        at = text.find('\n', at);
    }
    return at != std::string::npos && std::strchr("+-.0123456789", text[at]) != nullptr && text[at] != '\0';
}

int cmd_convert(const Args& a)
{
    if (a.get("from") != "ocamcalib") throw std::invalid_argument("convert: --from ocamcalib is supported");
    if (a.positional.size() != 1 || !a.has("output"))
        throw std::invalid_argument("convert: calib_results.txt and -o CAM.axc expected");
    const std::string& path = a.positional[0];
    // 1 MiB: calib_results.txt is a few hundred bytes; /dev/zero stops there.
    const std::string text = read_file(path, {1 << 20, "an OCamCalib calib_results.txt"});
    const std::string kind = file_kind_of(text);
    if (kind != "text") throw std::runtime_error(path + ": not an OCamCalib calib_results.txt: it is " + kind);
    if (!starts_with_number(text))
        throw std::runtime_error(path + ": not an OCamCalib calib_results.txt: it does not begin (after its # "
                                        "comments) with the polynomial's length and coefficients");
    axc_params p;
    const int err = axc_params_from_ocamcalib(&p, text.data(), text.size());
    if (err)
        throw std::runtime_error(path + ": not a usable OCamCalib calibration (read as: ss length and coefficients, "
                                        "invpol length and coefficients, centre row col, affine c d e, image height "
                                        "width): " + axc_strerror(err));
    write_camera(p, a.get("output"));
    std::printf("convert: %s -> %s\n", a.positional[0].c_str(), a.get("output").c_str());
    return 0;
}

const Command project_command = {"project", project_help, [](const Args& a) { return cmd_project(a, false); }, {"rig"}, {}};
const Command unproject_command = {"unproject", unproject_help, [](const Args& a) { return cmd_project(a, true); }, {"rig"}, {}};
const Command info_command = {"info", info_help, cmd_info, {"json"}, {}};
const Command convert_command = {"convert", convert_help, cmd_convert, {}, {"from", "output"}};

}  // namespace axcam::cli
