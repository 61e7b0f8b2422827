// undistort.cpp — see undistort.hpp.
#include "vision/undistort.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "core/errors.hpp"
#include "io/image_io.hpp"

namespace axcam {

namespace fs = std::filesystem;

double default_fov_deg(int view_kind)
{
    switch (view_kind) {
    case AXC_VIEW_PERSPECTIVE: return 120;
    case AXC_VIEW_EQUIRECT: return 200;
    case AXC_VIEW_CYLINDRICAL: return 200;
    default: return 190;  // AXC_VIEW_FISHEYE
    }
}

namespace {

// Row-major product a * b of 3x3 matrices.
void multiply(const double a[9], const double b[9], double out[9])
{
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) out[3 * i + k] = a[3 * i] * b[k] + a[3 * i + 1] * b[3 + k] + a[3 * i + 2] * b[6 + k];
}

}  // namespace

axc_view make_view(const UndistortOptions& o, const axc_model& camera)
{
    const uint32_t w = o.width ? o.width : camera.image_width, h = o.height ? o.height : camera.image_height;
    const double fov = o.fov_deg > 0 ? o.fov_deg : default_fov_deg(o.view_kind);
    axc_view v;
    int err = axc_view_init(&v, o.view_kind, w, h, float(fov));
    if (err) throw std::invalid_argument(std::string("view: ") + axc_strerror(err) + " (check --fov and --size)");

    // view -> camera: yaw about the camera's y axis (positive: to the right),
    // then pitch about x (positive: up), then roll about the view axis.
    const double d2r = M_PI / 180, y = o.yaw_deg * d2r, p = -o.pitch_deg * d2r, r = o.roll_deg * d2r;
    const double Ry[9] = {std::cos(y), 0, std::sin(y), 0, 1, 0, -std::sin(y), 0, std::cos(y)};
    const double Rx[9] = {1, 0, 0, 0, std::cos(p), -std::sin(p), 0, std::sin(p), std::cos(p)};
    const double Rz[9] = {std::cos(r), -std::sin(r), 0, std::sin(r), std::cos(r), 0, 0, 0, 1};
    double t[9], R[9];
    multiply(Ry, Rx, t);
    multiply(t, Rz, R);
    for (int i = 0; i < 9; ++i) v.rotation[i] = float(R[i]);
    v.depth_kind = o.depth_kind;
    v.depth = float(o.depth_m);
    err = axc_view_check(&v);
    if (err) throw std::invalid_argument(std::string("view: ") + axc_strerror(err) + " (check --depth)");
    return v;
}

void build_map(const axc_model& camera, const axc_view& view, int map_kind, int grid_log2, axc_map& map,
               std::vector<uint32_t>& storage)
{
    const uint32_t g = map_kind == AXC_MAP_MESH ? uint32_t(grid_log2) : 0;
    const size_t bytes = axc_map_size(map_kind, view.width, view.height, g);
    if (!bytes) throw std::invalid_argument("map: unsupported size or grid");
    storage.assign((bytes + 3) / 4, 0);  // uint32_t: the 4-byte alignment the runtime asks for
    check_axc(axc_map_build(&map, &camera, &view, map_kind, g, storage.data(), bytes, 0, view.height), "map");
}

std::vector<std::string> undistort_images(const axc_map& map, const std::vector<std::string>& images,
                                          const std::string& out_dir, int border, OutputSet& outputs)
{
    std::vector<std::string> written;
    const uint8_t border_value[3] = {0, 0, 0};
    size_t done = 0;
    for (const std::string& path : images) {
        ++done;
        try {
            Image in = read_image(path);
            if (in.width != map.source_width || in.height != map.source_height)
                throw std::runtime_error(path + ": image is " + std::to_string(in.width) + "x" +
                                         std::to_string(in.height) + ", the camera's is " +
                                         std::to_string(map.source_width) + "x" + std::to_string(map.source_height));
            Image out;
            out.format = in.format;
            out.width = map.width;
            out.height = map.height;
            out.pixels.resize(axc_image_size(out.format, out.width, out.height));
            axc_image src, dst;
            int err = axc_image_init(&src, in.format, in.width, in.height, in.pixels.data());
            if (!err) err = axc_image_init(&dst, out.format, out.width, out.height, out.pixels.data());
            if (!err) err = axc_remap(&map, &src, &dst, border, border_value, 0, map.height);
            check_axc(err, path + ": remap");
            const std::string target = (fs::path(out_dir) / fs::path(path).stem()).string() + ".png";
            write_png(outputs, target, out);
            written.push_back(target);
            std::fprintf(stderr, "undistort: %zu/%zu -> %s\n", done, images.size(), target.c_str());
        } catch (const std::exception& e) {
            std::fprintf(stderr, "axcam undistort: skipped: %s\n", e.what());
        }
    }
    if (!images.empty() && written.empty()) throw std::runtime_error("no image could be undistorted");
    return written;
}

}  // namespace axcam
