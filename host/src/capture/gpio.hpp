// gpio.hpp — the capture code's GPIO lines over libgpiod 1.6: a trigger
// output that pulses the cameras, and an edge input (a camera's strobe, a
// button) read as timestamped events. Both own their chip and line (RAII) and
// report failures as std::runtime_error naming the chip, the line and why.
#pragma once

#include <cstdint>
#include <string>

struct gpiod_chip;
struct gpiod_line;

namespace axcam::capture {

// A GPIO line as the user names it: CHIP is what gpiod_chip_open_lookup
// accepts (gpiochip0, /dev/gpiochip0, 0, or the chip's label).
struct GpioLineSpec {
    std::string chip;
    unsigned line = 0;
};

// "CHIP:LINE" (the last ':' separates them, so labels may contain one).
// std::invalid_argument on malformed text; option names the command-line
// option in the message.
GpioLineSpec parse_gpio_line(const std::string& text, const std::string& option = "--trigger");

// CLOCK_MONOTONIC in nanoseconds: the clock of the kernel's line events.
int64_t gpio_clock_ns();

namespace detail {

// An open chip with one requested line; releases and closes on destruction.
class GpioRequest {
public:
    GpioRequest() = default;
    // request_type: a GPIOD_LINE_REQUEST_* value.
    GpioRequest(const GpioLineSpec& spec, int request_type, int initial_value, const std::string& consumer);
    ~GpioRequest();
    GpioRequest(GpioRequest&& other) noexcept;
    GpioRequest& operator=(GpioRequest&& other) noexcept;
    GpioRequest(const GpioRequest&) = delete;
    GpioRequest& operator=(const GpioRequest&) = delete;

    gpiod_line* line() const;             // throws if moved from
    const std::string& name() const { return name_; }  // "gpio gpiochip0 line 17"

private:
    void close() noexcept;

    gpiod_chip* chip_ = nullptr;
    gpiod_line* line_ = nullptr;
    std::string name_;
};

}  // namespace detail

// A line driven by the program, initially low.
class GpioOutput {
public:
    explicit GpioOutput(const GpioLineSpec& spec, const std::string& consumer = "axcam");

    // High for width_us, then low. Returns the time of the rising edge
    // (gpio_clock_ns), the start of a triggered exposure.
    int64_t pulse(int width_us);
    void set(bool high);
    const std::string& name() const { return request_.name(); }

private:
    detail::GpioRequest request_;
};

struct GpioEdge {
    int64_t timestamp_ns = 0;  // CLOCK_MONOTONIC, stamped by the kernel
    bool rising = true;
};

// A line watched for edges.
class GpioEdgeInput {
public:
    enum class Edge { rising, falling, both };

    GpioEdgeInput(const GpioLineSpec& spec, Edge edge, const std::string& consumer = "axcam");

    // Waits up to timeout_ms (< 0: forever) for the next edge; false on
    // timeout, or early when a signal interrupted the wait.
    bool wait(int timeout_ms, GpioEdge& edge);
    // The next edge, blocking until there is one: after poll() said fd() is ready.
    GpioEdge read();
    // For callers that poll several sources: readable when an edge is queued.
    int fd() const;
    const std::string& name() const { return request_.name(); }

private:
    detail::GpioRequest request_;
};

}  // namespace axcam::capture
