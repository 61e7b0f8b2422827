// image_io.hpp — reading camera images and writing PNGs for the host tool
// (OpenCV's codecs; the runtime never sees them). Grey and colour images are
// handed to the runtime as GREY or RGB24 buffers.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "io/output_set.hpp"

namespace axcam {

struct Image {
    int format = 0;  // AXC_PIXEL_GREY or AXC_PIXEL_RGB24
    uint32_t width = 0, height = 0;
    std::vector<uint8_t> pixels;  // rows packed, RGB order for colour
};

// Reads any format OpenCV decodes (PNG, JPEG, ...). A colour file whose three
// channels are equal is still colour: `grey` forces GREY. Throws
// std::runtime_error naming the file when it cannot be read.
Image read_image(const std::string& path, bool grey = false);

// Writes a PNG as write_text_atomic writes a file (atomic replacement of a
// regular file, links followed, devices and FIFOs written in place).
void write_png(const std::string& path, const Image& image);
// The same, staged in outputs (on disk at outputs.commit()).
void write_png(OutputSet& outputs, const std::string& path, const Image& image);

}  // namespace axcam
