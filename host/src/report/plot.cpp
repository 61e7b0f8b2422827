// plot.cpp — see plot.hpp.
#include "report/plot.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "axcam_map.h"
#include "io/image_io.hpp"

namespace axcam {
namespace plot {

const cv::Scalar kBlue(180, 110, 30), kOrange(20, 130, 240), kGreen(60, 160, 40), kRed(40, 40, 210),
    kPurple(160, 80, 140), kGrey(150, 150, 150), kBlack(30, 30, 30);

namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTickFont = 0.45, kLabelFont = 0.55, kTitleFont = 0.7;
const cv::Scalar kGridColour(232, 232, 232), kAxisColour(90, 90, 90);

cv::Size text_size(const std::string& s, double scale, int thickness = 1)
{
    int base = 0;
    return cv::getTextSize(s, kFont, scale, thickness, &base);
}

// Text with its reference point at `at`; align: 0 left, 1 centre, 2 right
// (horizontally), vertically centred on at.y.
void text(cv::Mat& m, const std::string& s, cv::Point at, double scale, cv::Scalar color, int align = 0,
          int thickness = 1)
{
    const cv::Size sz = text_size(s, scale, thickness);
    const int x = at.x - (align == 1 ? sz.width / 2 : align == 2 ? sz.width : 0);
    cv::putText(m, s, cv::Point(x, at.y + sz.height / 2), kFont, scale, color, thickness, cv::LINE_AA);
}

// Text rotated 90 degrees counter-clockwise, centred on `at` (dark on a light background).
void vertical_text(cv::Mat& m, const std::string& s, cv::Point at, double scale, cv::Scalar color)
{
    const cv::Size sz = text_size(s, scale);
    cv::Mat t(sz.height + 8, sz.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::putText(t, s, cv::Point(2, sz.height + 2), kFont, scale, color, 1, cv::LINE_AA);
    cv::Mat r;
    cv::rotate(t, r, cv::ROTATE_90_COUNTERCLOCKWISE);
    cv::Rect box(at.x - r.cols / 2, at.y - r.rows / 2, r.cols, r.rows);
    box &= cv::Rect(0, 0, m.cols, m.rows);
    if (box.area() == 0) return;
    cv::Mat dst = m(box);
    cv::min(dst, r(cv::Rect(0, 0, box.width, box.height)), dst);
}

void segment(cv::Mat& m, cv::Point2d a, cv::Point2d b, cv::Scalar color, int thickness, bool dashed)
{
    const int shift = 4;  // sub-pixel coordinates
    auto fixed = [&](cv::Point2d p) {
        const double lim = 1e6;
        return cv::Point(int(std::lround(std::clamp(p.x, -lim, lim) * (1 << shift))),
                         int(std::lround(std::clamp(p.y, -lim, lim) * (1 << shift))));
    };
    if (!dashed) {
        cv::line(m, fixed(a), fixed(b), color, thickness, cv::LINE_AA, shift);
        return;
    }
    const double len = std::hypot(b.x - a.x, b.y - a.y), dash = 8, gap = 6;
    if (!(len > 0) || len > 1e5) return;
    for (double s = 0; s < len; s += dash + gap) {
        const double e = std::min(len, s + dash);
        cv::line(m, fixed(a + (b - a) * (s / len)), fixed(a + (b - a) * (e / len)), color, thickness, cv::LINE_AA,
                 shift);
    }
}

using LegendItems = std::vector<std::pair<std::string, std::pair<cv::Scalar, int>>>;

// A legend in rows under the title: items (style 0 line, 1 dashed line, 2 dot,
// 3 bar), then notes, laid out left to right and wrapped at `width`. Returns
// the height used.
int legend_rows(cv::Mat& m, int x0, int y0, int width, const LegendItems& items, const std::vector<std::string>& notes)
{
    const int row = 22;
    int x = x0, y = y0, rows = 0;
    auto place = [&](int w) {
        if (rows == 0) rows = 1;
        if (x > x0 && x + w > x0 + width) {
            x = x0;
            y += row;
            ++rows;
        }
        const int at = x;
        x += w + 24;
        return at;
    };
    for (const auto& it : items) {
        const int w = 34 + text_size(it.first, kTickFont).width;
        const int at = place(w), yy = y + row / 2;
        const cv::Scalar c = it.second.first;
        const int style = it.second.second;
        if (style == 2) cv::circle(m, cv::Point(at + 13, yy), 4, c, cv::FILLED, cv::LINE_AA);
        else if (style == 3) cv::rectangle(m, cv::Rect(at + 5, yy - 6, 16, 12), c, cv::FILLED);
        else segment(m, cv::Point2d(at, yy), cv::Point2d(at + 26, yy), c, 2, style == 1);
        text(m, it.first, cv::Point(at + 34, yy), kTickFont, kBlack);
    }
    for (const auto& n : notes) {
        const int at = place(text_size(n, kTickFont).width);
        text(m, n, cv::Point(at, y + row / 2), kTickFont, cv::Scalar(80, 80, 80));
    }
    return rows * row;
}

}  // namespace

cv::Scalar ramp(double x)
{
    if (!std::isfinite(x)) x = 1;
    x = std::clamp(x, 0.0, 1.0);
    // BGR stops: blue, cyan-green, green, yellow, orange, red
    static const double stops[6][3] = {{200, 80, 30},  {170, 170, 20}, {60, 180, 40},
                                       {20, 200, 230}, {10, 130, 250}, {30, 30, 200}};
    const double f = x * 5;
    const int i = std::min(4, int(f));
    const double a = f - i;
    return cv::Scalar(stops[i][0] * (1 - a) + stops[i + 1][0] * a, stops[i][1] * (1 - a) + stops[i + 1][1] * a,
                      stops[i][2] * (1 - a) + stops[i + 1][2] * a);
}

double nice_floor(double x)
{
    if (!(x > 0) || !std::isfinite(x)) return 1;
    const double p = std::pow(10.0, std::floor(std::log10(x)));
    const double m = x / p;
    return (m >= 5 ? 5 : m >= 2 ? 2 : 1) * p;
}

std::vector<double> nice_ticks(double lo, double hi, int target, double* step_out)
{
    if (!(hi > lo)) hi = lo + 1;
    const double raw = (hi - lo) / std::max(1, target);
    const double p = std::pow(10.0, std::floor(std::log10(raw)));
    const double m = raw / p;
    const double step = (m < 1.5 ? 1 : m < 3 ? 2 : m < 7 ? 5 : 10) * p;
    if (step_out) *step_out = step;
    std::vector<double> t;
    for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step)
        t.push_back(std::fabs(v) < 1e-12 * step ? 0.0 : v);
    return t;
}

std::string tick_label(double value, double step)
{
    const int decimals = std::max(0, int(std::ceil(-std::log10(step) - 1e-9)));
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
    return buf;
}

void save_png(OutputSet& outputs, const std::string& path, const cv::Mat& bgr)
{
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    Image img;
    img.format = AXC_PIXEL_RGB24;
    img.width = uint32_t(rgb.cols);
    img.height = uint32_t(rgb.rows);
    img.pixels.resize(size_t(rgb.cols) * rgb.rows * 3);
    for (int y = 0; y < rgb.rows; ++y)
        std::copy(rgb.ptr<uint8_t>(y), rgb.ptr<uint8_t>(y) + rgb.cols * 3, &img.pixels[size_t(y) * rgb.cols * 3]);
    write_png(outputs, path, img);
}

// ---- Figure -----------------------------------------------------------------

Figure::Figure(int width, int height, std::string title) : width_(width), height_(height), title_(std::move(title)) {}

void Figure::x_axis(std::string label, double lo, double hi) { x_ = {std::move(label), lo, hi, true}; }
void Figure::y_axis(std::string label, double lo, double hi) { y_ = {std::move(label), lo, hi, true}; }
void Figure::y2_axis(std::string label, double lo, double hi) { y2_ = {std::move(label), lo, hi, true}; }

void Figure::line(const std::vector<double>& x, const std::vector<double>& y, cv::Scalar color, std::string legend,
                  bool right_axis, int thickness, bool dashed)
{
    Series s{Kind::Line, x, y, color, {}, std::move(legend), right_axis, dashed, thickness, 0};
    series_.push_back(std::move(s));
}

void Figure::scatter(const std::vector<double>& x, const std::vector<double>& y, cv::Scalar color, std::string legend,
                     int radius, bool right_axis)
{
    series_.push_back({Kind::Scatter, x, y, color, {}, std::move(legend), right_axis, false, radius, 0});
}

void Figure::bars(const std::vector<double>& x, const std::vector<double>& heights, double width, cv::Scalar color,
                  std::string legend, std::vector<cv::Scalar> colors)
{
    series_.push_back({Kind::Bars, x, heights, color, std::move(colors), std::move(legend), false, false, 1, width});
}

void Figure::vline(double x, cv::Scalar color, std::string legend, bool dashed)
{
    series_.push_back({Kind::VLine, {x}, {}, color, {}, std::move(legend), false, dashed, 2, 0});
}

void Figure::hline(double y, cv::Scalar color, std::string legend, bool dashed, bool right_axis)
{
    series_.push_back({Kind::HLine, {}, {y}, color, {}, std::move(legend), right_axis, dashed, 2, 0});
}

void Figure::note(std::string text) { notes_.push_back(std::move(text)); }

void Figure::x_ticks(std::vector<std::pair<double, std::string>> ticks) { x_ticks_ = std::move(ticks); }

// The plot area and the data ranges it shows.
struct Figure::Frame {
    cv::Rect area;
    double xlo = 0, xhi = 1, ylo = 0, yhi = 1, y2lo = 0, y2hi = 1;

