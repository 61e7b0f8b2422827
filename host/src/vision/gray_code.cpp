// gray_code.cpp — see gray_code.hpp and docs/dense-correspondences.md.
#include "vision/gray_code.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "axcam_map.h"
#include "io/json_reader.hpp"

namespace axcam {

namespace {

using ojson = nlohmann::ordered_json;

uint32_t cells_along(const PatternSequence& seq, int axis)
{
    const uint32_t n = axis == 0 ? seq.width_px : seq.height_px;
    return (n + seq.cell_px - 1) / seq.cell_px;
}

int bits_for(uint32_t cells)
{
    int b = 1;
    while ((uint64_t(1) << b) < cells) ++b;
    return b;
}

// The grey level of a capture pixel (RGB: the mean of the channels).
std::vector<uint8_t> to_grey(const Image& im)
{
    if (im.format == AXC_PIXEL_GREY) return im.pixels;
    std::vector<uint8_t> g(size_t(im.width) * im.height);
    for (size_t i = 0; i < g.size(); ++i)
        g[i] = uint8_t((im.pixels[3 * i] + im.pixels[3 * i + 1] + im.pixels[3 * i + 2] + 1) / 3);
    return g;
}

// A zero crossing of (pattern - inverse) between two neighbouring camera
// pixels: a point of the image where the screen coordinate is exactly `value`.
struct Sample {
    float u, v, value;
};

// Boundary samples of one axis in square buckets, for window queries.
struct SampleGrid {
    static constexpr int kBucket = 16;
    int bw = 0, bh = 0;
    std::vector<std::vector<Sample>> buckets;
    SampleGrid(uint32_t w, uint32_t h) : bw(int(w + kBucket - 1) / kBucket), bh(int(h + kBucket - 1) / kBucket)
    {
        buckets.resize(size_t(bw) * bh);
    }
    void add(const Sample& s)
    {
        const int bx = std::clamp(int(s.u) / kBucket, 0, bw - 1), by = std::clamp(int(s.v) / kBucket, 0, bh - 1);
        buckets[size_t(by) * bw + bx].push_back(s);
    }
    void gather(double u, double v, double r, std::vector<Sample>& out) const
    {
        out.clear();
        const int x0 = std::max(0, int(std::floor((u - r) / kBucket))), x1 = std::min(bw - 1, int((u + r) / kBucket));
        const int y0 = std::max(0, int(std::floor((v - r) / kBucket))), y1 = std::min(bh - 1, int((v + r) / kBucket));
        for (int by = y0; by <= y1; ++by)
            for (int bx = x0; bx <= x1; ++bx)
                for (const Sample& s : buckets[size_t(by) * bw + bx])
                    if (std::fabs(s.u - u) <= r && std::fabs(s.v - v) <= r) out.push_back(s);
    }
};

// The screen coordinate at (u, v) from the boundary samples around it: the
// smallest window (radius 4, 8, ... px) whose samples bracket the pixel's
// cell, then a least-squares quadratic (affine with few boundaries) in the
// image coordinates. NaN if no window works.
double fit_coordinate(const SampleGrid& grid, double u, double v, double lo, double hi, double cell,
                      int max_radius, std::vector<Sample>& buf)
{
    for (double r = 4;; r = std::min(2 * r, double(max_radius))) {
        grid.gather(u, v, r, buf);
        double vmin = INFINITY, vmax = -INFINITY;
        for (const Sample& s : buf) {
            vmin = std::min(vmin, double(s.value));
            vmax = std::max(vmax, double(s.value));
        }
        if (vmin <= lo + 1e-3 && vmax >= hi - 1e-3) {
            std::vector<float> values;
            for (const Sample& s : buf) values.push_back(s.value);
            std::sort(values.begin(), values.end());
            const size_t distinct = size_t(std::unique(values.begin(), values.end()) - values.begin());
            const int terms = distinct >= 3 && buf.size() >= 20 ? 6 : 3;
            if (int(buf.size()) >= 2 * terms) {
                cv::Mat A(int(buf.size()), terms, CV_64F), b(int(buf.size()), 1, CV_64F), x;
                for (size_t i = 0; i < buf.size(); ++i) {
                    const double du = (buf[i].u - u) / r, dv = (buf[i].v - v) / r;
                    double* row = A.ptr<double>(int(i));
                    row[0] = 1;
                    row[1] = du;
                    row[2] = dv;
                    if (terms == 6) {
                        row[3] = du * du;
                        row[4] = du * dv;
                        row[5] = dv * dv;
                    }
                    b.at<double>(int(i)) = buf[i].value;
                }
                if (cv::solve(A, b, x, cv::DECOMP_QR)) {
                    const double value = x.at<double>(0);
                    // beyond the neighbouring cells: a bad fit, not a position
                    if (value >= lo - cell && value <= hi + cell) return value;
                }
                return NAN;
            }
        }
        if (r >= max_radius) return NAN;
    }
}

// The captures as the decoder reads them: grey levels, and which frame is
// white, black, and each bit's pattern and inverse.
struct Captures {
    std::vector<std::vector<uint8_t>> grey;
    int white = -1, black = -1;
    std::vector<std::pair<int, int>> frame_of[2];  // (pattern, inverse) per axis and bit

