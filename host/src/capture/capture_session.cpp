// capture_session.cpp — the capture loop: edge, frames, checks, save, show.
#include "capture/capture_session.hpp"

#include <chrono>
#include <cmath>
#include <csignal>
#include <algorithm>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <thread>

#include <unistd.h>

#include "capture/coverage.hpp"
#include "core/rig.hpp"
#include "capture/gpio.hpp"
#include "capture/session_store.hpp"
#include "capture/sharpness.hpp"
#include "core/format.hpp"
#include "vision/board.hpp"
#include "vision/detect.hpp"

namespace axcam::capture {

std::atomic<bool> capture_interrupt{false};

namespace {

void on_signal(int) { capture_interrupt = true; }

// Messages scroll; the status block (the coverage bars) stays at the bottom,
// redrawn in place on a terminal and printed after each saved set otherwise.
class Console {
public:
    explicit Console(std::FILE* out) : out_(out), tty_(isatty(fileno(out))) {}
    void message(const std::string& text)
    {
        clear();
        std::fprintf(out_, "%s\n", text.c_str());
        draw();
    }
    void status(const std::string& block, bool important)
    {
        if (!tty_ && !important) return;
        clear();
        block_ = block;
        draw();
        if (!tty_) block_.clear();  // printed once; nothing to redraw
    }
    bool terminal() const { return tty_; }
    void finish()
    {
        if (tty_) block_.clear();
        lines_ = 0;
        std::fflush(out_);
    }

private:
    void clear()
    {
        if (tty_ && lines_ > 0) std::fprintf(out_, "\033[%dF\033[J", lines_);
        lines_ = 0;
    }
    void draw()
    {
        if (block_.empty()) return;
        std::fprintf(out_, "%s", block_.c_str());
        if (block_.back() != '\n') std::fputc('\n', out_);
        lines_ = 0;
        for (char c : block_) lines_ += c == '\n';
        if (block_.back() != '\n') ++lines_;
        std::fflush(out_);
    }
    std::FILE* out_;
    bool tty_;
    std::string block_;
    int lines_ = 0;
};

// Mean displacement of the corners two views share (matched by chart
// position); infinity when they share fewer than four.
double mean_move(const std::vector<Corner>& a, const std::vector<Corner>& b)
{
    std::map<std::pair<long, long>, const Corner*> index;
    for (const Corner& c : b) index[{std::lround(c.X * 1e6), std::lround(c.Y * 1e6)}] = &c;
    double sum = 0;
    int n = 0;
    for (const Corner& c : a) {
        auto it = index.find({std::lround(c.X * 1e6), std::lround(c.Y * 1e6)});
        if (it == index.end()) continue;
        sum += std::hypot(c.u - it->second->u, c.v - it->second->v);
        ++n;
    }
    return n < 4 ? INFINITY : sum / n;
}

enum class Mode { free_running, trigger, strobe, button };

struct Camera {
    Coverage coverage;
    std::vector<std::vector<Corner>> saved;  // corners of its saved views (novelty check)
    int misses = 0;                          // consecutive edges without a frame
};

class Session {
public:
    Session(const CaptureOptions& o, const V4l2Io& io, std::FILE* out)
        : o_(o), console_(out), board_(o.board.empty() ? BoardSpec{} : parse_board(o.board)),
          rig_(o.devices, o.camera, io, [this](const std::string& m) { console_.message(m); })
    {
        if (!o.trigger.empty()) {
            mode_ = Mode::trigger;
            trigger_ = std::make_unique<GpioOutput>(parse_gpio_line(o.trigger));
        } else if (!o.strobe.empty()) {
            mode_ = Mode::strobe;
            edges_ = std::make_unique<GpioEdgeInput>(parse_gpio_line(o.strobe, "--strobe"), GpioEdgeInput::Edge::rising);
        } else if (!o.button.empty()) {
            mode_ = Mode::button;
            edges_ = std::make_unique<GpioEdgeInput>(parse_gpio_line(o.button, "--button"), GpioEdgeInput::Edge::both);
        }
        std::vector<SessionCamera> cams;
        for (size_t k = 0; k < rig_.size(); ++k) cams.push_back(rig_.description(k));
        const std::string sync = mode_ == Mode::trigger ? "trigger " + o.trigger
                                 : mode_ == Mode::strobe ? "strobe " + o.strobe
                                 : mode_ == Mode::button ? "button " + o.button
                                                         : "";
        store_ = std::make_unique<SessionStore>(o.dir, o.resume, o.board, cams, sync);
        for (size_t k = 0; k < rig_.size(); ++k) {
            CoverageOptions co = default_coverage_options(int(cams[k].width), int(cams[k].height));
            if (o.circle_radius_px > 0) co.circle_radius = o.circle_radius_px;
            cameras_.push_back({Coverage(int(cams[k].width), int(cams[k].height), co), {}, 0});
        }
        std::map<int, std::vector<int>> cameras_of_set;
        for (const SavedFrame& f : store_->frames()) {  // a resumed session's coverage
            if (f.camera < 0 || size_t(f.camera) >= cameras_.size()) continue;
            cameras_[size_t(f.camera)].coverage.add(f.corners);
            cameras_[size_t(f.camera)].saved.push_back(f.corners);
            cameras_of_set[f.set].push_back(f.camera);
            hand_to_advice(f.camera, f.corners);
        }
        neighbours_ = ring_neighbours(int(cameras_.size()));
        shared_.assign(neighbours_.size(), 0);
        for (const auto& set : cameras_of_set) count_shared(set.second);
        if (o.resume && store_->sets())
            console_.message("resuming " + o.dir + ": " + std::to_string(store_->sets()) + " sets saved before");
        if (mode_ == Mode::free_running && rig_.size() > 1)
            console_.message("note: free-running cameras are not exposed together: a set's frames may be up to a "
                             "frame period apart (use --trigger or --strobe for a rig)");
    }

