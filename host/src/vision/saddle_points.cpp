// saddle_points.cpp — see saddle_points.hpp.
#include "vision/saddle_points.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <opencv2/imgproc.hpp>

namespace axcam {

namespace {

constexpr int kRing = 24;          // samples on the ring
constexpr double kRingRadius = 4;   // px of the level
constexpr double kSmallRing = 2.5;  // finest level, second try: small squares

// One pyramid level: the blurred image and its second derivatives.
struct Level {
    int k = 0;  // level index: a pixel is 2^k full-image pixels
    cv::Mat g, ixx, iyy, ixy;
};

Level make_level(const cv::Mat& img, int k, double sigma)
{
    Level l;
    l.k = k;
    cv::GaussianBlur(img, l.g, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
    cv::Sobel(l.g, l.ixx, CV_32F, 2, 0, 3, 0.25, 0, cv::BORDER_REPLICATE);
    cv::Sobel(l.g, l.iyy, CV_32F, 0, 2, 3, 0.25, 0, cv::BORDER_REPLICATE);
    cv::Sobel(l.g, l.ixy, CV_32F, 1, 1, 3, 0.25, 0, cv::BORDER_REPLICATE);
    return l;
}

// Local maxima (5 x 5) of the saddle response ixy^2 - ixx iyy above
// `threshold`, row by row (no response image: huge inputs stay affordable).
std::vector<cv::Point> response_peaks(const Level& l, double threshold)
{
    auto response = [&](int x, int y) {
        const float a = l.ixx.at<float>(y, x), b = l.ixy.at<float>(y, x), c = l.iyy.at<float>(y, x);
        return b * b - a * c;
    };
    std::vector<cv::Point> peaks;
    const int m = 3;  // the 5 x 5 maximum and the Newton step stay inside
    for (int y = m; y < l.g.rows - m; ++y) {
        const float* a = l.ixx.ptr<float>(y);
        const float* b = l.ixy.ptr<float>(y);
        const float* c = l.iyy.ptr<float>(y);
        for (int x = m; x < l.g.cols - m; ++x) {
            const float r = b[x] * b[x] - a[x] * c[x];
            if (!(r > threshold)) continue;
            bool peak = true;
            for (int dy = -2; dy <= 2 && peak; ++dy)
                for (int dx = -2; dx <= 2 && peak; ++dx)
                    if ((dx || dy) && response(x + dx, y + dy) > r) peak = false;
            if (peak) peaks.push_back({x, y});
        }
    }
    return peaks;
}

// Newton steps towards the saddle of the blurred image (gradient zero),
// at most one pixel each; false if it leaves the neighbourhood.
bool newton_saddle(const Level& l, cv::Point2f& p)
{
    const cv::Point2f start = p;
    for (int it = 0; it < 3; ++it) {
        const int x = int(std::lround(p.x)), y = int(std::lround(p.y));
        if (x < 1 || y < 1 || x >= l.g.cols - 1 || y >= l.g.rows - 1) return false;
        const float gx = 0.5f * (l.g.at<float>(y, x + 1) - l.g.at<float>(y, x - 1));
        const float gy = 0.5f * (l.g.at<float>(y + 1, x) - l.g.at<float>(y - 1, x));
        const float a = l.ixx.at<float>(y, x), b = l.ixy.at<float>(y, x), c = l.iyy.at<float>(y, x);
        const float det = a * c - b * b;
        if (!(det < 0)) return false;
        // step from the pixel centre (x, y), the quadratic's expansion point
        const float dx = -(c * gx - b * gy) / det, dy = -(-b * gx + a * gy) / det;
        if (std::fabs(dx) > 1.0f || std::fabs(dy) > 1.0f) return false;
        const cv::Point2f q(float(x) + dx, float(y) + dy);
        const bool done = cv::norm(q - p) < 0.05;
        p = q;
        if (done) break;
    }
    return cv::norm(p - start) < 2.0;
}

double angle_mod_pi(double a)
{
    a = std::fmod(a, CV_PI);
    return a < 0 ? a + CV_PI : a;
}

// Mean of two line directions (mod pi), on the doubled angle.
double line_mean(double a, double b)
{
    const double x = std::cos(2 * a) + std::cos(2 * b), y = std::sin(2 * a) + std::sin(2 * b);
    return angle_mod_pi(0.5 * std::atan2(y, x));
}

// The ring test at p (level pixels), radius `radius`, inside the image; fills
// the edge directions, contrast and score.
bool ring_test(const cv::Mat& g, cv::Point2f p, double radius, const SaddleOptions& o, SaddlePoint& s)
{
    if (p.x < radius || p.y < radius || p.x > g.cols - 1 - radius || p.y > g.rows - 1 - radius) return false;
    float v[kRing];
    float lo = 1e30f, hi = -1e30f, mean = 0;
    for (int k = 0; k < kRing; ++k) {
        const double t = 2 * CV_PI * k / kRing;
        v[k] = sample_bilinear(g, p + cv::Point2f(float(radius * std::cos(t)), float(radius * std::sin(t))));
        lo = std::min(lo, v[k]);
        hi = std::max(hi, v[k]);
        mean += v[k];
    }
    mean /= kRing;
    const float contrast = hi - lo;
    if (!(contrast >= o.min_contrast)) return false;
    float asym = 0;
    for (int k = 0; k < kRing / 2; ++k) asym += std::fabs(v[k] - v[k + kRing / 2]);
    asym /= kRing / 2;
    if (asym > o.max_asymmetry * contrast) return false;
    double cross[4];
    int n = 0;
    for (int k = 0; k < kRing; ++k) {
        const float a = v[k] - mean, b = v[(k + 1) % kRing] - mean;
        if ((a < 0) != (b < 0)) {
            if (n == 4) return false;
            cross[n++] = 2 * CV_PI * (k + a / (a - b)) / kRing;
        }
    }
    if (n != 4) return false;
    s.line[0] = float(line_mean(cross[0], cross[2]));
    s.line[1] = float(line_mean(cross[1], cross[3]));
    double sep = std::fabs(double(s.line[0]) - s.line[1]);
    sep = std::min(sep, CV_PI - sep);
    if (sep < 0.25) return false;  // the two lines must be distinct (< 14 deg: not an X)
    s.contrast = contrast;
    s.score = contrast * (1 - asym / contrast);
    return true;
}

// Spatial hash of kept candidates, to drop a coarser level's copy of a corner.
struct Buckets {
    double cell;
    std::unordered_map<long long, std::vector<cv::Point2f>> map;
    explicit Buckets(double c) : cell(c) {}
    long long key(int x, int y) const { return (long long)(x) * 1000003LL + y; }
    bool near(cv::Point2f p, double r) const
    {
        const int x0 = int(std::floor((p.x - r) / cell)), x1 = int(std::floor((p.x + r) / cell));
        const int y0 = int(std::floor((p.y - r) / cell)), y1 = int(std::floor((p.y + r) / cell));
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
                const auto it = map.find(key(x, y));
                if (it == map.end()) continue;
                for (const cv::Point2f& q : it->second)
                    if (cv::norm(q - p) < r) return true;
            }
        return false;
    }
    void add(cv::Point2f p) { map[key(int(std::floor(p.x / cell)), int(std::floor(p.y / cell)))].push_back(p); }
};

}  // namespace

float sample_bilinear(const cv::Mat& img, cv::Point2f p)
{
    const float x = std::clamp(p.x, 0.0f, float(img.cols - 1)), y = std::clamp(p.y, 0.0f, float(img.rows - 1));
    const int x0 = std::min(int(x), img.cols - 2 < 0 ? 0 : img.cols - 2);
    const int y0 = std::min(int(y), img.rows - 2 < 0 ? 0 : img.rows - 2);
    const int x1 = std::min(x0 + 1, img.cols - 1), y1 = std::min(y0 + 1, img.rows - 1);
    const float fx = x - float(x0), fy = y - float(y0);
    const float* r0 = img.ptr<float>(y0);
    const float* r1 = img.ptr<float>(y1);
    return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x1]);
}

