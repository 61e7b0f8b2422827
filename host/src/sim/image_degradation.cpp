// image_degradation.cpp — see image_degradation.hpp.
#include "sim/image_degradation.hpp"

#include <cmath>
#include <stdexcept>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "axcam_map.h"
#include "core/rng.hpp"

namespace axcam {

void check_degradation(const ImageFormation& o)
{
    if (!(o.blur_max_sigma_px >= 0) || o.blur_max_sigma_px > 20)
        throw std::invalid_argument("render: largest blur sigma must be 0..20 px");
    if (o.blur_max_sigma_px > 0 && o.blur_max_sigma_px < o.blur_sigma_px)
        throw std::invalid_argument("render: largest blur sigma below the smallest");
    if (!(o.motion_blur_px >= 0) || o.motion_blur_px > 50)
        throw std::invalid_argument("render: motion blur must be 0..50 px");
    if (o.jpeg_quality < 0 || o.jpeg_quality > 100) throw std::invalid_argument("render: JPEG quality must be 0..100");
}

ImageFormation options_for_image(const ImageFormation& o, double& motion_angle)
{
    ImageFormation f = o;
    Rng rng(o.seed ^ 0x6a09e667f3bcc909ull);  // not the noise's streams
    const double blur_draw = rng.uniform(), motion_draw = rng.uniform();
    motion_angle = rng.uniform(0, 3.14159265358979323846);
    if (o.blur_max_sigma_px > o.blur_sigma_px)
        f.blur_sigma_px = o.blur_sigma_px + (o.blur_max_sigma_px - o.blur_sigma_px) * blur_draw;
    f.blur_max_sigma_px = 0;
    f.motion_blur_px = o.motion_blur_px * motion_draw;
    return f;
}

void motion_blur(cv::Mat& img, double length_px, double angle)
{
    if (!(length_px > 0)) return;
    // The kernel: the line of length_px through the centre, anti-aliased by
    // sampling it densely; normalised to keep the mean level.
    const int half = int(std::ceil(length_px / 2)), size = 2 * half + 1;
    cv::Mat k = cv::Mat::zeros(size, size, CV_32F);
    const int samples = 16 * size;
    for (int s = 0; s < samples; ++s) {
        const double t = (s + 0.5) / samples - 0.5;
        const double x = half + t * length_px * std::cos(angle), y = half + t * length_px * std::sin(angle);
        const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
        const double a = x - x0, b = y - y0;
        const double w[4] = {(1 - a) * (1 - b), a * (1 - b), (1 - a) * b, a * b};
        const int xs[4] = {x0, x0 + 1, x0, x0 + 1}, ys[4] = {y0, y0, y0 + 1, y0 + 1};
        for (int q = 0; q < 4; ++q)
            if (xs[q] >= 0 && ys[q] >= 0 && xs[q] < size && ys[q] < size) k.at<float>(ys[q], xs[q]) += float(w[q]);
    }
    k /= cv::sum(k)[0];
    cv::filter2D(img, img, -1, k, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
}

void jpeg_compress(Image& grey, int quality)
{
    if (quality <= 0) return;
    if (grey.format != AXC_PIXEL_GREY) throw std::invalid_argument("jpeg: grey images only");
    const cv::Mat in(int(grey.height), int(grey.width), CV_8UC1, grey.pixels.data());
    std::vector<uchar> bytes;
    // baseline, no optimised tables or progressive scans: the plain encoder
    // a camera or a streaming pipeline uses, the same bytes on every run
    if (!cv::imencode(".jpg", in, bytes, {cv::IMWRITE_JPEG_QUALITY, quality}))
        throw std::runtime_error("render: JPEG encoding failed");
    const cv::Mat out = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
    if (out.type() != CV_8UC1 || out.rows != in.rows || out.cols != in.cols)
        throw std::runtime_error("render: JPEG decoding failed");
    for (int y = 0; y < out.rows; ++y) {
        const uchar* row = out.ptr<uchar>(y);
        std::copy(row, row + out.cols, grey.pixels.begin() + size_t(y) * grey.width);
    }
}

}  // namespace axcam