    double contrast(size_t i) const { return double(grey[size_t(white)][i]) - double(grey[size_t(black)][i]); }
    // pattern - inverse of one bit at pixel i: its sign is the bit
    double diff(int axis, int bit, size_t i) const
    {
        const auto& p = frame_of[axis][size_t(bit)];
        return double(grey[size_t(p.first)][i]) - double(grey[size_t(p.second)][i]);
    }
};

// The captures in grey with their frames indexed; std::invalid_argument if
// they are not all one usable size or the sequence lacks a frame.
Captures read_captures(const PatternSequence& seq, const std::vector<Image>& captures)
{
    const uint32_t W = captures[0].width, H = captures[0].height;
    if (W < 2 || H < 2) throw std::invalid_argument("decode: captures are too small");
    for (size_t k = 0; k < captures.size(); ++k) {
        const Image& c = captures[k];
        const size_t ch = c.format == AXC_PIXEL_GREY ? 1 : 3;
        if (c.width != W || c.height != H)
            throw std::invalid_argument("decode: capture " + std::to_string(k) + " is " + std::to_string(c.width) +
                                        "x" + std::to_string(c.height) + ", capture 0 is " + std::to_string(W) +
                                        "x" + std::to_string(H));
        if (c.pixels.size() != ch * W * H) throw std::invalid_argument("decode: capture buffer size");
    }
    Captures c;
    for (const Image& im : captures) c.grey.push_back(to_grey(im));
    for (int axis = 0; axis < 2; ++axis) c.frame_of[axis].assign(size_t(seq.bits[axis]), {-1, -1});
    for (size_t k = 0; k < seq.frames.size(); ++k) {
        const PatternFrame& f = seq.frames[k];
        if (f.kind == PatternFrame::White) c.white = int(k);
        else if (f.kind == PatternFrame::Black) c.black = int(k);
        else if (f.bit >= 0 && f.bit < seq.bits[f.axis]) {
            auto& p = c.frame_of[f.axis][size_t(f.bit)];
            (f.inverse ? p.second : p.first) = int(k);
        }
    }
    if (c.white < 0 || c.black < 0) throw std::invalid_argument("decode: the sequence has no white or black frame");
    for (int axis = 0; axis < 2; ++axis)
        for (const auto& p : c.frame_of[axis])
            if (p.first < 0 || p.second < 0) throw std::invalid_argument("decode: a bit lacks its pattern or inverse");
    return c;
}

// Step 1, per pixel of one axis: the code cell (-1: none), every bit decided
// with a margin except at most one — the bit of the cell boundary the pixel
// sits on, which is harmless (flipping it gives the neighbouring cell).
std::vector<int32_t> decode_cells(const PatternSequence& seq, const Captures& c, int axis, size_t n,
                                  const DecodeOptions& o)
{
    std::vector<int32_t> cell(n, -1);
    const uint32_t cells = cells_along(seq, axis);
    for (size_t i = 0; i < n; ++i) {
        const double contrast = c.contrast(i);
        if (contrast < o.min_contrast) continue;
        const double margin = std::max(o.min_margin, o.bit_margin * contrast);
        uint32_t g = 0;
        int undecided = 0, which = 0;
        for (int bit = seq.bits[axis] - 1; bit >= 0; --bit) {
            const double v = c.diff(axis, bit, i);
            if (v > 0) g |= 1u << bit;
            if (std::fabs(v) < margin) {
                ++undecided;
                which = bit;
            }
        }
        const uint32_t k = gray_decode(g);
        if (undecided > 1 || k >= cells) continue;
        if (undecided == 1) {
            const uint32_t k2 = gray_decode(g ^ (1u << which));
            if (k2 >= cells || (k2 + 1 != k && k + 1 != k2)) continue;
        }
        cell[i] = int32_t(k);
    }
    return cell;
}

// Step 2, the cell boundaries of one axis between neighbouring pixels: the
// zero crossing of (pattern - inverse) of the bit that changes there,
// linearly interpolated; pattern and inverse blur alike, so the crossing is
// the edge whatever the blur, contrast and vignetting.
SampleGrid boundary_samples(const PatternSequence& seq, const Captures& c, const std::vector<int32_t>& cell, int axis,
                            uint32_t W, uint32_t H)
{
    SampleGrid grid(W, H);
    auto pair = [&](size_t a, size_t b, double ua, double va, double ub, double vb) {
        const int32_t ca = cell[a], cb = cell[b];
        if (ca < 0 || cb < 0 || (ca - cb != 1 && cb - ca != 1)) return;
        const uint32_t hi = uint32_t(std::max(ca, cb));
        const uint32_t changed = gray_encode(hi) ^ gray_encode(hi - 1);
        int bit = 0;
        while (!((changed >> bit) & 1u)) ++bit;
        const double da = c.diff(axis, bit, a), db = c.diff(axis, bit, b);
        if (!((da > 0 && db < 0) || (da < 0 && db > 0))) return;
        const double t = da / (da - db);
        grid.add({float(ua + t * (ub - ua)), float(va + t * (vb - va)), float(double(hi) * seq.cell_px - 0.5)});
    };
    for (uint32_t v = 0; v < H; ++v)
        for (uint32_t u = 0; u < W; ++u) {
            const size_t i = size_t(v) * W + u;
            if (u + 1 < W) pair(i, i + 1, u, v, u + 1, v);
            if (v + 1 < H) pair(i, i + W, u, v, u, v + 1);
        }
    return grid;
}

// Step 3, the refined coordinate on the step grid: for every pixel with a
// cell in both axes, each axis fitted to the boundary samples around it.
void refine_coordinates(const PatternSequence& seq, const SampleGrid grids[2], const DecodeOptions& o,
                        DecodedScreen& d)
{
    std::vector<Sample> buf;
    const double cell_px = seq.cell_px;
    for (uint32_t v = 0; v < d.height; v += uint32_t(o.step))
        for (uint32_t u = 0; u < d.width; u += uint32_t(o.step)) {
            const size_t i = size_t(v) * d.width + u;
            if (d.cell[0][i] < 0 || d.cell[1][i] < 0) continue;
            double xy[2];
            for (int axis = 0; axis < 2; ++axis) {
                const double lo = d.cell[axis][i] * cell_px - 0.5, hi = lo + cell_px;
                xy[axis] = fit_coordinate(grids[axis], u, v, lo, hi, cell_px, o.max_fit_radius_px, buf);
            }
            if (std::isnan(xy[0]) || std::isnan(xy[1])) continue;
            d.x[i] = float(xy[0]);
            d.y[i] = float(xy[1]);
            ++d.refined_pixels;
        }
}

}  // namespace

uint32_t gray_encode(uint32_t n) { return n ^ (n >> 1); }

uint32_t gray_decode(uint32_t g)
{
    for (uint32_t shift = 1; shift < 32; shift <<= 1) g ^= g >> shift;
    return g;
}

PatternSequence make_pattern_sequence(uint32_t width_px, uint32_t height_px, uint32_t min_stripe_px)
{
    if (width_px < 2 || height_px < 2 || width_px > 65536 || height_px > 65536)
        throw std::invalid_argument("patterns: screen size must be 2..65536 px");
    if (min_stripe_px < 2 || (min_stripe_px & (min_stripe_px - 1)) || min_stripe_px > 4096)
        throw std::invalid_argument("patterns: --min-period must be a power of two, 2..4096");
    PatternSequence s;
    s.width_px = width_px;
    s.height_px = height_px;
    s.cell_px = min_stripe_px / 2;
    PatternFrame white, black;
    white.kind = PatternFrame::White;
    black.kind = PatternFrame::Black;
    s.frames = {white, black};
    for (int axis = 0; axis < 2; ++axis) {
        s.bits[axis] = bits_for(cells_along(s, axis));
        for (int bit = s.bits[axis] - 1; bit >= 0; --bit)
            for (bool inv : {false, true}) {
                PatternFrame f;
                f.kind = PatternFrame::Stripes;
                f.axis = axis;
                f.bit = bit;
                f.inverse = inv;
                f.inverse_of = int(s.frames.size()) + (inv ? -1 : 1);
                s.frames.push_back(f);
            }
    }
    for (size_t k = 0; k < s.frames.size(); ++k) {
        char name[48];
        std::snprintf(name, sizeof name, "pattern_%03zu.png", k);
        s.frames[k].file = name;
    }
    return s;
}

Image pattern_image(const PatternSequence& seq, size_t k)
{
    if (k >= seq.frames.size()) throw std::invalid_argument("patterns: no frame " + std::to_string(k));
    const PatternFrame& f = seq.frames[k];
    Image im;
    im.format = AXC_PIXEL_GREY;
    im.width = seq.width_px;
    im.height = seq.height_px;
    im.pixels.assign(size_t(im.width) * im.height, f.kind == PatternFrame::Black ? 0 : 255);
    if (f.kind != PatternFrame::Stripes) return im;
    auto lit = [&](uint32_t pos) {
        const bool on = (gray_encode(pos / seq.cell_px) >> f.bit) & 1u;
        return uint8_t(on != f.inverse ? 255 : 0);
    };
    for (uint32_t y = 0; y < im.height; ++y)
        for (uint32_t x = 0; x < im.width; ++x) im.pixels[size_t(y) * im.width + x] = lit(f.axis == 0 ? x : y);
    return im;
}

std::string pattern_sequence_json(const PatternSequence& seq)
{
    ojson j;
    j["format"] = "axcam-gray-code";
    j["screen"] = {{"width_px", seq.width_px}, {"height_px", seq.height_px}};
    j["min_stripe_px"] = 2 * seq.cell_px;
    j["cell_px"] = seq.cell_px;
    j["bits"] = {{"x", seq.bits[0]}, {"y", seq.bits[1]}};
    j["frames"] = ojson::array();
    for (const PatternFrame& f : seq.frames) {
        ojson o;
        o["file"] = f.file;
        o["kind"] = f.kind == PatternFrame::White ? "white" : f.kind == PatternFrame::Black ? "black" : "stripes";
        if (f.kind == PatternFrame::Stripes) {
            o["axis"] = f.axis == 0 ? "x" : "y";
            o["bit"] = f.bit;
            o["inverse"] = f.inverse;
            o["inverse_of"] = f.inverse_of;
        }
        j["frames"].push_back(std::move(o));
    }
    return j.dump(2) + "\n";
}

PatternSequence parse_pattern_sequence(const std::string& text, const std::string& where)
{
    auto bad = [&](const std::string& what) { return std::runtime_error(where + ": " + what); };
    PatternSequence s;
    try {
        const nlohmann::json j = parse_json_text(text, where);  // strict: a duplicate key is refused
        s.width_px = j.at("screen").at("width_px").get<uint32_t>();
        s.height_px = j.at("screen").at("height_px").get<uint32_t>();
        s.cell_px = j.at("cell_px").get<uint32_t>();
        s.bits[0] = j.at("bits").at("x").get<int>();
        s.bits[1] = j.at("bits").at("y").get<int>();
        for (const auto& o : j.at("frames")) {
            PatternFrame f;
            f.file = o.at("file").get<std::string>();
            const std::string kind = o.at("kind").get<std::string>();
            if (kind == "white") f.kind = PatternFrame::White;
            else if (kind == "black") f.kind = PatternFrame::Black;
            else if (kind == "stripes") {
                f.kind = PatternFrame::Stripes;
                const std::string axis = o.at("axis").get<std::string>();
                if (axis != "x" && axis != "y") throw bad("frame axis must be x or y");
                f.axis = axis == "x" ? 0 : 1;
                f.bit = o.at("bit").get<int>();
                f.inverse = o.at("inverse").get<bool>();
                f.inverse_of = o.at("inverse_of").get<int>();
            } else throw bad("unknown frame kind '" + kind + "'");
            s.frames.push_back(f);
        }
    } catch (const nlohmann::json::exception& e) {
        throw bad(e.what());
    }
    if (s.width_px < 2 || s.height_px < 2 || s.cell_px < 1) throw bad("bad screen size or cell_px");
    // every bit needed, exactly once plain and once inverse; one white, one black
    int whites = 0, blacks = 0;
    for (int axis = 0; axis < 2; ++axis) {
        if (s.bits[axis] < bits_for(cells_along(s, axis)) || s.bits[axis] > 31) throw bad("too few bits for the screen");
        for (int bit = 0; bit < s.bits[axis]; ++bit)
            for (bool inv : {false, true}) {
                int n = 0;
                for (const PatternFrame& f : s.frames)
                    n += f.kind == PatternFrame::Stripes && f.axis == axis && f.bit == bit && f.inverse == inv;
                if (n != 1) throw bad("each bit needs exactly one pattern and one inverse");
            }
    }
    for (size_t k = 0; k < s.frames.size(); ++k) {
        const PatternFrame& f = s.frames[k];
        whites += f.kind == PatternFrame::White;
        blacks += f.kind == PatternFrame::Black;
        if (f.kind != PatternFrame::Stripes) continue;
        if (f.inverse_of < 0 || size_t(f.inverse_of) >= s.frames.size()) throw bad("inverse_of out of range");
        const PatternFrame& g = s.frames[size_t(f.inverse_of)];
        if (g.kind != PatternFrame::Stripes || g.axis != f.axis || g.bit != f.bit || g.inverse == f.inverse)
            throw bad("inverse_of does not name the inverse pattern");
    }
    if (whites != 1 || blacks != 1) throw bad("need exactly one white and one black frame");
    return s;
}

DecodedScreen decode_patterns(const PatternSequence& seq, const std::vector<Image>& captures,
                              const DecodeOptions& o)
{
    if (captures.size() != seq.frames.size())
        throw std::invalid_argument("decode: " + std::to_string(captures.size()) + " captures for " +
                                    std::to_string(seq.frames.size()) + " patterns");
    if (o.step < 1 || o.max_fit_radius_px < 4) throw std::invalid_argument("decode: bad options");
    const Captures c = read_captures(seq, captures);

    DecodedScreen d;
    d.width = captures[0].width;
    d.height = captures[0].height;
    const size_t n = size_t(d.width) * d.height;
    d.x.assign(n, NAN);
    d.y.assign(n, NAN);
    for (int axis = 0; axis < 2; ++axis) d.cell[axis] = decode_cells(seq, c, axis, n, o);
    for (size_t i = 0; i < n; ++i) d.valid_pixels += d.cell[0][i] >= 0 && d.cell[1][i] >= 0;
    const SampleGrid grids[2] = {boundary_samples(seq, c, d.cell[0], 0, d.width, d.height),
                                 boundary_samples(seq, c, d.cell[1], 1, d.width, d.height)};
    refine_coordinates(seq, grids, o, d);
    return d;
}

View dense_view(const DecodedScreen& d, const PatternSequence& seq, double width_m, double height_m,
                const std::string& name, int step)
{
    if (!(width_m > 0 && height_m > 0 && std::isfinite(width_m) && std::isfinite(height_m)))
        throw std::invalid_argument("decode: the screen size must be positive metres");
    if (step < 1) throw std::invalid_argument("decode: --step must be >= 1");
    const double px = width_m / seq.width_px, py = height_m / seq.height_px;
    View view;
    view.name = name;
    for (uint32_t v = 0; v < d.height; v += uint32_t(step))
        for (uint32_t u = 0; u < d.width; u += uint32_t(step)) {
            const size_t i = size_t(v) * d.width + u;
            if (std::isnan(d.x[i]) || std::isnan(d.y[i])) continue;
            view.corners.push_back({d.x[i] * px, d.y[i] * py, double(u), double(v)});
        }
    return view;
}

}  // namespace axcam
