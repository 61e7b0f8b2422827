// image_io.cpp — see image_io.hpp.
#include "io/image_io.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <cstdio>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "axcam_map.h"
#include "core/library_log.hpp"
#include "io/file_reader.hpp"
#include "io/json_io.hpp"
#include "io/output_set.hpp"

namespace axcam {

namespace {

// 256 MiB: a camera's PNG or JPEG is a few MB, an uncompressed 16-bit
// 100-megapixel grey image 200 MB; and what the cap lets through, from a
// device or FIFO, is held in memory before it is decoded.
constexpr ReadLimit kImageLimit = {uint64_t(256) << 20, "an image file"};

// Why the decoder gave nothing: what the codec said (libpng, libjpeg write
// it to stderr themselves), OpenCV's own "[ WARN...]" lines left out; else
// not an image.
std::string undecodable_reason(const std::string& codec_said)
{
    std::string said;
    std::istringstream in(codec_said);
    for (std::string line; std::getline(in, line);)
        if (!line.empty() && line[0] != '[') said += (said.empty() ? "" : "; ") + line;
    return said.empty() ? "not an image file (PNG, JPEG, BMP, TIFF, PGM, ...)" : "corrupt or truncated image (" + said + ")";
}

// The file's bytes through the capped reader, then OpenCV's decoder with
// the codec's stderr captured: a FIFO works (cv::imread opens a file twice),
// /dev/zero stops at the cap.
cv::Mat decode_file(const std::string& path, int flags)
{
    const std::string bytes = read_file(path, kImageLimit);
    cv::Mat m;
    std::string said;
    try {
        const cv::Mat encoded(1, int(bytes.size()), CV_8U, const_cast<char*>(bytes.data()));
        if (!bytes.empty()) said = capture_stderr([&] { m = cv::imdecode(encoded, flags); });
    } catch (const cv::Exception& e) {
        // OpenCV's own limit on the image's size (OPENCV_IO_MAX_IMAGE_PIXELS and _WIDTH, _HEIGHT)
        if (e.err.find("CV_IO_MAX_IMAGE") != std::string::npos)
            throw std::runtime_error(path + ": the image is larger than OpenCV decodes (" + e.err + ")");
        throw std::runtime_error(path + ": cannot decode the image: " + e.err);
    }
    library_message("image " + path, said);
    if (m.empty()) throw std::runtime_error(path + ": cannot read the image: " + undecodable_reason(said));
    return m;
}

}  // namespace

Image read_image(const std::string& path, bool grey)
{
    const cv::Mat m = decode_file(path, grey ? cv::IMREAD_GRAYSCALE : cv::IMREAD_UNCHANGED);
    cv::Mat conv;
    Image out;
    if (m.depth() != CV_8U) {
        // 16-bit PNGs and the like: scale to 8 bits, the remap works on bytes
        double lo, hi;
        cv::minMaxLoc(m.reshape(1), &lo, &hi);
        m.convertTo(conv, CV_8U, m.depth() == CV_16U ? 1.0 / 256 : 255.0 / std::max(hi, 1e-30));
    } else {
        conv = m;
    }
    if (conv.channels() == 1) {
        out.format = AXC_PIXEL_GREY;
    } else {
        cv::Mat rgb;
        cv::cvtColor(conv, rgb, conv.channels() == 4 ? cv::COLOR_BGRA2RGB : cv::COLOR_BGR2RGB);
        conv = rgb;
        out.format = AXC_PIXEL_RGB24;
    }
    out.width = static_cast<uint32_t>(conv.cols);
    out.height = static_cast<uint32_t>(conv.rows);
    const size_t row = size_t(conv.cols) * conv.channels();
    out.pixels.resize(row * conv.rows);
    for (int y = 0; y < conv.rows; ++y) std::copy(conv.ptr<uint8_t>(y), conv.ptr<uint8_t>(y) + row, &out.pixels[row * y]);
    return out;
}

namespace {

// The bytes of the PNG file; path: the file they are for, named if encoding fails.
std::string encode_png(const Image& image, const std::string& path)
{
    const int type = image.format == AXC_PIXEL_GREY ? CV_8UC1 : CV_8UC3;
    cv::Mat m(int(image.height), int(image.width), type, const_cast<uint8_t*>(image.pixels.data()));
    cv::Mat bgr;
    if (image.format == AXC_PIXEL_RGB24) cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
    else bgr = m;
    std::vector<uint8_t> bytes;
    if (!cv::imencode(".png", bgr, bytes)) throw std::runtime_error(path + ": PNG encoding failed");
    return std::string(bytes.begin(), bytes.end());
}

}  // namespace

void write_png(const std::string& path, const Image& image)
{
    write_text_atomic(path, encode_png(image, path));
}

void write_png(OutputSet& outputs, const std::string& path, const Image& image)
{
    outputs.add(path, encode_png(image, path));
}

}  // namespace axcam
