// frame_convert.hpp — a captured V4L2 buffer as the 8-bit grey image that
// chart detection and calibration use: GREY, YUYV and NV12 by taking luma,
// MJPEG by decoding on the host.
#pragma once

#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "capture/v4l2_camera.hpp"

namespace axcam::capture {

// The formats axcam captures, in the order it prefers them when none is asked
// for (uncompressed luma first: no decoding, no loss).
bool format_supported(uint32_t fourcc);
extern const uint32_t kPreferredFormats[4];

// Converts `bytes` (bytesused of a frame) in the negotiated `format` to a new
// grey image. False with `reason` for data that does not fit the format
// (short buffer, undecodable or wrong-size JPEG).
bool frame_to_grey(const Format& format, const uint8_t* bytes, size_t size, cv::Mat& grey, std::string& reason);

}  // namespace axcam::capture
