// fake_rig.cpp — the emulated rig's shared configuration and clock.
#include "fake_rig.hpp"

#include <cstdlib>
#include <ctime>
#include <fstream>
#include <mutex>
#include <stdexcept>

namespace fake_rig {
namespace {

std::mutex config_mutex;
nlohmann::json loaded;
bool env_checked = false;

}  // namespace

void load_json(const nlohmann::json& c)
{
    if (!c.is_object()) throw std::runtime_error("fake rig: the configuration must be a JSON object");
    {
        // Stored first: the resets' devices read the new configuration.
        std::lock_guard<std::mutex> lock(config_mutex);
        loaded = c;
        env_checked = true;
    }
    detail::v4l2_reset();
    detail::gpiod_reset();
}

void load(const std::string& path)
{
    std::ifstream in(path);
    if (!in) throw std::runtime_error("fake rig: cannot read " + path);
    nlohmann::json c;
    try {
        in >> c;
    } catch (const nlohmann::json::exception& e) {
        throw std::runtime_error("fake rig: " + path + ": " + e.what());
    }
    load_json(c);
}

const nlohmann::json& config()
{
    // Preloaded: the configuration named by AXCAM_FAKE_RIG, read once it is
    // set (a program may set it itself before it opens a camera).
    const char* path = std::getenv("AXCAM_FAKE_RIG");
    {
        std::lock_guard<std::mutex> lock(config_mutex);
        if (env_checked || !path || !*path) return loaded;
        env_checked = true;
    }
    {
        std::ifstream in(path);
        nlohmann::json c;
        if (in) {
            try {
                in >> c;
            } catch (const nlohmann::json::exception&) {
                c = nlohmann::json::object();
            }
        }
        std::lock_guard<std::mutex> lock(config_mutex);
        loaded = c.is_object() ? c : nlohmann::json::object();
    }
    return loaded;
}

int64_t now_ns()
{
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

}  // namespace fake_rig