    double px(double x) const { return area.x + (x - xlo) / (xhi - xlo) * area.width; }
    double py(double y, bool right) const
    {
        const double lo = right ? y2lo : ylo, hi = right ? y2hi : yhi;
        return area.y + area.height - (y - lo) / (hi - lo) * area.height;
    }
};

// The axis' range: explicit, or from the data (of the series on that side for
// a y axis) widened to whole ticks.
void Figure::axis_range(const Axis& a, bool is_x, bool right, double& lo, double& hi) const
{
    lo = a.lo;
    hi = a.hi;
    if (std::isfinite(lo) && std::isfinite(hi) && hi > lo) return;
    double dlo = std::numeric_limits<double>::infinity(), dhi = -dlo;
    for (const Series& s : series_) {
        if (!is_x && s.right != right) continue;
        const std::vector<double>& v = is_x ? s.x : s.y;
        for (size_t i = 0; i < v.size(); ++i) {
            if (!std::isfinite(v[i])) continue;
            double lo_i = v[i], hi_i = v[i];
            if (s.kind == Kind::Bars && is_x) {
                lo_i -= s.width / 2;
                hi_i += s.width / 2;
            }
            dlo = std::min(dlo, lo_i);
            dhi = std::max(dhi, hi_i);
        }
        if (s.kind == Kind::Bars && !is_x) dlo = std::min(dlo, 0.0);
    }
    if (!std::isfinite(dlo)) dlo = 0, dhi = 1;
    if (std::isfinite(lo)) dlo = lo;
    if (std::isfinite(hi)) dhi = hi;
    if (!(dhi > dlo)) dhi = dlo + (dlo == 0 ? 1 : std::fabs(dlo) * 0.1);
    double step;
    nice_ticks(dlo, dhi, 6, &step);
    lo = std::isfinite(a.lo) ? a.lo : std::floor(dlo / step + 1e-9) * step;
    hi = std::isfinite(a.hi) ? a.hi : std::ceil(dhi / step - 1e-9) * step;
    if (!(hi > lo)) hi = lo + step;
}

// The legend of the series with one, then the notes; returns the height used.
int Figure::draw_legend(cv::Mat& m, int left, int width) const
{
    LegendItems items;
    for (const Series& s : series_) {
        if (s.legend.empty()) continue;
        const int style = s.kind == Kind::Scatter ? 2 : s.kind == Kind::Bars ? 3 : s.dashed ? 1 : 0;
        items.push_back({s.legend, {s.color, style}});
    }
    return legend_rows(m, left, 40, width, items, notes_);
}

// Grid lines, ticks and their labels, and the axis labels.
void Figure::draw_axes(cv::Mat& m, const Frame& f) const
{
    const cv::Rect& area = f.area;
    double step;
    std::vector<std::pair<double, std::string>> xt = x_ticks_;
    if (xt.empty())
        for (double v : nice_ticks(f.xlo, f.xhi, std::max(3, area.width / 110), &step))
            xt.push_back({v, tick_label(v, step)});
    for (const auto& t : xt) {
        if (t.first < f.xlo - 1e-9 * (f.xhi - f.xlo) || t.first > f.xhi + 1e-9 * (f.xhi - f.xlo)) continue;
        const int x = int(std::lround(f.px(t.first)));
        cv::line(m, cv::Point(x, area.y), cv::Point(x, area.y + area.height), kGridColour, 1);
        cv::line(m, cv::Point(x, area.y + area.height), cv::Point(x, area.y + area.height + 5), kAxisColour, 1);
        text(m, t.second, cv::Point(x, area.y + area.height + 17), kTickFont, kBlack, 1);
    }
    for (double v : nice_ticks(f.ylo, f.yhi, std::max(3, area.height / 70), &step)) {
        const int y = int(std::lround(f.py(v, false)));
        cv::line(m, cv::Point(area.x, y), cv::Point(area.x + area.width, y), kGridColour, 1);
        cv::line(m, cv::Point(area.x - 5, y), cv::Point(area.x, y), kAxisColour, 1);
        text(m, tick_label(v, step), cv::Point(area.x - 9, y), kTickFont, kBlack, 2);
    }
    if (y2_.used)
        for (double v : nice_ticks(f.y2lo, f.y2hi, std::max(3, area.height / 70), &step)) {
            const int y = int(std::lround(f.py(v, true)));
            cv::line(m, cv::Point(area.x + area.width, y), cv::Point(area.x + area.width + 5, y), kAxisColour, 1);
            text(m, tick_label(v, step), cv::Point(area.x + area.width + 9, y), kTickFont, kBlack, 0);
        }
    text(m, x_.label, cv::Point(area.x + area.width / 2, height_ - 18), kLabelFont, kBlack, 1);
    vertical_text(m, y_.label, cv::Point(20, area.y + area.height / 2), kLabelFont, kBlack);
    if (y2_.used) vertical_text(m, y2_.label, cv::Point(width_ - 18, area.y + area.height / 2), kLabelFont, kBlack);
}

// One series into roi, the plot area's region of the canvas (so it is clipped).
void Figure::draw_series(cv::Mat& roi, const Frame& f, const Series& s) const
{
    const cv::Point2d o(f.area.x, f.area.y);
    switch (s.kind) {
    case Kind::Line:
        for (size_t i = 1; i < s.x.size() && i < s.y.size(); ++i) {
            if (!std::isfinite(s.x[i - 1] + s.y[i - 1] + s.x[i] + s.y[i])) continue;
            segment(roi, cv::Point2d(f.px(s.x[i - 1]), f.py(s.y[i - 1], s.right)) - o,
                    cv::Point2d(f.px(s.x[i]), f.py(s.y[i], s.right)) - o, s.color, s.size, s.dashed);
        }
        break;
    case Kind::Scatter:
        for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
            if (!std::isfinite(s.x[i] + s.y[i])) continue;
            const cv::Point2d p = cv::Point2d(f.px(s.x[i]), f.py(s.y[i], s.right)) - o;
            cv::circle(roi, cv::Point(int(std::lround(p.x)), int(std::lround(p.y))), s.size, s.color, cv::FILLED,
                       cv::LINE_AA);
        }
        break;
    case Kind::Bars:
        for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
            if (!std::isfinite(s.x[i] + s.y[i])) continue;
            const double x0 = f.px(s.x[i] - s.width / 2) - o.x, x1 = f.px(s.x[i] + s.width / 2) - o.x;
            const double y0 = f.py(std::max(0.0, f.ylo), false) - o.y, y1 = f.py(s.y[i], false) - o.y;
            const cv::Point a(int(std::lround(x0)) + 1, int(std::lround(std::min(y0, y1))));
            const cv::Point b(std::max(int(std::lround(x1)) - 1, a.x), int(std::lround(std::max(y0, y1))));
            cv::rectangle(roi, a, b, i < s.colors.size() ? s.colors[i] : s.color, cv::FILLED);
        }
        break;
    case Kind::VLine:
        segment(roi, cv::Point2d(f.px(s.x[0]) - o.x, 0), cv::Point2d(f.px(s.x[0]) - o.x, f.area.height), s.color,
                s.size, s.dashed);
        break;
    case Kind::HLine:
        segment(roi, cv::Point2d(0, f.py(s.y[0], s.right) - o.y),
                cv::Point2d(f.area.width, f.py(s.y[0], s.right) - o.y), s.color, s.size, s.dashed);
        break;
    }
}

