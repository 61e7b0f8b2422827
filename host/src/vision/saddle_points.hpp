// saddle_points.hpp — X-corner (saddle point) candidates of a checkerboard:
// the corners where four squares meet, found at several scales without any
// model of the board or the lens. docs/detection.md ("Axcam's detector").
//
// Per pyramid level (the image, then halved while it stays >= 64 px; at most
// `levels`): Gaussian blur, the negative Hessian determinant as the response
// (large and positive only at a saddle of the grey values), non-maximum
// suppression, then a ring test around each peak: on a circle the grey
// values of an X-corner cross their mean exactly four times and are the
// same half a turn further (a point-symmetric pattern; an edge, a blob, an
// L-corner or noise is not). The four crossings give the two edge directions
// (the two grid lines through the corner). Positions are sub-pixel (the
// saddle of the local quadratic), in full-image pixels with (0, 0) at the
// centre of the top-left pixel.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace axcam {

struct SaddlePoint {
    cv::Point2f p;         // full-image pixels
    float line[2] = {0, 0};  // the two edge directions, radians in [0, pi)
    float contrast = 0;    // bright minus dark on the ring, grey levels
    float score = 0;       // ring quality x contrast (higher is better)
    int level = 0;         // pyramid level it was found at
};

struct SaddleOptions {
    int levels = 3;              // pyramid levels searched (each half the last)
    double sigma = 1.2;          // blur per level, px of that level
    double min_contrast = 12;    // grey levels between the dark and bright sectors
    double max_asymmetry = 0.3;  // |I(a) - I(a + pi)| on the ring, mean, per contrast
};

// Candidates in an 8-bit grey image, best score first. `smoothed` (optional)
// receives the blurred full-resolution image (CV_32F) for later sampling.
std::vector<SaddlePoint> find_saddle_points(const cv::Mat& grey, const SaddleOptions& options = {},
                                            cv::Mat* smoothed = nullptr);

// Bilinear grey value of a CV_32F image at p (clamped to the border).
float sample_bilinear(const cv::Mat& img, cv::Point2f p);

}  // namespace axcam
