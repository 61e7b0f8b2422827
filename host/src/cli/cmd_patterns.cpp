// cmd_patterns.cpp — axcam patterns and axcam decode: Gray-code stripe
// patterns for a flat screen, and dense screen–image correspondences decoded
// from the camera's pictures of them (docs/dense-correspondences.md).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/image_io.hpp"
#include "io/json_io.hpp"
#include "vision/gray_code.hpp"

#include "cli/cli.hpp"

namespace axcam::cli {

namespace fs = std::filesystem;

const char* const patterns_help =
    "usage: axcam patterns --screen WxH [--min-period P] -o DIR\n"
    "  Writes the Gray-code stripe sequence for a W x H pixel screen as 8-bit PNGs\n"
    "  DIR/pattern_NNN.png (white, black, then x bits coarse to fine, then y bits,\n"
    "  each pattern followed by its inverse) and DIR/patterns.json describing it.\n"
    "  --min-period P  width in screen pixels of the narrowest stripes, a power of\n"
    "                  two (2: full resolution; larger when the camera cannot resolve\n"
    "                  them — the decoder refines positions below the stripe width)\n";

const char* const decode_help =
    "usage: axcam decode CAPTURES... --patterns DIR[/patterns.json] --screen-size WMxHM\n"
    "                    [--step S] [--name VIEW] [--append] -o dense.json\n"
    "  Decodes the camera's pictures of one displayed sequence (in the order of\n"
    "  patterns.json) into dense screen-plane <-> pixel correspondences, written as\n"
    "  observations.json (one view; `axcam calibrate` reads it) with \"dense\": true.\n"
    "  --screen-size   the active area in metres, e.g. 0.52x0.325 (X right, Y down,\n"
    "                  origin at the top-left screen pixel's centre)\n"
    "  --step S        every S-th valid pixel in x and y (8)\n"
    "  --name VIEW     the view's name (default: the folder of the first capture)\n"
    "  --append        add the view to an existing dense.json (same camera and screen)\n"
    "  --min-contrast L  white - black needed, grey levels (20)\n"
    "  --margin F      |pattern - inverse| needed, as a fraction of the contrast (0.15)\n";

namespace {

void parse_size(const std::string& s, const char* opt, double& w, double& h)
{
    char tail = 0;
    if (std::sscanf(s.c_str(), "%lfx%lf%c", &w, &h, &tail) != 2 || !(w > 0) || !(h > 0) || !std::isfinite(w) ||
        !std::isfinite(h))
        throw std::invalid_argument(std::string("--") + opt + " expects WxH in metres, each side a finite number > 0, got '" + s + "'");
}

std::string screen_json(const PatternSequence& seq, double wm, double hm)
{
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "{\"width_px\": %u, \"height_px\": %u, \"width_m\": %.10g, \"height_m\": %.10g}", seq.width_px,
                  seq.height_px, wm, hm);
    return buf;
}

}  // namespace

// observations.json plus the dense fields, spliced in after the opening brace
// so that write_observations' layout is kept.
void write_dense(OutputSet& outputs, const std::string& path, const Observations& obs, const std::string& screen)
{
    std::string text = observations_text(obs);
    text.insert(text.find('{') + 1, "\n  \"dense\": true,\n  \"screen\": " + screen + ",");
    outputs.add(path, text);
}

int cmd_patterns(const Args& a)
{
    if (!a.has("screen") || !a.has("output")) throw std::invalid_argument("patterns: --screen WxH and -o DIR expected");
    unsigned w = 0, h = 0;
    size_option(a, "screen", 65536, &w, &h);  // make_pattern_sequence's limit
    const double period = a.number("min-period", 2);
    if (period != std::floor(period) || period < 2 || period > 4096)
        throw std::invalid_argument("--min-period expects a power of two, 2..4096");
    const PatternSequence seq = make_pattern_sequence(w, h, uint32_t(period));
    const std::string dir = a.get("output");
    OutputSet outputs;  // every file lands at the end, or none
    for (size_t k = 0; k < seq.frames.size(); ++k)
        write_png(outputs, (fs::path(dir) / seq.frames[k].file).string(), pattern_image(seq, k));
    outputs.add((fs::path(dir) / "patterns.json").string(), pattern_sequence_json(seq));
    outputs.commit();
    std::printf("patterns: %zu frames for %ux%u px (%d + %d bits, narrowest stripes %u px) -> %s\n",
                seq.frames.size(), w, h, seq.bits[0], seq.bits[1], 2 * seq.cell_px, dir.c_str());
    return 0;
}