std::vector<SaddlePoint> find_saddle_points(const cv::Mat& grey, const SaddleOptions& o, cv::Mat* smoothed)
{
    std::vector<SaddlePoint> out;
    if (grey.empty() || grey.type() != CV_8UC1) return out;
    cv::Mat level8 = grey;  // the pyramid in 8 bits, one float level at a time
    // An ideal X-corner of contrast C blurred to sigma s has ixy = C / (pi s^2)
    // at its centre; a quarter of that squared (the image's own blur ~1 px).
    const double s2 = o.sigma * o.sigma + 1.0;
    const double threshold = 0.25 * std::pow(o.min_contrast / (CV_PI * s2), 2);
    Level fine;
    Buckets kept(8.0);
    for (int k = 0; k < o.levels && std::min(level8.cols, level8.rows) >= 64; ++k) {
        Level l;
        {
            cv::Mat img;
            level8.convertTo(img, CV_32F);
            l = make_level(img, k, o.sigma);
        }
        if (k == 0) fine = l;
        const float scale = float(1 << k);
        std::vector<SaddlePoint> level_points;
        for (const cv::Point& q : response_peaks(l, threshold)) {
            cv::Point2f p(float(q.x), float(q.y));
            if (!newton_saddle(l, p)) continue;
            SaddlePoint s;
            if (!ring_test(l.g, p, kRingRadius, o, s) && !(k == 0 && ring_test(l.g, p, kSmallRing, o, s))) continue;
            s.p = (p + cv::Point2f(0.5f, 0.5f)) * scale - cv::Point2f(0.5f, 0.5f);
            s.level = k;
            // the same corner at a coarser level: keep the finer one; a
            // coarse-only one is moved to the fine level's saddle if it has one
            if (k > 0) {
                if (kept.near(s.p, 1.5 * scale + 1)) continue;
                cv::Point2f f = s.p;
                if (newton_saddle(fine, f)) s.p = f;
            } else if (kept.near(s.p, 1.5)) {
                continue;
            }
            kept.add(s.p);
            out.push_back(s);
        }
        if (k + 1 < o.levels) {
            cv::Mat half;
            cv::resize(level8, half, cv::Size(level8.cols / 2, level8.rows / 2), 0, 0, cv::INTER_AREA);
            level8 = half;
        }
    }
    if (smoothed) *smoothed = fine.g;
    std::sort(out.begin(), out.end(), [](const SaddlePoint& a, const SaddlePoint& b) { return a.score > b.score; });
    return out;
}

}  // namespace axcam
