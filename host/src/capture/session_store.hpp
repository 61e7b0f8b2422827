// session_store.hpp — a capture session on disk: the frames kept, one
// folder per camera, and the manifest that says which frames are saved.
//
//   DIR/manifest.json            cameras, board, every saved frame with its corners
//   DIR/camK/NNNNNN.png          8-bit grey frames of camera K, NNNNNN = frame-set number
//   DIR/camK/observations.json   camera K's detections, what axcam calibrate reads
//
// A frame counts as saved once the manifest that lists it has been renamed
// into place: its image is written (temporary file, rename) before that, so a
// crash, Ctrl-C, a lost device or a full disk at any moment leaves every
// frame already reported as saved intact and listed. Images that never made
// it into the manifest are ignored on resume (and never overwritten).
// Format: docs/capture.md.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/session.hpp"

namespace axcam::capture {

struct SessionCamera {
    std::string device, card, bus_info;
    std::string format;   // the pixel format captured (fourcc name)
    uint32_t width = 0, height = 0;
    double fps = 0;       // 0: unknown or triggered
};

struct SavedFrame {
    int set = 0;           // the frame set (one trigger, press or pick)
    int camera = 0;
    std::string file;      // relative to the session folder
    uint32_t sequence = 0;
    int64_t timestamp_ns = 0;  // CLOCK_MONOTONIC of the exposure, as the driver stamped it
    int64_t trigger_ns = 0;    // the trigger edge it belongs to (0: free running)
    double edge_width_px = 0;  // sharpness measured on the chart
    std::vector<Corner> corners;
};

struct FrameToSave {
    int camera = 0;
    cv::Mat grey;
    uint32_t sequence = 0;
    int64_t timestamp_ns = 0, trigger_ns = 0;
    double edge_width_px = 0;
    std::vector<Corner> corners;
};

class SessionStore {
public:
    // A new session in `dir` (created; refused if it already holds a
    // manifest), or, with resume, the session there (its cameras and board
    // must match). Throws std::runtime_error with the reason.
    SessionStore(const std::string& dir, bool resume, const std::string& board,
                 const std::vector<SessionCamera>& cameras, const std::string& trigger);

    // Saves the frames of one set, durably, in the order described above;
    // returns the set number. Throws std::runtime_error (naming the file and
    // the system's reason, e.g. "No space left on device") if anything could
    // not be written; frames saved before stay saved.
    int save(const std::vector<FrameToSave>& frames);

    const std::string& dir() const { return dir_; }
    const std::vector<SavedFrame>& frames() const { return frames_; }
    int sets() const;  // number of sets saved
    std::string observations_path(int camera) const;

private:
    void write_manifest(const std::vector<SavedFrame>& frames) const;
    void write_observations_of(int camera) const;

    std::string dir_, board_, trigger_;
    std::vector<SessionCamera> cameras_;
    std::vector<SavedFrame> frames_;
    int next_set_ = 0;
};

}  // namespace axcam::capture
