// render_chart.cpp — see render_chart.hpp and docs/rendering.md.
#include "sim/render_chart.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <future>
#include <stdexcept>

#include <opencv2/aruco/charuco.hpp>

#include "sim/render_raster.hpp"

namespace axcam {

namespace {

// Grey levels of the scene before vignetting and noise.
constexpr double kBlack = 25, kWhite = 225;  // printed squares and paper
constexpr double kBack = 170;                // the back of the chart (blank)
constexpr double kGrey = 120;                // background mid-grey

// Value noise in 3-D, in [0, 1]: hashed lattice values, smoothstep-trilinear.
double lattice(long i, long j, long k)
{
    uint32_t h = uint32_t(i) * 73856093u ^ uint32_t(j) * 19349663u ^ uint32_t(k) * 83492791u;
    h = (h ^ (h >> 16)) * 0x7feb352du;
    h = (h ^ (h >> 15)) * 0x846ca68bu;
    h ^= h >> 16;
    return double(h) * 0x1p-32;
}

double value_noise(double x, double y, double z)
{
    const double fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
    const long i = long(fx), j = long(fy), k = long(fz);
    auto smooth = [](double t) { return t * t * (3 - 2 * t); };
    const double a = smooth(x - fx), b = smooth(y - fy), c = smooth(z - fz);
    double v[2][2][2];
    for (int di = 0; di < 2; ++di)
        for (int dj = 0; dj < 2; ++dj)
            for (int dk = 0; dk < 2; ++dk) v[di][dj][dk] = lattice(i + di, j + dj, k + dk);
    auto lerp = [](double p, double q, double t) { return p + (q - p) * t; };
    const double x00 = lerp(v[0][0][0], v[1][0][0], a), x10 = lerp(v[0][1][0], v[1][1][0], a);
    const double x01 = lerp(v[0][0][1], v[1][0][1], a), x11 = lerp(v[0][1][1], v[1][1][1], a);
    return lerp(lerp(x00, x10, b), lerp(x01, x11, b), c);
}

// The background, far away, fixed to the chart: a function of the direction
// (chart frame, unit) — mid-grey with blotches of +-14 levels whose edges are
// sharp (so the board edge is not the only edge) and a faint smooth shading.
double background(const double d[3])
{
    const double n1 = value_noise(3.0 * d[0] + 11.3, 3.0 * d[1] - 7.1, 3.0 * d[2] + 2.9);
    const double n2 = value_noise(14.0 * d[0] - 3.7, 14.0 * d[1] + 5.3, 14.0 * d[2] - 1.3);
    const double patch = n1 > 0.58 ? 14 : (n1 < 0.42 ? -14 : 0);
    return kGrey + patch + 10 * (n2 - 0.5);
}

void check_options(const ChartRenderOptions& o)
{
    check_image_formation(o);
    if (!(o.margin_squares >= 0) || o.margin_squares > 100)
        throw std::invalid_argument("render: margin must be 0..100 squares");
}

// AprilGrid: every tag's 10 x 10 bits as printed (board.hpp), row-major from
// the tag's top-left, 0 black: OpenCV's drawn 36h11 marker with a border of 2
// bits, turned by a half turn (as Kalibr prints it).
std::vector<uint8_t> aprilgrid_bits(const BoardSpec& board)
{
    if (!(board.spacing > 0 && board.spacing <= 1) || board.cols % 2 || board.rows % 2 ||
        board.cols * board.rows / 4 > kAprilTags36h11)
        throw std::invalid_argument("render: bad AprilGrid");
    const cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_APRILTAG_36h11);
    const int tags_c = board.cols / 2, tags_r = board.rows / 2;
    std::vector<uint8_t> bits(size_t(tags_c) * tags_r * 100);
    for (int r = 0; r < tags_r; ++r)
        for (int c = 0; c < tags_c; ++c) {
            cv::Mat tag;
            cv::aruco::drawMarker(dict, board.tag_id(c, r), 10, tag, 2);
            cv::rotate(tag, tag, cv::ROTATE_180);
            uint8_t* out = &bits[size_t(r * tags_c + c) * 100];
            for (int y = 0; y < 10; ++y)
                for (int x = 0; x < 10; ++x) out[y * 10 + x] = tag.at<uint8_t>(y, x) > 127;
        }
    return bits;
}

}  // namespace

