// image_degradation.hpp — the hard cases of image formation (chart_camera.hpp's
// ImageFormation, docs/rendering.md): each image's own blur drawn from a
// range, motion blur along a drawn direction, and JPEG compression of the
// 8-bit result. Every draw follows from the image's seed, so a picture is the
// same bytes on every run; with the defaults (no range, no motion, no JPEG)
// nothing here changes a picture.
#pragma once

#include <opencv2/core.hpp>

#include "io/image_io.hpp"
#include "sim/chart_camera.hpp"

namespace axcam {

// std::invalid_argument unless blur_max_sigma_px, motion_blur_px and
// jpeg_quality are in their ranges (check_image_formation calls it).
void check_degradation(const ImageFormation& options);

// The options of one image: blur_sigma_px drawn uniformly from
// [blur_sigma_px, blur_max_sigma_px] when the range is open, and
// motion_blur_px drawn uniformly from [0, motion_blur_px], from the seed
// (a stream of its own: the noise does not change with these options).
// `motion_angle` receives the drawn direction of the motion (rad).
ImageFormation options_for_image(const ImageFormation& options, double& motion_angle);

// A straight motion of length_px (0: none) along angle,
// averaged over: a line kernel, replicated border (floating-point image).
void motion_blur(cv::Mat& linear, double length_px, double angle);

// The 8-bit grey image through a JPEG encode and decode at quality 1..100
// (OpenCV's libjpeg, in memory); 0: unchanged.
void jpeg_compress(Image& grey, int quality);

}  // namespace axcam