cv::Mat Figure::render() const
{
    cv::Mat m(height_, width_, CV_8UC3, cv::Scalar(255, 255, 255));
    const int left = 90, right = y2_.used ? 90 : 30, bottom = 65;
    const int legend_h = draw_legend(m, left, width_ - left - right);
    const int top = 44 + legend_h + (legend_h ? 8 : 0);
    Frame f;
    f.area = cv::Rect(left, top, width_ - left - right, height_ - top - bottom);
    axis_range(x_, true, false, f.xlo, f.xhi);
    axis_range(y_, false, false, f.ylo, f.yhi);
    if (y2_.used) axis_range(y2_, false, true, f.y2lo, f.y2hi);
    text(m, title_, cv::Point(width_ / 2, 22), kTitleFont, kBlack, 1, 2);
    draw_axes(m, f);
    cv::Mat roi = m(f.area);
    for (const Series& s : series_) draw_series(roi, f, s);
    cv::rectangle(m, f.area, kAxisColour, 1);
    return m;
}

// ---- ImagePlot --------------------------------------------------------------

ImagePlot::ImagePlot(int image_width, int image_height, std::string title, int target_width)
    : image_width_(image_width), image_height_(image_height), title_(std::move(title))
{
    scale_ = double(target_width) / std::max(1, image_width);
    left_ = 20;
    top_ = 50;
    side_ = 320;
    // The image area only: drawings are clipped to it; render() frames it.
    const int w = int(std::lround(image_width * scale_)), h = int(std::lround(image_height * scale_));
    canvas_ = cv::Mat(h, w, CV_8UC3, cv::Scalar(236, 236, 236));
}

