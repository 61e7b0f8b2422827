// gray_code.hpp — dense plane–image correspondences from Gray-code stripes
// shown on a flat screen (Tardif, Sturm, Trudeau, Roy, "Calibration of
// Cameras with Radially Symmetric Distortion", §VI-A): the pattern sequence,
// its description (patterns.json), and decoding the camera's pictures of it
// into, per camera pixel, the screen position it sees, refined below the
// stripe width. Method and formats: docs/dense-correspondences.md.
//
// Screen coordinates are screen pixels with (0, 0) at the centre of the
// top-left screen pixel, x right, y down; camera pixels likewise.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/session.hpp"
#include "io/image_io.hpp"

namespace axcam {

// Binary-reflected Gray code and its inverse.
uint32_t gray_encode(uint32_t n);
uint32_t gray_decode(uint32_t g);

// One displayed frame. Stripe frames of axis 0 encode x (vertical stripes),
// axis 1 encode y; `bit` counts from the least significant bit of the Gray
// code of the cell index.
struct PatternFrame {
    enum Kind { White, Black, Stripes } kind = White;
    int axis = 0;
    int bit = 0;
    bool inverse = false;
    int inverse_of = -1;  // Stripes: the index of the frame with the opposite stripes
    std::string file;     // "pattern_NNN.png"
};

struct PatternSequence {
    uint32_t width_px = 0, height_px = 0;  // the screen
    uint32_t cell_px = 1;                  // screen pixels per code cell: half the narrowest stripe width
    int bits[2] = {0, 0};                  // Gray-code bits for x and y
    std::vector<PatternFrame> frames;      // display order
};

// The sequence for a W x H screen whose narrowest stripes are min_stripe_px
// screen pixels wide (a power of two >= 2; 2 gives one code cell per screen
// pixel): white, black, then x bits from the coarsest, each followed by its
// inverse, then y likewise. Throws std::invalid_argument for bad sizes.
PatternSequence make_pattern_sequence(uint32_t width_px, uint32_t height_px, uint32_t min_stripe_px = 2);

// The screen image of frame k (GREY, 0 or 255).
Image pattern_image(const PatternSequence& seq, size_t k);

// patterns.json text and back (std::runtime_error naming `where` on bad input).
std::string pattern_sequence_json(const PatternSequence& seq);
PatternSequence parse_pattern_sequence(const std::string& text, const std::string& where);

// The screen-px coordinate of the centre of code cell c along one axis.
inline double cell_centre_px(const PatternSequence& seq, double c) { return (c + 0.5) * seq.cell_px - 0.5; }

struct DecodeOptions {
    double min_contrast = 20;      // white - black, grey levels, for a pixel to count
    double bit_margin = 0.15;      // |pattern - inverse| must exceed this fraction of the contrast ...
    double min_margin = 6;         // ... and this many grey levels (the noise)
    int max_fit_radius_px = 48;    // largest window of the sub-pixel fit
    int step = 1;                  // refine every step-th pixel in x and y (others stay NaN)
};

// Per camera pixel (row-major, width x height).
struct DecodedScreen {
    uint32_t width = 0, height = 0;
    std::vector<int32_t> cell[2];  // decoded code cell per axis, -1 where invalid
    std::vector<float> x, y;       // refined screen px on the step grid; NaN elsewhere / where invalid
    size_t valid_pixels = 0;       // pixels with a decoded cell in both axes
    size_t refined_pixels = 0;     // pixels with a refined (x, y)
};

// Decodes captures (the camera's pictures of seq.frames, same order; GREY or
// RGB24, all one size). Throws std::invalid_argument for a wrong number of
// captures or mixed sizes.
DecodedScreen decode_patterns(const PatternSequence& seq, const std::vector<Image>& captures,
                              const DecodeOptions& options = {});

// The refined pixels as one observations view: (X, Y) in metres on the screen
// plane (pixel pitch width_m / width_px), (u, v) the camera pixel; every
// step-th pixel in x and y (a multiple of the decode step is exact).
View dense_view(const DecodedScreen& d, const PatternSequence& seq, double width_m, double height_m,
                const std::string& name, int step);

}  // namespace axcam
