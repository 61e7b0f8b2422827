// plot.hpp — a minimal chart layer on OpenCV drawing for the calibration
// report (report.hpp): line charts with one or two y axes, scatter points and
// vertical bars (Figure), and drawings over an image-sized canvas (ImagePlot).
// Retained mode: series are collected, axis ranges found, then everything is
// drawn at once by render() / save(). Colours are cv::Scalar in BGR order.
#pragma once

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "io/output_set.hpp"

namespace axcam {
namespace plot {

// A small palette that reads on white.
extern const cv::Scalar kBlue, kOrange, kGreen, kRed, kPurple, kGrey, kBlack;

// Colour for a value in [0, 1] on a blue - green - yellow - red ramp.
cv::Scalar ramp(double x);

// "Nice" tick values covering [lo, hi]: multiples of 1, 2 or 5 x 10^k, about
// `target` of them. step_out: the spacing.
std::vector<double> nice_ticks(double lo, double hi, int target = 6, double* step_out = nullptr);
// Tick label with as many decimals as the step needs.
std::string tick_label(double value, double step);
// A 1, 2 or 5 x 10^k value no larger than x (> 0).
double nice_floor(double x);

// Stages an 8-bit BGR image as a PNG file in outputs.
void save_png(OutputSet& outputs, const std::string& path, const cv::Mat& bgr);

class Figure {
public:
    Figure(int width, int height, std::string title);

    // Axis ranges: set explicitly, or (left unset) found from the data and
    // widened to whole ticks. y2: the right-hand axis, used by series with
    // right_axis = true.
    void x_axis(std::string label, double lo = NAN, double hi = NAN);
    void y_axis(std::string label, double lo = NAN, double hi = NAN);
    void y2_axis(std::string label, double lo = NAN, double hi = NAN);

    void line(const std::vector<double>& x, const std::vector<double>& y, cv::Scalar color,
              std::string legend = "", bool right_axis = false, int thickness = 2, bool dashed = false);
    void scatter(const std::vector<double>& x, const std::vector<double>& y, cv::Scalar color,
                 std::string legend = "", int radius = 3, bool right_axis = false);
    // Bars from y = 0 to heights[i], centred at x[i], `width` data units wide;
    // colors: one per bar, or empty (all `color`).
    void bars(const std::vector<double>& x, const std::vector<double>& heights, double width, cv::Scalar color,
              std::string legend = "", std::vector<cv::Scalar> colors = {});
    void vline(double x, cv::Scalar color, std::string legend = "", bool dashed = true);
    void hline(double y, cv::Scalar color, std::string legend = "", bool dashed = true, bool right_axis = false);
    // A line of text in the box under the legend (top right of the plot area).
    void note(std::string text);
    // X tick labels replaced by these (value, text) pairs.
    void x_ticks(std::vector<std::pair<double, std::string>> ticks);

    cv::Mat render() const;
    void save(OutputSet& outputs, const std::string& path) const { save_png(outputs, path, render()); }

private:
    struct Axis {
        std::string label;
        double lo = NAN, hi = NAN;
        bool used = false;
    };
    enum class Kind { Line, Scatter, Bars, VLine, HLine };
    struct Series {
        Kind kind;
        std::vector<double> x, y;
        cv::Scalar color;
        std::vector<cv::Scalar> colors;
        std::string legend;
        bool right = false, dashed = false;
        int size = 2;
        double width = 0;
    };
    struct Frame;
    void axis_range(const Axis& a, bool is_x, bool right, double& lo, double& hi) const;
    int draw_legend(cv::Mat& m, int left, int width) const;
    void draw_axes(cv::Mat& m, const Frame& f) const;
    void draw_series(cv::Mat& roi, const Frame& f, const Series& s) const;

    int width_, height_;
    std::string title_;
    Axis x_, y_, y2_;
    std::vector<Series> series_;
    std::vector<std::string> notes_;
    std::vector<std::pair<double, std::string>> x_ticks_;
};

// Drawing in image pixel coordinates on a canvas whose image area is the
// image scaled to about `target_width` px wide, with a title above and a
// legend / notes column on the right.
class ImagePlot {
public:
    ImagePlot(int image_width, int image_height, std::string title, int target_width = 1200);

    double scale() const { return scale_; }  // canvas px per image px
    cv::Point2d to_canvas(double u, double v) const;

    void polyline(const std::vector<cv::Point2d>& image_points, cv::Scalar color, int thickness = 2,
                  bool closed = true, bool dashed = false);
    void dot(double u, double v, cv::Scalar color, int radius = 2);
    // Arrow from (u, v) to (u + du, v + dv), both in image px.
    void arrow(double u, double v, double du, double dv, cv::Scalar color, int thickness = 1);
    // Text anchored at an image point (offset in canvas px).
    void label(double u, double v, const std::string& text, cv::Scalar color, double font_scale = 0.45);
    // Paints the image area where `mask` (any size: stretched over the whole
    // image; 8-bit, non-zero = on) is set, blending `alpha` of color.
    void fill(const cv::Mat& mask, cv::Scalar color, double alpha = 1.0);
    void legend(const std::string& text, cv::Scalar color, bool dashed = false);
    void note(const std::string& text);
    // A colour bar for plot::ramp from lo to hi in the side column.
    void colorbar(double lo, double hi, const std::string& label);

    cv::Mat render() const;
    void save(OutputSet& outputs, const std::string& path) const { save_png(outputs, path, render()); }

private:
    int image_width_, image_height_;
    double scale_;
    int left_, top_, side_;
    cv::Mat canvas_;
    std::string title_;
    std::vector<std::pair<std::string, std::pair<cv::Scalar, bool>>> legend_;
    std::vector<std::string> notes_;
    bool colorbar_ = false;
    double bar_lo_ = 0, bar_hi_ = 1;
    std::string bar_label_;
};

}  // namespace plot
}  // namespace axcam
