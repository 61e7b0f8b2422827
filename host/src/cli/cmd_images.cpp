// cmd_images.cpp — pictures: axcam undistort (views through a virtual camera, map files) and axcam render.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "axcam_map.h"
#include "core/errors.hpp"
#include "io/json_io.hpp"
#include "sim/render.hpp"
#include "sim/truth_lens.hpp"
#include "vision/undistort.hpp"

#include "cli/cli.hpp"

namespace axcam::cli {

const char* const undistort_help =
    "usage: axcam undistort CAM.axc [--view perspective|equirect|cylindrical|fisheye] [--fov DEG]\n"
    "         [--size WxH] [--yaw DEG] [--pitch DEG] [--roll DEG] [--depth D [--depth-shape plane|sphere]]\n"
    "         [--map full|mesh] [--grid G] [--border constant|replicate] [--export-map FILE]\n"
    "         [IMAGES...] [-o DIR]\n"
    "  Views the camera's images through a virtual camera and writes DIR/<name>.png\n"
    "  (two images of one name, as d1/room.png d2/room.png, are refused).\n"
    "  --view   perspective (default; --fov 120), equirect (200), cylindrical (200),\n"
    "           fisheye (equidistant, 190); --fov is the horizontal field of view\n"
    "  --size   output size (default: the camera's)   --yaw/--pitch/--roll: view direction\n"
    "  --depth  scene at D metres (a plane facing the view, or --depth-shape sphere); default:\n"
    "           at infinity. Matters for non-central cameras only.\n"
    "  --map    full: 6 bytes per output pixel, 1/32 px (default); mesh: nodes every 2^G px (G = 4)\n"
    "  --export-map FILE  also write the map file (docs/map-file.md) for devices\n";

// Each image is written to DIR/<its name without extension>.png: two images
// of one name (d1/room.png, d2/room.jpg) would be one file. Refused before
// anything is read or written rather than renamed (which output came from
// which input would then depend on the order of the arguments).
static void check_distinct_outputs(const std::vector<std::string>& images, const std::string& dir)
{
    std::map<std::string, std::string> by_name;
    for (const std::string& path : images) {
        const std::string name = std::filesystem::path(path).stem().string();
        const auto [first, fresh] = by_name.emplace(name, path);
        if (!fresh)
            throw std::invalid_argument(first->second + " and " + path + " would both be written to " +
                                        (std::filesystem::path(dir) / (name + ".png")).string() +
                                        ": give images of distinct names, or undistort them into separate -o folders");
    }
}

// What axc_map_write_file writes: the map file's bytes.
static std::string map_file_bytes(const axc_map& m, const std::string& path)
{
    std::string bytes(axc_map_encoded_size(&m), '\0');
    check_axc(bytes.empty() ? AXC_E_BAD_MAP : axc_map_encode(&m, bytes.data(), bytes.size(), nullptr), path);
    return bytes;
}

int cmd_undistort(const Args& a)
{
    if (a.positional.empty()) throw std::invalid_argument("undistort: CAM.axc is required");
    const axc_params p = read_camera(a.positional[0]);
    axc_model camera;
    axc_model_init(&camera, &p);  // read_camera checked it
    UndistortOptions o;
    const std::string view = a.get("view", "perspective");
    if (view == "perspective") o.view_kind = AXC_VIEW_PERSPECTIVE;
    else if (view == "equirect") o.view_kind = AXC_VIEW_EQUIRECT;
    else if (view == "cylindrical") o.view_kind = AXC_VIEW_CYLINDRICAL;
    else if (view == "fisheye") o.view_kind = AXC_VIEW_FISHEYE;
    else throw std::invalid_argument("--view: unknown view '" + view + "'");
    o.fov_deg = a.number("fov", 0);
    if (a.has("fov") && !(o.fov_deg > 0)) throw std::invalid_argument("--fov must be > 0");
    if (a.has("size")) size_option(a, "size", AXC_MAX_IMAGE_SIZE, &o.width, &o.height);
    o.yaw_deg = a.number("yaw", 0);
    o.pitch_deg = a.number("pitch", 0);
    o.roll_deg = a.number("roll", 0);
    if (a.has("depth")) {
        o.depth_m = a.number("depth", 0);
        if (!(o.depth_m > 0)) throw std::invalid_argument("--depth must be > 0 metres");
        const std::string shape = a.get("depth-shape", "plane");
        if (shape == "plane") o.depth_kind = AXC_DEPTH_PLANE;
        else if (shape == "sphere") o.depth_kind = AXC_DEPTH_SPHERE;
        else throw std::invalid_argument("--depth-shape: plane or sphere");
    }
    const std::string map = a.get("map", "full");
    if (map == "full") o.map_kind = AXC_MAP_FULL;
    else if (map == "mesh") o.map_kind = AXC_MAP_MESH;
    else throw std::invalid_argument("--map: full or mesh");
    o.grid_log2 = integer(a, "grid", 4, 1, AXC_MAX_GRID_LOG2);
    const std::string border = a.get("border", "constant");
    if (border == "constant") o.border = AXC_BORDER_CONSTANT;
    else if (border == "replicate") o.border = AXC_BORDER_REPLICATE;
    else throw std::invalid_argument("--border: constant or replicate");

    const std::vector<std::string> images(a.positional.begin() + 1, a.positional.end());
    if (images.empty() && !a.has("export-map"))
        throw std::invalid_argument("undistort: give images (and -o DIR) or --export-map FILE");
    if (!images.empty() && !a.has("output")) throw std::invalid_argument("undistort: -o DIR is required");
    check_distinct_outputs(images, a.get("output"));
    refuse_same_outputs(a, {"export-map", "output"});

    const axc_view v = make_view(o, camera);
    // 2^28 pixels (16384x16384): its full map is 1.5 GiB, an RGB image 768 MiB;
    // beyond that the allocation, not the message, would say no.
    const uint64_t pixels = uint64_t(v.width) * v.height;
    if (pixels > (uint64_t(1) << 28))
        throw std::invalid_argument("--size " + std::to_string(v.width) + "x" + std::to_string(v.height) + " is " +
                                    std::to_string(pixels) + " pixels: at most 268435456 (16384x16384) a view");
    axc_map m;
    std::vector<uint32_t> storage;
    build_map(camera, v, o.map_kind, o.grid_log2, m, storage);
    OutputSet outputs;  // the map and the images land together at the end, or none
    if (a.has("export-map")) outputs.add(a.get("export-map"), map_file_bytes(m, a.get("export-map")));
    std::vector<std::string> written;
    if (!images.empty()) {
        written = undistort_images(m, images, a.get("output"), o.border, outputs);
        if (written.size() != images.size())
            throw std::runtime_error(std::to_string(images.size() - written.size()) + " of " +
                                     std::to_string(images.size()) +
                                     " images not undistorted (see above): nothing written");
    }
    outputs.commit();
    if (a.has("export-map"))
        std::printf("undistort: map %ux%u (%s) -> %s\n", m.width, m.height, map.c_str(), a.get("export-map").c_str());
    if (!images.empty())
        std::printf("undistort: %zu of %zu images -> %s\n", written.size(), images.size(), a.get("output").c_str());
    return 0;
}

const char* const render_help =
    "usage: axcam render (CAM.axc | --truth DIR) [--square M] [--supersampling N] -o IMAGE.png\n"
    "  Renders a synthetic room (checkerboard walls, floor and ceiling, squares of\n"
    "  M metres, 0.25) through a camera: a model, or the ground-truth lens of an\n"
    "  `axcam synth` session (DIR/truth.json); N x N samples per pixel (3).\n"
    "  A test picture for undistort: the room's edges are straight lines.\n";

int cmd_render(const Args& a)
{
    if (a.positional.size() != (a.has("truth") ? 0u : 1u))
        throw std::invalid_argument("render: give one CAM.axc or --truth DIR");
    if (!a.has("output")) throw std::invalid_argument("render: -o IMAGE.png is required");
    RoomOptions o;
    o.square_m = a.number("square", o.square_m);
    o.supersampling = integer(a, "supersampling", o.supersampling, 1, 16);
    Image img;
    if (a.has("truth")) {
        const Truth truth = read_truth(a.get("truth"));
        const TruthModel lens(truth.lens);
        img = render_room(
            [&lens](const double px[2], double origin[3], double dir[3]) { return lens.unproject(px, origin, dir); },
            uint32_t(truth.lens.image_width), uint32_t(truth.lens.image_height), o);
    } else {
        const axc_params p = read_camera(a.positional[0]);
        axc_model camera;
        axc_model_init(&camera, &p);
        img = render_room(camera, o);
    }
    write_png(a.get("output"), img);
    std::printf("render: %ux%u -> %s\n", img.width, img.height, a.get("output").c_str());
    return 0;
}

const Command undistort_command = {"undistort", undistort_help, cmd_undistort, {},
                                   {"border", "depth", "depth-shape", "export-map", "fov", "grid", "map", "output",
                                    "pitch", "roll", "size", "view", "yaw"}};
const Command render_command = {"render", render_help, cmd_render, {}, {"output", "square", "supersampling", "truth"}};

}  // namespace axcam::cli