    CaptureResult run()
    {
        CaptureResult r;
        try {
            rig_.start();
            loop(r);
        } catch (const CameraError& e) {
            r.exit_code = 1;
            r.stopped_by = e.what();
            console_.message(std::string("capture stopped: ") + e.what());
        } catch (const std::runtime_error& e) {  // a frame that could not be saved (disk full, ...)
            r.exit_code = 1;
            r.stopped_by = e.what();
            console_.message(std::string("capture stopped: ") + e.what());
        }
        rig_.stop();
        r.sets_total = store_->sets();
        summary(r);
        return r;
    }

private:
    void loop(CaptureResult& r)
    {
        const int64_t period_ns = mode_ == Mode::trigger ? int64_t(1e9 / o_.trigger_rate_hz) : 0;
        int64_t next_pulse = monotonic_now_ns();
        show_status(true);
        while (!capture_interrupt) {
            if (o_.max_sets && r.sets_saved >= o_.max_sets) {
                r.stopped_by = "reached --max-sets";
                break;
            }
            if (o_.max_attempts && r.attempts >= o_.max_attempts) {
                r.stopped_by = "reached --max-attempts";
                break;
            }
            std::optional<int64_t> edge = next_edge(next_pulse, period_ns);
            if (!edge) continue;  // no edge yet (strobe or button): look at the stop conditions again
            ++r.attempts;
            const bool synced = mode_ == Mode::trigger || mode_ == Mode::strobe;
            // Frames stamped a little before the edge still belong to it
            // (driver stamping and clock reading differ by microseconds).
            const int64_t slack = synced ? 1000000 : 0;
            const FrameSet set = rig_.collect(*edge, slack, *edge + int64_t(o_.frame_timeout_ms) * 1000000,
                                              [] { return !capture_interrupt; });
            if (capture_interrupt) break;
            check_missing(set);
            if (synced && set.frames.size() > 1 && set.spread_ms > tolerance_ms()) {
                console_.message("set skipped: the frames are " + fmt("%.1f", set.spread_ms) +
                                 " ms apart (more than " + fmt("%.1f", tolerance_ms()) + " ms)");
                continue;
            }
            if (process(set, r)) {
                ++r.sets_saved;
                show_status(true);
            } else if (new_advice()) {
                show_status(false);
            }
            r.enough = all_enough();
            if (r.enough && !announced_) {
                announced_ = true;
                console_.message("enough data: every camera's coverage is full (go on for more, or stop with Ctrl-C)");
            }
            if (r.enough && o_.stop_when_enough) {
                r.stopped_by = "enough data";
                break;
            }
        }
        if (capture_interrupt) {
            r.interrupted = true;
            r.exit_code = 130;
            r.stopped_by = "interrupted";
        }
    }