cv::Point2d ImagePlot::to_canvas(double u, double v) const
{
    // pixel centres: u = -0.5 is the image's left edge
    return cv::Point2d((u + 0.5) * scale_, (v + 0.5) * scale_);
}

void ImagePlot::polyline(const std::vector<cv::Point2d>& pts, cv::Scalar color, int thickness, bool closed, bool dashed)
{
    const size_t n = pts.size();
    const double dash = 10, gap = 7;
    double phase = 0;  // along the whole polyline, so short segments still dash
    for (size_t i = 0; i + 1 < n + (closed ? 1 : 0); ++i) {
        const cv::Point2d a = to_canvas(pts[i].x, pts[i].y), b = to_canvas(pts[(i + 1) % n].x, pts[(i + 1) % n].y);
        if (!dashed) {
            segment(canvas_, a, b, color, thickness, false);
            continue;
        }
        const double len = std::hypot(b.x - a.x, b.y - a.y);
        if (!(len < 1e5)) continue;
        const int pieces = std::max(1, int(std::ceil(len / 2)));
        for (int k = 0; k < pieces; ++k) {
            const double s0 = double(k) / pieces, s1 = double(k + 1) / pieces;
            if (std::fmod(phase + len * (s0 + s1) / 2, dash + gap) < dash)
                segment(canvas_, a + (b - a) * s0, a + (b - a) * s1, color, thickness, false);
        }
        phase += len;
    }
}

