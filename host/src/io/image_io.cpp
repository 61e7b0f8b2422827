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
#include "io/json_io.hpp"

namespace axcam {

// Why imread read nothing: the file's absence or errno, else what the codec
// said (libpng, libjpeg write it to stderr themselves), else not an image.
static std::string unreadable_reason(const std::string& path, const std::string& codec_said)
{
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) return std::strerror(errno);
    std::fclose(f);
    if (std::filesystem::is_directory(path)) return "a folder, not an image file";
    std::string said;  // the codec's lines, OpenCV's own "[ WARN...]" ones left out
    std::istringstream in(codec_said);
    for (std::string line; std::getline(in, line);)
        if (!line.empty() && line[0] != '[') said += (said.empty() ? "" : "; ") + line;
    return said.empty() ? "not an image file (PNG, JPEG, BMP, TIFF, PGM, ...)" : "corrupt or truncated image (" + said + ")";
}

Image read_image(const std::string& path, bool grey)
{
    cv::Mat m;
    const std::string said = capture_stderr([&] { m = cv::imread(path, grey ? cv::IMREAD_GRAYSCALE : cv::IMREAD_UNCHANGED); });
    library_message("image " + path, said);
    if (m.empty()) throw std::runtime_error(path + ": cannot read the image: " + unreadable_reason(path, said));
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

void write_png(const std::string& path, const Image& image)
{
    const int type = image.format == AXC_PIXEL_GREY ? CV_8UC1 : CV_8UC3;
    cv::Mat m(int(image.height), int(image.width), type, const_cast<uint8_t*>(image.pixels.data()));
    cv::Mat bgr;
    if (image.format == AXC_PIXEL_RGB24) cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
    else bgr = m;
    std::vector<uint8_t> bytes;
    if (!cv::imencode(".png", bgr, bytes)) throw std::runtime_error(path + ": PNG encoding failed");
    write_text_atomic(path, std::string(bytes.begin(), bytes.end()));  // bytes, not text: fine
}

}  // namespace axcam