    // The time the next set's exposure starts: our pulse, an input edge, or
    // now when free running. Empty while waiting for an input edge.
    std::optional<int64_t> next_edge(int64_t& next_pulse, int64_t period_ns)
    {
        switch (mode_) {
        case Mode::trigger: {
            const int64_t wait = next_pulse - monotonic_now_ns();
            if (wait > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(wait));
            const int64_t edge = trigger_->pulse(o_.trigger_width_us);
            next_pulse = edge + period_ns;
            return edge;
        }
        case Mode::strobe:
        case Mode::button: {
            GpioEdge e;
            if (mode_ == Mode::strobe && !waiting_) {
                // Edges and frames that came while the last set was processed
                // are stale (and their frames may have found no free buffer):
                // start afresh with the next edge.
                while (edges_->wait(0, e)) {
                }
                rig_.flush();
                waiting_ = true;
            }
            if (!edges_->wait(100, e)) return std::nullopt;
            waiting_ = false;
            if (mode_ == Mode::button) {  // one press: one set (contacts bounce)
                if (e.timestamp_ns - last_press_ns_ < 200000000) return std::nullopt;
                last_press_ns_ = e.timestamp_ns;
            }
            return e.timestamp_ns;
        }
        case Mode::free_running: break;
        }
        return monotonic_now_ns();
    }

    double tolerance_ms() const
    {
        if (o_.sync_tolerance_ms >= 0) return o_.sync_tolerance_ms;
        return 5.0;  // hardware-triggered exposures start within microseconds; stamping adds a little
    }

    void check_missing(const FrameSet& set)
    {
        std::vector<bool> got(cameras_.size(), false);
        for (const RigFrame& f : set.frames) got[size_t(f.camera)] = true;
        for (const std::string& m : set.missing) console_.message(m);
        for (size_t k = 0; k < cameras_.size(); ++k) {
            cameras_[k].misses = got[k] ? 0 : cameras_[k].misses + 1;
            if (cameras_[k].misses >= 3)
                throw CameraError("camera " + std::to_string(k) + " (" + rig_.camera(k).path() +
                                      ") delivered no frame for 3 " +
                                      (mode_ == Mode::free_running ? "attempts" : "trigger edges") + " of " +
                                      std::to_string(o_.frame_timeout_ms) +
                                      " ms each (stalled, or the trigger is not wired: docs/capture.md)",
                                  ETIMEDOUT);
        }
    }

    // Detection, sharpness and novelty per frame; saves the frames kept.
    bool process(const FrameSet& set, CaptureResult& r)
    {
        std::vector<FrameToSave> keep;
        std::string line = "set " + std::to_string(r.attempts) + ":";
        for (const RigFrame& f : set.frames) {
            Camera& cam = cameras_[size_t(f.camera)];
            FrameToSave s;
            s.camera = f.camera;
            s.sequence = f.sequence;
            s.timestamp_ns = f.timestamp_ns;
            s.trigger_ns = mode_ == Mode::free_running ? 0 : set.edge_ns;
            std::string verdict = "kept";
            const bool kept = !o_.detect || accept(f, cam, s, verdict);
            line += "  cam" + std::to_string(f.camera) + " " + verdict;
            if (!kept) continue;
            s.grey = f.grey;
            keep.push_back(std::move(s));
        }
        if (keep.empty()) {
            console_.message(line);
            return false;
        }
        const int number = store_->save(keep);
        std::vector<int> saw;
        for (const FrameToSave& s : keep) {
            cameras_[size_t(s.camera)].coverage.add(s.corners);
            cameras_[size_t(s.camera)].saved.push_back(s.corners);
            saw.push_back(s.camera);
            hand_to_advice(s.camera, s.corners);
        }
        count_shared(saw);
        console_.message(line + "  -> saved as set " + std::to_string(number));
        return true;
    }