void ImagePlot::dot(double u, double v, cv::Scalar color, int radius)
{
    const cv::Point2d p = to_canvas(u, v);
    cv::circle(canvas_, cv::Point(int(std::lround(p.x)), int(std::lround(p.y))), radius, color, cv::FILLED, cv::LINE_AA);
}

void ImagePlot::arrow(double u, double v, double du, double dv, cv::Scalar color, int thickness)
{
    const cv::Point2d a = to_canvas(u, v), b = to_canvas(u + du, v + dv);
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    if (!(len < 1e5)) return;
    if (len < 1.0) {
        cv::circle(canvas_, cv::Point(int(std::lround(a.x)), int(std::lround(a.y))), 0, color, 1);
        return;
    }
    const int shift = 4;
    cv::arrowedLine(canvas_, cv::Point(int(std::lround(a.x * 16)), int(std::lround(a.y * 16))),
                    cv::Point(int(std::lround(b.x * 16)), int(std::lround(b.y * 16))), color, thickness, cv::LINE_AA,
                    shift, std::min(0.4, 5.0 / len));
}

void ImagePlot::label(double u, double v, const std::string& s, cv::Scalar color, double font_scale)
{
    const cv::Point2d p = to_canvas(u, v);
    text(canvas_, s, cv::Point(int(p.x), int(p.y)), font_scale, color, 1);
}

