// live_advice.hpp — the capture advice while capturing: once a camera has
// enough saved views, a background thread re-calibrates it now and then
// (one fixed quick model, no model search) and turns the covariance into
// advice (capture_advice.hpp) for the coverage display. The capture loop only
// hands over views and copies the newest result (core/live_advice.hpp):
// nothing it calls waits for a calibration.
#pragma once

#include <condition_variable>
#include <map>
#include <mutex>
#include <thread>

#include "calib/calibration_options.hpp"
#include "calib/capture_advice.hpp"
#include "core/live_advice.hpp"

namespace axcam {

struct LiveAdviceOptions {
    int min_views = 6;            // a camera's advice starts with this many saved views
    double min_interval_s = 2.0;  // between two calibrations of all cameras
    CalibrationOptions calibration = quick_model();
    AdviceOptions advice;
    bool low_priority = true;     // the worker thread at the lowest CPU priority (nice 19)

    // Non-central, 6 distortion and 2 shift terms, affine sensor: the model
    // that fits the synthetic sessions best, with the shift that the
    // near-range flag is about.
    static CalibrationOptions quick_model();
};

// The display's data from an advice.
LiveAdvice to_live(const CaptureAdvice& a, int views);

class BackgroundAdvice : public AdviceSource {
public:
    explicit BackgroundAdvice(LiveAdviceOptions options = {});
    ~BackgroundAdvice() override;  // stops the worker (after a calibration in hand)
    BackgroundAdvice(const BackgroundAdvice&) = delete;
    BackgroundAdvice& operator=(const BackgroundAdvice&) = delete;

    void add_view(int camera, int width, int height, const std::vector<Corner>& corners) override;
    bool latest(int camera, LiveAdvice* out) override;
    // Blocks until every camera with enough views has advice for all of
    // them, or timeout_s passes (tests; the capture loop never calls it).
    bool wait_idle(double timeout_s);
    int calibrations() const;     // finished, advice or not

private:
    struct CameraData {
        Observations obs;
        int advised_views = 0;    // views behind the newest advice (or the failed try)
        bool has_advice = false;
        LiveAdvice advice;
    };
    void run();
    bool pending() const;         // with mutex_ held

    LiveAdviceOptions options_;
    mutable std::mutex mutex_;
    std::condition_variable wake_, idle_;
    std::map<int, CameraData> cameras_;
    bool stop_ = false, busy_ = false;
    int calibrations_ = 0;
    std::thread worker_;
};

}  // namespace axcam