int cmd_decode(const Args& a)
{
    if (a.positional.empty() || !a.has("patterns") || !a.has("screen-size") || !a.has("output"))
        throw std::invalid_argument("decode: CAPTURES..., --patterns, --screen-size and -o expected");
    double wm = 0, hm = 0;
    parse_size(a.get("screen-size"), "screen-size", wm, hm);
    const double step = a.number("step", 8);
    if (step != std::floor(step) || step < 1 || step > 1024) throw std::invalid_argument("--step expects 1..1024");
    DecodeOptions o;
    o.min_contrast = a.number("min-contrast", o.min_contrast);
    o.bit_margin = a.number("margin", o.bit_margin);
    o.step = int(step);

    std::string pj = a.get("patterns");
    if (fs::is_directory(pj)) pj = (fs::path(pj) / "patterns.json").string();
    const PatternSequence seq = parse_pattern_sequence(read_text_file(pj), pj);
    // wrong input is an error of the data (exit 1), not of the usage
    if (a.positional.size() != seq.frames.size())
        throw std::runtime_error(std::to_string(a.positional.size()) + " captures, but " + pj + " has " +
                                 std::to_string(seq.frames.size()) + " patterns");
    std::vector<Image> captures;
    for (const std::string& p : a.positional) {
        captures.push_back(read_image(p));
        const Image& c = captures.back();
        if (c.width != captures[0].width || c.height != captures[0].height)
            throw std::runtime_error(p + " is " + std::to_string(c.width) + "x" + std::to_string(c.height) + ", " +
                                     a.positional[0] + " is " + std::to_string(captures[0].width) + "x" +
                                     std::to_string(captures[0].height));
    }
    const DecodedScreen d = decode_patterns(seq, captures, o);
    if (d.refined_pixels == 0)
        throw std::runtime_error("no pixel decoded (" + std::to_string(d.valid_pixels) +
                                 " with a valid code): is the screen in view, bright and in focus?");

    std::string name = a.get("name");
    if (name.empty()) name = fs::absolute(a.positional[0]).parent_path().filename().string();
    const std::string out = a.get("output");
    Observations obs;
    const std::string screen = screen_json(seq, wm, hm);
    if (a.has("append") && fs::exists(out)) {
        obs = read_observations(out);
        const json old = json::parse(read_text_file(out));
        if (obs.image_width != int(d.width) || obs.image_height != int(d.height))
            throw std::runtime_error(out + " is for " + std::to_string(obs.image_width) + "x" +
                                     std::to_string(obs.image_height) + " images");
        if (!old.contains("screen") || old["screen"] != json::parse(screen))
            throw std::runtime_error(out + ": another screen (or not a dense.json)");
    }
    obs.image_width = int(d.width);
    obs.image_height = int(d.height);
    if (name.empty()) name = "view_" + std::to_string(obs.views.size());
    for (const View& v : obs.views)
        if (v.name == name) throw std::runtime_error(out + " already has a view '" + name + "' (use --name)");
    obs.views.push_back(dense_view(d, seq, wm, hm, name, o.step));
    OutputSet outputs;
    write_dense(outputs, out, obs, screen);
    outputs.commit();
    std::printf("decode: %s: %zu valid pixels, %zu correspondences (step %d) -> %s (%zu views)\n", name.c_str(),
                d.valid_pixels, obs.views.back().corners.size(), o.step, out.c_str(), obs.views.size());
    return 0;
}

const Command patterns_command = {"patterns", patterns_help, cmd_patterns, {}, {"min-period", "output", "screen"}};
const Command decode_command = {"decode", decode_help, cmd_decode, {"append"},
                                {"margin", "min-contrast", "name", "output", "patterns", "screen-size", "step"}};

}  // namespace axcam::cli
