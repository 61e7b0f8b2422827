// library_log.cpp — see library_log.hpp.
#include "core/library_log.hpp"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <iostream>
#include <memory>
#include <mutex>
#include <sstream>

#include <glog/logging.h>
#include <opencv2/core/utils/logger.hpp>

namespace axcam {

namespace {

std::atomic<int> verbosity{0};

// Ceres' glog lines (the only glog user in the program), reworded.
class CeresSink : public google::LogSink {
public:
    void send(google::LogSeverity severity, const char*, const char* base_filename, int line,
              const google::LogMessageTime&, const char* message, size_t message_len) override
    {
        while (message_len && *message == '\n') ++message, --message_len;  // Ceres' boxes start with blank lines
        const char* kind = severity >= google::GLOG_ERROR ? "error" : severity == google::GLOG_WARNING ? "warning" : "info";
        library_message("ceres", std::string(kind) + " (" + base_filename + ":" + std::to_string(line) +
                                     "): " + std::string(message, message_len));
    }
};

}  // namespace

void route_library_logs(const char* program)
{
    google::InitGoogleLogging(program);
    FLAGS_logtostderr = false;
    FLAGS_alsologtostderr = false;
    FLAGS_stderrthreshold = google::GLOG_FATAL;  // a failed CHECK still says why it aborts
    FLAGS_minloglevel = google::GLOG_WARNING;
    for (google::LogSeverity s = google::GLOG_INFO; s < google::NUM_SEVERITIES; ++s)
        google::SetLogDestination(s, "");  // "": no log files
    static CeresSink sink;
    google::AddLogSink(&sink);
    set_library_verbosity(0);
}

void set_library_verbosity(int v)
{
    verbosity = v;
    namespace log = cv::utils::logging;
    log::setLogLevel(v > 0 ? log::LOG_LEVEL_WARNING : log::LOG_LEVEL_SILENT);
}

int library_verbosity() { return verbosity; }

void library_message(const std::string& library, const std::string& text)
{
    if (verbosity < 1) return;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);)
        if (line.find_first_not_of(" \t\r") != std::string::npos)
            std::fprintf(stderr, "axcam: %s: %s\n", library.c_str(), line.c_str());
}

std::string capture_stderr(const std::function<void()>& f)
{
    static std::mutex one_at_a_time;
    const std::lock_guard<std::mutex> lock(one_at_a_time);
    std::fflush(stderr);
    std::cerr.flush();
    const std::unique_ptr<FILE, int (*)(FILE*)> sink(std::tmpfile(), std::fclose);
    const int saved = sink ? dup(2) : -1;
    if (saved < 0 || dup2(fileno(sink.get()), 2) < 0) {  // cannot capture: let it through rather than fail
        if (saved >= 0) close(saved);
        f();
        return {};
    }
    {
        struct Restore {  // also when f throws
            int saved;
            ~Restore()
            {
                std::fflush(stderr);
                std::cerr.flush();
                dup2(saved, 2);
                close(saved);
            }
        } restore{saved};
        f();
    }
    std::string said;
    std::rewind(sink.get());
    char buf[4096];
    for (size_t n; (n = std::fread(buf, 1, sizeof buf, sink.get())) > 0;) said.append(buf, n);
    return said;
}

}  // namespace axcam
