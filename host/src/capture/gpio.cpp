// gpio.cpp — GpioOutput and GpioEdgeInput over libgpiod 1.6 (gpio.hpp).
#include "capture/gpio.hpp"

#include <gpiod.h>

#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <thread>
#include <utility>

namespace axcam::capture {
namespace {

std::string quoted(const std::string& s) { return "'" + s + "'"; }

bool all_digits(const std::string& s)
{
    return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
}

// Why an open or a request failed, in words a user can act on.
std::string reason(int err)
{
    if (err == EACCES || err == EPERM)
        return "permission denied (is the user in the gpio group? see the udev rules for /dev/gpiochip*)";
    return std::strerror(err);
}

gpiod_chip* open_chip(const std::string& descr)
{
    errno = 0;
    gpiod_chip* chip = gpiod_chip_open_lookup(descr.c_str());
    if (chip) return chip;
    const int err = errno;
    if (err == ENOENT || err == 0)
        throw std::runtime_error("gpio: no GPIO chip " + quoted(descr) +
                                 " (is the gpio driver loaded? see gpiodetect)");
    if (err == ENOTTY || err == ENODEV)
        throw std::runtime_error("gpio: " + quoted(descr) + " is not a GPIO chip (see gpiodetect)");
    throw std::runtime_error("gpio: cannot open GPIO chip " + quoted(descr) + ": " + reason(err));
}

// The message for a request that failed with err.
std::string request_error(gpiod_line* line, const std::string& name, int err)
{
    if (err != EBUSY) return name + ": cannot request the line: " + reason(err);
    gpiod_line_update(line);  // the consumer as the kernel knows it now
    const char* consumer = gpiod_line_consumer(line);
    if (consumer && *consumer) return name + ": busy, used by " + quoted(consumer);
    if (gpiod_line_is_requested(line)) return name + ": busy, already requested by this program";
    return name + ": busy (used by another program or the kernel, see gpioinfo)";
}

}  // namespace

GpioLineSpec parse_gpio_line(const std::string& text, const std::string& option)
{
    const auto bad = [&] {
        return std::invalid_argument(option + " expects CHIP:LINE, e.g. gpiochip0:17, got " + quoted(text));
    };
    const size_t colon = text.rfind(':');
    if (colon == std::string::npos || colon == 0) throw bad();
    GpioLineSpec spec;
    spec.chip = text.substr(0, colon);
    const std::string line = text.substr(colon + 1);
    if (!all_digits(line) || line.size() > 6) throw bad();  // offsets are small; no overflow
    if (std::isspace(static_cast<unsigned char>(spec.chip.front())) ||
        std::isspace(static_cast<unsigned char>(spec.chip.back())))
        throw bad();
    spec.line = unsigned(std::stoul(line));
    return spec;
}

int64_t gpio_clock_ns()
{
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

namespace detail {

GpioRequest::GpioRequest(const GpioLineSpec& spec, int request_type, int initial_value,
                         const std::string& consumer)
{
    chip_ = open_chip(spec.chip);
    const std::string chip_name = gpiod_chip_name(chip_);
    name_ = "gpio " + chip_name + " line " + std::to_string(spec.line);
    const unsigned lines = gpiod_chip_num_lines(chip_);
    if (spec.line >= lines) {
        close();
        throw std::runtime_error("gpio " + chip_name + ": no line " + std::to_string(spec.line) + " (the chip has " +
                                 std::to_string(lines) + " lines)");
    }
    line_ = gpiod_chip_get_line(chip_, spec.line);
    if (!line_) {
        const int err = errno;
        close();
        throw std::runtime_error(name_ + ": " + reason(err));
    }
    const gpiod_line_request_config config{consumer.c_str(), request_type, 0};
    if (gpiod_line_request(line_, &config, initial_value) < 0) {
        const std::string message = request_error(line_, name_, errno);
        close();
        throw std::runtime_error(message);
    }
}

GpioRequest::~GpioRequest() { close(); }

GpioRequest::GpioRequest(GpioRequest&& other) noexcept
    : chip_(std::exchange(other.chip_, nullptr)),
      line_(std::exchange(other.line_, nullptr)),
      name_(std::move(other.name_))
{
}

GpioRequest& GpioRequest::operator=(GpioRequest&& other) noexcept
{
    if (this != &other) {
        close();
        chip_ = std::exchange(other.chip_, nullptr);
        line_ = std::exchange(other.line_, nullptr);
        name_ = std::move(other.name_);
    }
    return *this;
}

gpiod_line* GpioRequest::line() const
{
    if (!line_) throw std::logic_error("gpio: the line was moved away");
    return line_;
}

void GpioRequest::close() noexcept
{
    // Closing the chip releases its requested lines too; release first anyway
    // so the line is free before the chip handle goes.
    if (line_) gpiod_line_release(line_);
    if (chip_) gpiod_chip_close(chip_);
    line_ = nullptr;
    chip_ = nullptr;
}

}  // namespace detail

GpioOutput::GpioOutput(const GpioLineSpec& spec, const std::string& consumer)
    : request_(spec, GPIOD_LINE_REQUEST_DIRECTION_OUTPUT, 0, consumer)
{
}

void GpioOutput::set(bool high)
{
    if (gpiod_line_set_value(request_.line(), high ? 1 : 0) < 0)
        throw std::runtime_error(name() + ": cannot set the value: " + std::strerror(errno));
}

int64_t GpioOutput::pulse(int width_us)
{
    if (width_us < 0) throw std::invalid_argument(name() + ": negative pulse width");
    // The edge happens inside the call: the middle of it is the best estimate.
    const int64_t before = gpio_clock_ns();
    set(true);
    const int64_t edge = before + (gpio_clock_ns() - before) / 2;
    std::this_thread::sleep_for(std::chrono::microseconds(width_us));
    set(false);
    return edge;
}

namespace {

int request_type(GpioEdgeInput::Edge edge)
{
    switch (edge) {
    case GpioEdgeInput::Edge::rising: return GPIOD_LINE_REQUEST_EVENT_RISING_EDGE;
    case GpioEdgeInput::Edge::falling: return GPIOD_LINE_REQUEST_EVENT_FALLING_EDGE;
    case GpioEdgeInput::Edge::both: break;
    }
    return GPIOD_LINE_REQUEST_EVENT_BOTH_EDGES;
}

}  // namespace

GpioEdgeInput::GpioEdgeInput(const GpioLineSpec& spec, Edge edge, const std::string& consumer)
    : request_(spec, request_type(edge), 0, consumer)
{
}

bool GpioEdgeInput::wait(int timeout_ms, GpioEdge& edge)
{
    timespec ts{};
    ts.tv_sec = time_t(timeout_ms / 1000);
    ts.tv_nsec = long(timeout_ms % 1000) * 1000000;
    const int rv = gpiod_line_event_wait(request_.line(), timeout_ms < 0 ? nullptr : &ts);
    if (rv == 0) return false;
    if (rv < 0) {
        // A signal (Ctrl-C): return so the caller can look at its stop flag.
        if (errno == EINTR) return false;
        throw std::runtime_error(name() + ": cannot wait for an edge: " + std::strerror(errno));
    }
    edge = read();
    return true;
}

GpioEdge GpioEdgeInput::read()
{
    gpiod_line_event ev{};
    if (gpiod_line_event_read(request_.line(), &ev) < 0)
        throw std::runtime_error(name() + ": cannot read an edge: " + std::strerror(errno));
    GpioEdge edge;
    edge.timestamp_ns = int64_t(ev.ts.tv_sec) * 1000000000 + ev.ts.tv_nsec;
    edge.rising = ev.event_type == GPIOD_LINE_EVENT_RISING_EDGE;
    return edge;
}

int GpioEdgeInput::fd() const
{
    const int fd = gpiod_line_event_get_fd(request_.line());
    if (fd < 0) throw std::runtime_error(name() + ": no event file descriptor: " + std::strerror(errno));
    return fd;
}

}  // namespace axcam::capture