    // A frame is kept when the chart is found, sharp, and not where a saved
    // view already has it (ROS camera_calibration keeps only novel views too).
    bool accept(const RigFrame& f, const Camera& cam, FrameToSave& s, std::string& verdict) const
    {
        std::string reason;
        if (!detect_view(f.grey, board_, DetectOptions{}, s.corners, reason)) {
            verdict = "no chart (" + reason + ")";
            s.corners.clear();
            return false;
        }
        const std::string n = std::to_string(s.corners.size()) + " corners, ";
        s.edge_width_px = chart_edge_width(f.grey, s.corners);
        const double limit = o_.max_edge_width_px > 0 ? o_.max_edge_width_px : kMaxEdgeWidthPx;
        if (!(s.edge_width_px <= limit)) {
            verdict = n + "blurred (edges " + fmt("%.1f", s.edge_width_px) + " px wide, limit " + fmt("%.1f", limit) + ")";
            return false;
        }
        double move = INFINITY;
        for (const auto& v : cam.saved) move = std::min(move, mean_move(s.corners, v));
        if (move < o_.min_move_px) {
            verdict = n + "too close to a saved view (moved " + fmt("%.0f", move) + " px)";
            return false;
        }
        verdict = n + "edges " + fmt("%.1f", s.edge_width_px) + " px: kept";
        return true;
    }

    // A rig is calibrated from the sets neighbouring cameras saw together
    // (docs/rig.md): count them per pair of the ring.
    void count_shared(const std::vector<int>& cameras)
    {
        auto saw = [&](int k) { return std::find(cameras.begin(), cameras.end(), k) != cameras.end(); };
        for (size_t i = 0; i < neighbours_.size(); ++i)
            if (saw(neighbours_[i][0]) && saw(neighbours_[i][1])) ++shared_[i];
    }

    // "sets seen by both neighbours: 0-1 12, 1-2 9, 2-0 4"
    std::string shared_line() const
    {
        std::string line = "sets seen by both neighbours:";
        for (size_t i = 0; i < neighbours_.size(); ++i)
            line += (i ? ", " : " ") + std::to_string(neighbours_[i][0]) + "-" + std::to_string(neighbours_[i][1]) +
                    " " + std::to_string(shared_[i]);
        return line;
    }

    bool all_enough() const
    {
        for (const Camera& c : cameras_)
            if (!c.coverage.progress().enough) return false;
        return true;
    }

    // The capture advice (core/live_advice.hpp): saved views go to it, and a
    // newer advice than the one shown redraws the status.
    void hand_to_advice(int camera, const std::vector<Corner>& corners)
    {
        if (!o_.advice || camera < 0 || size_t(camera) >= rig_.size() || corners.empty()) return;
        const SessionCamera c = rig_.description(size_t(camera));
        o_.advice->add_view(camera, int(c.width), int(c.height), corners);
    }
    bool new_advice()
    {
        LiveAdvice advice;
        for (size_t k = 0; o_.advice && k < cameras_.size(); ++k)
            if (o_.advice->latest(int(k), &advice) && advice.views != advice_shown_[k]) return true;
        return false;
    }

    // A terminal gets the bars, redrawn in place; a log gets one line per
    // camera after each saved set.
    void show_status(bool important)
    {
        std::string block;
        for (size_t k = 0; k < cameras_.size(); ++k) {
            const CoverageProgress p = cameras_[k].coverage.progress();
            const std::string head = "camera " + std::to_string(k) + (p.enough ? " [enough data]" : "");
            if (console_.terminal())
                block += head + "\n" + format_bars(p, 20);
            else
                block += head + ": " + format_line(p);
            if (block.back() != '\n') block += '\n';
            LiveAdvice advice;
            // a log gets each advice once; a terminal keeps it under the bars
            if (o_.advice && o_.advice->latest(int(k), &advice) &&
                (console_.terminal() || advice.views != advice_shown_[k])) {
                block += format_advice(advice, console_.terminal());
                if (block.back() != '\n') block += '\n';
                advice_shown_[k] = advice.views;
            }
        }
        if (!neighbours_.empty()) block += shared_line() + "\n";
        console_.status(block, important);
    }