// ---- the renderer -----------------------------------------------------------------

struct ChartRenderer::Impl {
    PixelRays rays;  // the camera and its pixel-centre rays
    BoardSpec board;
    // ChArUco: OpenCV's drawn board, texel_per_square px per square, row 0 at chart Y = -square.
    cv::Mat charuco;
    int texel_per_square = 0;
    // AprilGrid: each tag's 10 x 10 bits (border included) as printed, 0 black;
    // tag (c, r) from the top-left at [(r * cols / 2 + c) * 100].
    std::vector<uint8_t> tag_bits;

    Impl(const ChartCamera& camera, const BoardSpec& b, int threads) : rays(camera, threads), board(b) {}

    // Grey level of the printed chart at chart (X, Y), or -1 off the paper.
    double chart_level(double X, double Y, double margin) const
    {
        if (board.kind == BoardSpec::AprilGrid) return aprilgrid_level(X, Y, margin);
        const double s = board.square_m;
        const double lo = -s * (1 + margin);
        if (X < lo || Y < lo || X > board.cols * s + s * margin || Y > board.rows * s + s * margin) return -1;
        // squares: column ix = 0..cols, row iy = 0..rows; square (0, 0) spans chart [-s, 0)^2
        const double gx = X / s + 1, gy = Y / s + 1;
        if (gx < 0 || gy < 0 || gx >= board.cols + 1 || gy >= board.rows + 1) return kWhite;  // the margin
        if (board.kind == BoardSpec::Checkerboard) {
            const long ix = long(std::floor(gx)), iy = long(std::floor(gy));
            return ((ix + iy) & 1) ? kWhite : kBlack;  // the top-left square is black
        }
        const int tx = std::min(charuco.cols - 1, int(gx * texel_per_square));
        const int ty = std::min(charuco.rows - 1, int(gy * texel_per_square));
        return kBlack + (kWhite - kBlack) * charuco.at<uint8_t>(ty, tx) / 255.0;
    }

    // AprilGrid (board.hpp): tags of edge t at pitch (1 + spacing) t from the
    // chart origin; where a column of gaps crosses a row of gaps (the outer
    // ones included) a black square; the paper reaches `margin` tags further.
    double aprilgrid_level(double X, double Y, double margin) const
    {
        const double t = board.square_m, gap = board.spacing * t, pitch = t + gap;
        const int tags_c = board.cols / 2, tags_r = board.rows / 2;
        const double lo = -gap - margin * t;
        const double hi_x = tags_c * pitch + margin * t, hi_y = tags_r * pitch + margin * t;
        if (X < lo || Y < lo || X > hi_x || Y > hi_y) return -1;
        const double fc = std::floor(X / pitch), fr = std::floor(Y / pitch);
        const double x = X - fc * pitch, y = Y - fr * pitch;  // within the cell [0, pitch)^2
        const long c = long(fc), r = long(fr);
        if (c < -1 || r < -1 || c >= tags_c || r >= tags_r) return kWhite;
        if (x >= t && y >= t) return kBlack;  // a gap crossing
        if (x >= t || y >= t || c < 0 || r < 0) return kWhite;
        const int bx = std::min(9, int(x / t * 10)), by = std::min(9, int(y / t * 10));
        return tag_bits[size_t(r * tags_c + c) * 100 + size_t(by) * 10 + size_t(bx)] ? kWhite : kBlack;
    }