void ImagePlot::fill(const cv::Mat& mask, cv::Scalar color, double alpha)
{
    if (mask.empty()) return;
    cv::Mat big;
    cv::resize(mask, big, canvas_.size(), 0, 0, cv::INTER_NEAREST);
    cv::Mat paint(canvas_.size(), canvas_.type(), color), mixed;
    cv::addWeighted(canvas_, 1.0 - alpha, paint, alpha, 0.0, mixed);
    mixed.copyTo(canvas_, big);
}

void ImagePlot::legend(const std::string& s, cv::Scalar color, bool dashed) { legend_.push_back({s, {color, dashed}}); }

void ImagePlot::note(const std::string& s) { notes_.push_back(s); }

void ImagePlot::colorbar(double lo, double hi, const std::string& label)
{
    colorbar_ = true;
    bar_lo_ = lo;
    bar_hi_ = hi;
    bar_label_ = label;
}

cv::Mat ImagePlot::render() const
{
    const int w = canvas_.cols, h = canvas_.rows;
    cv::Mat m(std::max(top_ + h + 20, top_ + 420), left_ + w + side_, CV_8UC3, cv::Scalar(255, 255, 255));
    canvas_.copyTo(m(cv::Rect(left_, top_, w, h)));
    cv::rectangle(m, cv::Rect(left_ - 1, top_ - 1, w + 2, h + 2), cv::Scalar(120, 120, 120), 1);
    text(m, title_, cv::Point(left_ + w / 2, 22), kTitleFont, kBlack, 1, 2);
    int x = left_ + w + 20, y = top_ + 10;
    for (const auto& it : legend_) {
        segment(m, cv::Point2d(x, y), cv::Point2d(x + 26, y), it.second.first, 2, it.second.second);
        text(m, it.first, cv::Point(x + 34, y), kTickFont, kBlack);
        y += 22;
    }
    if (!legend_.empty()) y += 10;
    for (const auto& n : notes_) {
        text(m, n, cv::Point(x, y), kTickFont, kBlack);
        y += 20;
    }
    if (colorbar_) {
        y += 12;
        text(m, bar_label_, cv::Point(x, y), kTickFont, kBlack);
        y += 14;
        const int bw = 22, bh = std::max(80, std::min(260, m.rows - y - 30));
        for (int i = 0; i < bh; ++i)
            cv::line(m, cv::Point(x, y + i), cv::Point(x + bw, y + i), ramp(1.0 - double(i) / (bh - 1)), 1);
        cv::rectangle(m, cv::Rect(x, y, bw + 1, bh), cv::Scalar(120, 120, 120), 1);
        double step;
        for (double v : nice_ticks(bar_lo_, bar_hi_, 5, &step)) {
            if (v < bar_lo_ - 1e-12 || v > bar_hi_ + 1e-12) continue;
            const int yy = y + int(std::lround((1.0 - (v - bar_lo_) / (bar_hi_ - bar_lo_)) * (bh - 1)));
            cv::line(m, cv::Point(x + bw, yy), cv::Point(x + bw + 5, yy), kBlack, 1);
            text(m, tick_label(v, step), cv::Point(x + bw + 9, yy), kTickFont, kBlack);
        }
    }
    return m;
}

}  // namespace plot
}  // namespace axcam