    void summary(const CaptureResult& r)
    {
        console_.finish();
        console_.message(std::to_string(r.sets_saved) + " set(s) saved in this run, " + std::to_string(r.sets_total) +
                         " in " + o_.dir + (r.stopped_by.empty() ? "" : " (" + r.stopped_by + ")"));
        if (r.exit_code != 0 && r.exit_code != 130 && r.sets_total)
            console_.message("every set reported saved is intact; continue with: axcam capture ... -o " + o_.dir +
                             " --resume");
        for (size_t k = 0; k < cameras_.size(); ++k)
            console_.message("calibrate camera " + std::to_string(k) + ": axcam calibrate " +
                             store_->observations_path(int(k)) + " --model noncentral -o " + o_.dir + "/cam" +
                             std::to_string(k) + ".axc");
        if (cameras_.size() > 1) {
            console_.message(shared_line());
            std::string files;
            for (size_t k = 0; k < cameras_.size(); ++k) files += " " + store_->observations_path(int(k));
            console_.message("calibrate the cameras together: axcam calibrate --rig" + files + " -o " + o_.dir + "/rig");
        }
    }

    const CaptureOptions& o_;
    Console console_;
    BoardSpec board_;
    Rig rig_;
    Mode mode_ = Mode::free_running;
    std::unique_ptr<GpioOutput> trigger_;
    std::unique_ptr<GpioEdgeInput> edges_;
    std::unique_ptr<SessionStore> store_;
    std::vector<Camera> cameras_;
    std::vector<CameraPair> neighbours_;  // the ring's pairs (none for one camera)
    std::vector<int> shared_;             // sets saved by both cameras of each pair
    int64_t last_press_ns_ = INT64_MIN / 2;
    bool announced_ = false;
    std::map<size_t, int> advice_shown_;  // views behind the advice last shown, per camera
    bool waiting_ = false;  // strobe: stale edges dropped, waiting for a new one
};

}  // namespace

void install_interrupt_handler()
{
    struct sigaction sa{};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;  // no SA_RESTART: a blocking call returns EINTR and the loop sees the flag
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
}

CaptureResult run_capture(const CaptureOptions& options, const V4l2Io& io, std::FILE* out)
{
    if (options.dir.empty()) throw std::invalid_argument("capture: -o DIR (the session folder) is required");
    if (options.board.empty() && options.detect) throw std::invalid_argument("capture: --board SPEC is required");
    const CaptureOptions& o = options;
    if (!o.trigger.empty() + !o.strobe.empty() + !o.button.empty() > 1)
        throw std::invalid_argument("capture: give at most one of --trigger, --strobe, --button");
    if (!o.trigger.empty()) parse_gpio_line(o.trigger, "--trigger");  // malformed: before any device is opened
    if (!o.strobe.empty()) parse_gpio_line(o.strobe, "--strobe");
    if (!o.button.empty()) parse_gpio_line(o.button, "--button");
    if (!o.trigger.empty()) {
        if (!(o.trigger_rate_hz > 0 && o.trigger_rate_hz <= 1000))
            throw std::invalid_argument("capture: --trigger-rate must be in (0, 1000] Hz");
        if (o.trigger_width_us <= 0 || o.trigger_width_us * 1e-6 >= 1 / o.trigger_rate_hz)
            throw std::invalid_argument("capture: --trigger-width must be positive and shorter than the period");
    }
    if (!(o.min_move_px >= 0) || !(o.max_edge_width_px >= 0) || o.frame_timeout_ms <= 0)
        throw std::invalid_argument("capture: --min-move and --max-blur must be >= 0, --timeout-ms > 0");
    Session s(options, io, out);
    return s.run();
}

}  // namespace axcam::capture