    // Grey level seen along a camera-frame ray; *hit (optional) receives the
    // chart point where the ray meets the front of the paper, else NaN.
    double shade(const double o[3], const double d[3], const double Rt[9], const double t[3], double margin,
                 float hit[2] = nullptr) const
    {
        if (hit) hit[0] = hit[1] = NAN;
        double oc[3], dc[3];
        const double q[3] = {o[0] - t[0], o[1] - t[1], o[2] - t[2]};
        for (int i = 0; i < 3; ++i) {
            oc[i] = Rt[3 * i] * q[0] + Rt[3 * i + 1] * q[1] + Rt[3 * i + 2] * q[2];
            dc[i] = Rt[3 * i] * d[0] + Rt[3 * i + 1] * d[1] + Rt[3 * i + 2] * d[2];
        }
        if (dc[2] != 0) {
            const double s = -oc[2] / dc[2];
            if (s > 0) {
                const double X = oc[0] + s * dc[0], Y = oc[1] + s * dc[1];
                const double level = chart_level(X, Y, margin);
                if (level >= 0 && oc[2] < 0 && hit) {
                    hit[0] = float(X);
                    hit[1] = float(Y);
                }
                if (level >= 0) return oc[2] < 0 ? level : kBack;  // the front faces chart -Z
            }
        }
        const double n = std::sqrt(dc[0] * dc[0] + dc[1] * dc[1] + dc[2] * dc[2]);
        const double u[3] = {dc[0] / n, dc[1] / n, dc[2] / n};
        return background(u);
    }
};

ChartRenderer::ChartRenderer(const ChartCamera& camera, const BoardSpec& board, int threads)
    : impl_(new Impl(camera, board, threads))
{
    Impl& m = *impl_;
    if (board.cols < 2 || board.rows < 2 || !(board.square_m > 0) || !std::isfinite(board.square_m))
        throw std::invalid_argument("render: bad board");
    if (board.kind == BoardSpec::AprilGrid) m.tag_bits = aprilgrid_bits(board);
    if (board.kind == BoardSpec::Charuco) {
        const int dict = aruco_dictionary_id(board.dictionary);
        if (dict < 0) throw std::invalid_argument("render: unknown dictionary " + board.dictionary);
        if (!(board.marker_m > 0 && board.marker_m < board.square_m))
            throw std::invalid_argument("render: marker must be smaller than the square");
        const cv::Ptr<cv::aruco::Dictionary> dictionary = cv::aruco::getPredefinedDictionary(dict);
        const cv::Ptr<cv::aruco::CharucoBoard> cb = cv::aruco::CharucoBoard::create(
            board.cols + 1, board.rows + 1, float(board.square_m), float(board.marker_m), dictionary);
        // Texels per square: a whole number of texels per marker bit where the
        // ratio allows, at least 60 (nearest-neighbour lookup; supersampling
        // anti-aliases).
        const int bits = dictionary->markerSize + 2;
        const double ratio = board.marker_m / board.square_m;
        int best = 100;
        double best_err = 1e9;
        for (int p = 60; p <= 160; ++p) {
            const double bit_px = p * ratio / bits, margin_px = p * (1 - ratio) / 2;
            const double err = std::fabs(bit_px - std::round(bit_px)) + std::fabs(margin_px - std::round(margin_px));
            if (err < best_err - 1e-9) {
                best_err = err;
                best = p;
            }
        }
        m.texel_per_square = best;
        // Limit the texture to a sensible size for huge boards.
        while (m.texel_per_square > 20 &&
               double(m.texel_per_square) * m.texel_per_square * (board.cols + 1) * (board.rows + 1) > 64e6)
            m.texel_per_square /= 2;
        cb->draw(cv::Size((board.cols + 1) * m.texel_per_square, (board.rows + 1) * m.texel_per_square), m.charuco,
                 0, 1);
        if (m.charuco.type() != CV_8UC1) throw std::runtime_error("render: unexpected ChArUco image type");
    }
}

ChartRenderer::~ChartRenderer() = default;

const ChartCamera& ChartRenderer::camera() const { return impl_->rays.camera; }

