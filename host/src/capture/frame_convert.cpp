// frame_convert.cpp — luma out of the capture formats.
#include "capture/frame_convert.hpp"

#include <cstring>
#include <vector>

#include <linux/videodev2.h>
#include <opencv2/imgcodecs.hpp>

namespace axcam::capture {

const uint32_t kPreferredFormats[4] = {V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_NV12, V4L2_PIX_FMT_MJPEG};

bool format_supported(uint32_t fourcc)
{
    for (uint32_t f : kPreferredFormats)
        if (f == fourcc) return true;
    return false;
}

namespace {

// Rows of `bytes_per_pixel`-strided luma starting at byte `first`.
bool copy_luma(const Format& f, const uint8_t* bytes, size_t size, uint32_t min_stride, int step, cv::Mat& grey,
               std::string& reason)
{
    const size_t stride = f.bytesperline ? f.bytesperline : min_stride;
    if (stride < min_stride || size < stride * (f.height - 1) + min_stride) {
        reason = "short frame: " + std::to_string(size) + " bytes for " + std::to_string(f.width) + "x" +
                 std::to_string(f.height) + " " + fourcc_name(f.fourcc);
        return false;
    }
    grey.create(int(f.height), int(f.width), CV_8UC1);
    for (uint32_t y = 0; y < f.height; ++y) {
        const uint8_t* src = bytes + stride * y;
        uint8_t* dst = grey.ptr<uint8_t>(int(y));
        if (step == 1)
            std::memcpy(dst, src, f.width);
        else
            for (uint32_t x = 0; x < f.width; ++x) dst[x] = src[size_t(x) * step];
    }
    return true;
}

}  // namespace

bool frame_to_grey(const Format& f, const uint8_t* bytes, size_t size, cv::Mat& grey, std::string& reason)
{
    if (f.width == 0 || f.height == 0) {
        reason = "no frame size";
        return false;
    }
    switch (f.fourcc) {
    case V4L2_PIX_FMT_GREY:
    case V4L2_PIX_FMT_NV12:  // the luma plane comes first, bytesperline per row
        return copy_luma(f, bytes, size, f.width, 1, grey, reason);
    case V4L2_PIX_FMT_YUYV:  // Y0 U Y1 V: luma in every other byte
        return copy_luma(f, bytes, size, 2 * f.width, 2, grey, reason);
    case V4L2_PIX_FMT_MJPEG:
    case V4L2_PIX_FMT_JPEG: {
        const cv::Mat raw(1, int(size), CV_8UC1, const_cast<uint8_t*>(bytes));
        try {
            grey = cv::imdecode(raw, cv::IMREAD_GRAYSCALE);
        } catch (const cv::Exception& e) {
            grey.release();
        }
        if (grey.empty()) {
            reason = "undecodable JPEG frame (" + std::to_string(size) + " bytes)";
            return false;
        }
        if (grey.cols != int(f.width) || grey.rows != int(f.height)) {
            reason = "JPEG frame is " + std::to_string(grey.cols) + "x" + std::to_string(grey.rows) +
                     ", the format says " + std::to_string(f.width) + "x" + std::to_string(f.height);
            return false;
        }
        return true;
    }
    default:
        reason = "pixel format " + fourcc_name(f.fourcc) + " is not one axcam converts (GREY, YUYV, NV12, MJPG)";
        return false;
    }
}

}  // namespace axcam::capture
