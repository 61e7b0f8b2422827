// live_advice.cpp — see live_advice.hpp.
#include "calib/live_advice.hpp"

#include <chrono>
#include <cmath>

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "calib/calibrate.hpp"

namespace axcam {

CalibrationOptions LiveAdviceOptions::quick_model()
{
    CalibrationOptions o;
    o.model = ModelKind::noncentral;
    o.dist_params = 6;
    o.shift_params = 2;
    o.sensor = SensorKind::affine;
    return o;
}

LiveAdvice to_live(const CaptureAdvice& a, int views)
{
    LiveAdvice l;
    l.views = views;
    l.uncertainty_px = a.current_px;
    l.near_flag = a.near_flag;
    l.near_ratio = a.near_ratio;
    l.cells_x = a.cells_x;
    l.cells_y = a.cells_y;
    for (const AdviceCell& c : a.cells) l.reduction.push_back(c.in_field ? c.reduction : NAN);
    for (const ViewSuggestion& s : a.suggestions) l.suggestions.push_back(s.text);
    return l;
}

BackgroundAdvice::BackgroundAdvice(LiveAdviceOptions options) : options_(std::move(options))
{
    worker_ = std::thread([this] { run(); });
}

BackgroundAdvice::~BackgroundAdvice()
{
    {
        std::lock_guard<std::mutex> lock(mutex_);
        stop_ = true;
    }
    wake_.notify_all();
    worker_.join();
}

void BackgroundAdvice::add_view(int camera, int width, int height, const std::vector<Corner>& corners)
{
    {
        std::lock_guard<std::mutex> lock(mutex_);
        Observations& obs = cameras_[camera].obs;
        obs.image_width = width;
        obs.image_height = height;
        obs.views.push_back({"view" + std::to_string(obs.views.size()), corners});
    }
    wake_.notify_all();
}

bool BackgroundAdvice::latest(int camera, LiveAdvice* out)
{
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = cameras_.find(camera);
    if (it == cameras_.end() || !it->second.has_advice) return false;
    *out = it->second.advice;
    return true;
}

bool BackgroundAdvice::pending() const
{
    for (const auto& [k, c] : cameras_)
        if ((int)c.obs.views.size() >= options_.min_views && (int)c.obs.views.size() != c.advised_views) return true;
    return false;
}

bool BackgroundAdvice::wait_idle(double timeout_s)
{
    std::unique_lock<std::mutex> lock(mutex_);
    return idle_.wait_for(lock, std::chrono::duration<double>(timeout_s), [this] { return !busy_ && !pending(); });
}

int BackgroundAdvice::calibrations() const
{
    std::lock_guard<std::mutex> lock(mutex_);
    return calibrations_;
}

// One camera at a time, the one whose views changed; then a pause, so that a
// calibration's CPU time stays a small share of the capture's.
void BackgroundAdvice::run()
{
    if (options_.low_priority) setpriority(PRIO_PROCESS, (id_t)syscall(SYS_gettid), 19);
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
        wake_.wait(lock, [this] { return stop_ || pending(); });
        if (stop_) return;
        int camera = -1;
        for (const auto& [k, c] : cameras_)
            if (camera < 0 && (int)c.obs.views.size() >= options_.min_views && (int)c.obs.views.size() != c.advised_views)
                camera = k;
        const Observations obs = cameras_[camera].obs;
        busy_ = true;
        lock.unlock();
        bool ok = false;
        LiveAdvice advice;
        try {
            const CalibrationResult r = calibrate(obs, options_.calibration);
            advice = to_live(capture_advice(advice_input(r, obs), options_.advice), (int)obs.views.size());
            ok = true;
        } catch (const std::exception&) {
            // too few usable views yet, or a singular problem: try again with more
        }
        lock.lock();
        CameraData& c = cameras_[camera];
        c.advised_views = (int)obs.views.size();
        if (ok) c.advice = advice, c.has_advice = true;
        busy_ = false;
        ++calibrations_;
        idle_.notify_all();
        wake_.wait_for(lock, std::chrono::duration<double>(options_.min_interval_s), [this] { return stop_; });
    }
}

}  // namespace axcam