Image ChartRenderer::render(const Pose& pose, const ChartRenderOptions& o) const
{
    check_options(o);
    const Impl& m = *impl_;
    const uint32_t W = m.rays.camera.width, H = m.rays.camera.height;
    const size_t n = size_t(W) * H;
    double Rt[9];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) Rt[3 * i + j] = pose.R[3 * j + i];
    const double* t = pose.t.data();
    check_pose(pose);

    // 1. one sample at each pixel centre (NaN where the camera sees nothing)
    // and the chart point it sees (NaN off the paper's front)
    std::vector<float> centre(n), hits(2 * n);
    parallel_rows(H, m.rays.threads, [&](uint32_t y0, uint32_t y1) {
        for (size_t i = size_t(y0) * W; i < size_t(y1) * W; ++i) {
            if (!m.rays.valid[i]) {
                centre[i] = hits[2 * i] = hits[2 * i + 1] = NAN;
                continue;
            }
            double oo[3], dd[3];
            m.rays.at(i, oo, dd);
            centre[i] = float(m.shade(oo, dd, Rt, t, o.margin_squares, &hits[2 * i]));
        }
    });
    // A supersample between four pixel centres that all see the paper's
    // front: its chart point interpolated between theirs, else its own ray.
    auto sample = [&](double px, double py) {
        double XY[2], oo[3], dd[3];
        if (interpolate_hits(hits, W, H, px, py, XY)) return m.chart_level(XY[0], XY[1], o.margin_squares);
        // samples the camera does not see count as black: the rim is anti-aliased too
        return m.rays.interpolated(px, py, oo, dd) ? m.shade(oo, dd, Rt, t, o.margin_squares) : 0.0;
    };

    // 2. the mean over the pixel's area, 3. optical blur, 4. vignetting,
    // 5. noise, 8 bits (render_raster.hpp)
    return finish_grey(supersample(W, H, centre, o.supersampling, m.rays.threads, sample), m.rays.camera, o, m.rays.threads);
}

// ---- conveniences ----------------------------------------------------------------

Image render_chart_view(const ChartCamera& camera, const Pose& pose, const BoardSpec& board,
                        const ChartRenderOptions& options)
{
    check_options(options);
    return ChartRenderer(camera, board).render(pose, options);
}

Image render_chart_view(const PixelRay& camera, uint32_t width, uint32_t height, const Pose& pose,
                        const BoardSpec& board, const ChartRenderOptions& options, double vignetting_radius_px,
                        double cx, double cy)
{
    ChartCamera c;
    c.ray = camera;
    c.width = width;
    c.height = height;
    c.cx = cx;
    c.cy = cy;
    c.vignetting_radius_px = vignetting_radius_px;
    return render_chart_view(c, pose, board, options);
}

void render_session(const SynthResult& session, const BoardSpec& board, const ChartRenderOptions& options,
                    const std::string& dir, std::vector<std::string>* written, bool heldout)
{
    OutputSet outputs;
    render_session(session, board, options, dir, outputs, written, heldout);
    outputs.commit();
}

void render_session(const SynthResult& session, const BoardSpec& board, const ChartRenderOptions& options,
                    const std::string& dir, OutputSet& outputs, std::vector<std::string>* written, bool heldout)
{
    check_options(options);
    const Truth& truth = session.truth;
    struct Job {
        std::string name;
        const Pose* pose;
    };
    std::vector<Job> jobs;
    for (size_t k = 0; k < truth.poses.size(); ++k) jobs.push_back({view_file_name(session, k), &truth.poses[k]});
    if (heldout)
        for (const HeldOutView& h : truth.heldout_views) jobs.push_back({h.name, &h.pose});
    for (const Job& j : jobs) check_view_file_name(j.name);

    const std::filesystem::path images = std::filesystem::path(dir) / "images";  // made by the first image staged

    const auto start = std::chrono::steady_clock::now();
    const ChartRenderer renderer(chart_camera(truth.lens), board);
    // each PNG is compressed and written while the next view renders
    std::future<void> writing;
    auto finish = [&] {
        if (writing.valid()) writing.get();  // rethrows a write error
    };
    try {
        for (size_t k = 0; k < jobs.size(); ++k) {
            ChartRenderOptions o = options;
            o.seed = options.seed ^ uint64_t(k);
            auto img = std::make_shared<Image>(renderer.render(*jobs[k].pose, o));
            finish();
            const std::string path = (images / (jobs[k].name + ".png")).string();
            if (written) written->push_back(path);
            const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            std::fprintf(stderr, "render: %zu/%zu %s (%.1f s)\n", k + 1, jobs.size(), path.c_str(), s);
            writing = std::async(std::launch::async, [img, path, &outputs] { write_png(outputs, path, *img); });
        }
        finish();
    } catch (...) {
        if (writing.valid()) writing.wait();
        throw;
    }
}

}  // namespace axcam
