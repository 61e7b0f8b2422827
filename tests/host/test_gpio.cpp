// test_gpio.cpp — the capture code's GPIO lines (host/src/capture/gpio.hpp)
// over the emulated libgpiod (tests/emul/fake_gpiod.cpp): CHIP:LINE parsing,
// trigger pulses, edges from generators with their timing, timeouts, and the
// messages for missing chips, bad lines and busy lines; plus the fake's own
// libgpiod semantics (errno values, event fds).
#include <gpiod.h>
#include <poll.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <functional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "capture/gpio.hpp"
#include "emul/fake_rig.hpp"

// CMocka last: it defines macros (fail, ...) that clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}

using namespace axcam::capture;
using nlohmann::json;

namespace {

constexpr int64_t ms = 1000000;  // ns

json chips()
{
    return json::array({
        {{"name", "gpiochip0"}, {"label", "fake-gpio"}, {"lines", 32}, {"busy", {{"7", "other-program"}}}},
        {{"name", "gpiochip1"}, {"label", "expander"}, {"lines", 8}, {"names", {{"2", "BUTTON"}}}},
    });
}

// Loads the two chips and the given generators; returns the time just before
// the load (generators count start_ms from the reset inside it).
int64_t load_rig(const json& generators = json::array())
{
    const int64_t t0 = fake_rig::now_ns();
    fake_rig::load_json({{"gpio", {{"chips", chips()}, {"generators", generators}}}});
    return t0;
}

// The message of the exception of type E that f throws; fails the test if f
// throws nothing or something else.
template <class E>
std::string error_of(const std::function<void()>& f)
{
    std::string message, other;
    bool thrown = false;
    try {
        f();
    } catch (const E& e) {
        thrown = true;
        message = e.what();
    } catch (const std::exception& e) {
        other = e.what();
    }
    if (!other.empty()) fail_msg("unexpected exception: %s", other.c_str());
    if (!thrown) fail_msg("no exception");
    return message;
}

void expect_error(const std::string& msg, const std::string& part)
{
    if (msg.find(part) == std::string::npos)
        fail_msg("error \"%s\" does not contain \"%s\"", msg.c_str(), part.c_str());
}

void expect_near(int64_t value, int64_t expected, int64_t below, int64_t above, const char* what)
{
    if (value < expected - below || value > expected + above)
        fail_msg("%s: %.3f ms, expected %.3f ms (-%.3f/+%.3f)", what, value / 1e6, expected / 1e6, below / 1e6,
                 above / 1e6);
}

json generator(const std::string& line, double rate_hz, unsigned count, double start_ms, double width_us)
{
    return {{"line", line}, {"rate_hz", rate_hz}, {"count", count}, {"start_ms", start_ms}, {"width_us", width_us}};
}

// Edges until a wait of timeout_ms times out (at most max).
std::vector<GpioEdge> collect(GpioEdgeInput& in, size_t max, int timeout_ms)
{
    std::vector<GpioEdge> edges;
    GpioEdge e;
    while (edges.size() < max && in.wait(timeout_ms, e)) edges.push_back(e);
    return edges;
}

void test_parse_gpio_line(void**)
{
    const GpioLineSpec a = parse_gpio_line("gpiochip0:17");
    assert_string_equal(a.chip.c_str(), "gpiochip0");
    assert_int_equal(a.line, 17);
    const GpioLineSpec b = parse_gpio_line("/dev/gpiochip1:0");
    assert_string_equal(b.chip.c_str(), "/dev/gpiochip1");
    assert_int_equal(b.line, 0);
    const GpioLineSpec c = parse_gpio_line("2:5");
    assert_string_equal(c.chip.c_str(), "2");
    assert_int_equal(c.line, 5);
    const GpioLineSpec d = parse_gpio_line("pinctrl:bcm2711:27");  // a label with a colon
    assert_string_equal(d.chip.c_str(), "pinctrl:bcm2711");
    assert_int_equal(d.line, 27);

    for (const char* bad : {"", "gpiochip0", "gpiochip0:", ":17", "gpiochip0:x", "gpiochip0:-1", "gpiochip0:1.5",
                            "gpiochip0:17 ", " gpiochip0:17", "gpiochip0:99999999999", "gpiochip0:+3"}) {
        const std::string m = error_of<std::invalid_argument>([&] { parse_gpio_line(bad); });
        expect_error(m, "--trigger expects CHIP:LINE, e.g. gpiochip0:17, got '" + std::string(bad) + "'");
    }
    expect_error(error_of<std::invalid_argument>([] { parse_gpio_line("x", "--button"); }), "--button expects");
}

void test_output_pulses(void**)
{
    load_rig();
    {
        GpioOutput out({"gpiochip0", 17});
        assert_int_equal(fake_rig::output_pulses("gpiochip0", 17), 0);  // requested low: no edge
        int64_t last = 0;
        for (int i = 0; i < 3; ++i) {
            const int64_t before = fake_rig::now_ns();
            const int64_t edge = out.pulse(200);
            const int64_t after = fake_rig::now_ns();
            assert_true(edge >= before && edge <= after && edge > last);
            assert_true(after - edge >= 200000);  // the pulse lasted its width
            last = edge;
        }
        assert_int_equal(fake_rig::output_pulses("gpiochip0", 17), 3);
        out.set(true);
        out.set(true);  // no change, no edge
        out.set(false);
        assert_int_equal(fake_rig::output_pulses("gpiochip0", 17), 4);
        assert_int_equal(fake_rig::output_pulses("gpiochip0", 16), 0);
    }
    // the count outlives the request, and names the chip any way lookup does
    assert_int_equal(fake_rig::output_pulses("fake-gpio", 17), 4);
    assert_int_equal(fake_rig::output_pulses("/dev/gpiochip0", 17), 4);

    // every way of naming a chip
    GpioOutput by_label({"expander", 1}), by_path({"/dev/gpiochip1", 2}), by_number({"1", 3});
    by_label.pulse(10);
    by_path.pulse(10);
    by_number.pulse(10);
    by_number.pulse(10);
    assert_int_equal(fake_rig::output_pulses("gpiochip1", 1), 1);
    assert_int_equal(fake_rig::output_pulses("gpiochip1", 2), 1);
    assert_int_equal(fake_rig::output_pulses("gpiochip1", 3), 2);
    assert_string_equal(by_number.name().c_str(), "gpio gpiochip1 line 3");

    load_rig();  // a reset forgets the counts
    assert_int_equal(fake_rig::output_pulses("gpiochip0", 17), 0);
}

void test_output_line_is_not_an_input(void**)
{
    load_rig();
    GpioOutput out({"gpiochip0", 4});
    // The trigger line cannot also be watched: a line is requested once.
    const std::string m =
        error_of<std::runtime_error>([] { GpioEdgeInput in({"gpiochip0", 4}, GpioEdgeInput::Edge::rising); });
    expect_error(m, "gpio gpiochip0 line 4: busy, used by 'axcam'");
    out.pulse(10);
    assert_int_equal(fake_rig::output_pulses("gpiochip0", 4), 1);
}

void test_move(void**)
{
    load_rig();
    GpioOutput a({"gpiochip0", 20});
    GpioOutput b(std::move(a));
    b.pulse(10);
    expect_error(error_of<std::logic_error>([&] { a.set(true); }), "moved");
    GpioOutput c({"gpiochip0", 21});
    c = std::move(b);  // c's line 21 is released, c now drives line 20
    GpioOutput again({"gpiochip0", 21});
    c.pulse(10);
    assert_int_equal(fake_rig::output_pulses("gpiochip0", 20), 2);
    assert_int_equal(fake_rig::output_pulses("gpiochip0", 21), 0);
}

void test_generator_rising_edges(void**)
{
    const int64_t t0 = load_rig(json::array({generator("gpiochip0:5", 100, 5, 30, 1000)}));
    GpioEdgeInput in({"gpiochip0", 5}, GpioEdgeInput::Edge::rising);
    const std::vector<GpioEdge> edges = collect(in, 10, 100);
    const int64_t done = fake_rig::now_ns();
    assert_int_equal(edges.size(), 5);  // then the count is exhausted: the last wait timed out
    for (size_t i = 0; i < edges.size(); ++i) {
        assert_true(edges[i].rising);
        assert_true(edges[i].timestamp_ns > t0 && edges[i].timestamp_ns < done);
        if (i > 0) assert_true(edges[i].timestamp_ns > edges[i - 1].timestamp_ns);
    }
    // Never before its schedule (start_ms + k periods after the load). Each
    // interval is a period plus how late the generator woke (a loaded machine
    // delays it), so the shortest one is the rate.
    std::vector<int64_t> intervals;
    for (size_t k = 0; k < edges.size(); ++k) {
        expect_near(edges[k].timestamp_ns - t0, (30 + 10 * int64_t(k)) * ms, 0, 60 * ms, "edge time");
        if (k > 0) intervals.push_back(edges[k].timestamp_ns - edges[k - 1].timestamp_ns);
    }
    const int64_t shortest = *std::min_element(intervals.begin(), intervals.end());
    expect_near(shortest, 10 * ms, 100000, 4 * ms, "shortest interval");
}

void test_generator_both_and_falling(void**)
{
    // start_ms: time to request the lines before the first edge (a generator waits for nobody)
    const int64_t t0 = load_rig(
        json::array({generator("expander:2", 50, 2, 20, 3000), generator("gpiochip0:6", 50, 2, 20, 3000)}));
    GpioEdgeInput both({"gpiochip1", 2}, GpioEdgeInput::Edge::both);
    GpioEdgeInput falling({"gpiochip0", 6}, GpioEdgeInput::Edge::falling);
    const std::vector<GpioEdge> e = collect(both, 10, 100);
    assert_int_equal(e.size(), 4);
    for (size_t i = 0; i < 4; ++i) assert_true(e[i].rising == (i % 2 == 0));
    expect_near(e[1].timestamp_ns - e[0].timestamp_ns, 3 * ms, 0, 20 * ms, "pulse width");
    expect_near(e[2].timestamp_ns - t0, 40 * ms, 0, 60 * ms, "second rising edge");
    const std::vector<GpioEdge> f = collect(falling, 10, 30);
    assert_int_equal(f.size(), 2);
    assert_false(f[0].rising);
    assert_false(f[1].rising);
}

void test_wait_timeout(void**)
{
    load_rig();
    GpioEdgeInput in({"gpiochip0", 8}, GpioEdgeInput::Edge::both);
    GpioEdge e;
    const int64_t before = fake_rig::now_ns();
    assert_false(in.wait(60, e));
    expect_near(fake_rig::now_ns() - before, 60 * ms, 1 * ms, 80 * ms, "timeout");
    assert_false(in.wait(0, e));  // a poll
}

void test_poll_fd_and_injected_edges(void**)
{
    load_rig();
    GpioEdgeInput in({"fake-gpio", 9}, GpioEdgeInput::Edge::both);
    pollfd p{in.fd(), POLLIN, 0};
    assert_int_equal(poll(&p, 1, 0), 0);
    fake_rig::gpio_input_edge("gpiochip0", 9, true, 12345);
    fake_rig::gpio_input_edge("gpiochip0", 10, true, 1);  // nobody listens there
    assert_int_equal(poll(&p, 1, 100), 1);
    const GpioEdge e = in.read();
    assert_int_equal(e.timestamp_ns, 12345);
    assert_true(e.rising);
    assert_int_equal(poll(&p, 1, 0), 0);

    // a rising-only request ignores falling edges
    GpioEdgeInput rising({"gpiochip0", 11}, GpioEdgeInput::Edge::rising);
    fake_rig::gpio_input_edge("gpiochip0", 11, false, 1);
    fake_rig::gpio_input_edge("gpiochip0", 11, true, 2 * ms);
    GpioEdge r;
    assert_true(rising.wait(100, r));
    assert_int_equal(r.timestamp_ns, 2 * ms);
}

void test_errors(void**)
{
    load_rig();
    using Edge = GpioEdgeInput::Edge;
    expect_error(error_of<std::runtime_error>([] { GpioOutput o({"gpiochip9", 1}); }),
                 "gpio: no GPIO chip 'gpiochip9' (is the gpio driver loaded? see gpiodetect)");
    expect_error(error_of<std::runtime_error>([] { GpioEdgeInput i({"no-such-label", 1}, Edge::both); }),
                 "no GPIO chip 'no-such-label'");
    expect_error(error_of<std::runtime_error>([] { GpioOutput o({"gpiochip0", 40}); }),
                 "gpio gpiochip0: no line 40 (the chip has 32 lines)");
    expect_error(error_of<std::runtime_error>([] { GpioOutput o({"expander", 8}); }),
                 "gpio gpiochip1: no line 8 (the chip has 8 lines)");
    expect_error(error_of<std::runtime_error>([] { GpioOutput o({"gpiochip0", 7}); }),
                 "gpio gpiochip0 line 7: busy, used by 'other-program'");
    {
        GpioEdgeInput first({"gpiochip0", 3}, Edge::rising);
        expect_error(error_of<std::runtime_error>([] { GpioEdgeInput i({"/dev/gpiochip0", 3}, Edge::both); }),
                     "gpio gpiochip0 line 3: busy, used by 'axcam'");
        expect_error(error_of<std::runtime_error>([] { GpioOutput o({"0", 3}, "trigger-tool"); }),
                     "busy, used by 'axcam'");
    }
    GpioOutput free_again({"gpiochip0", 3});  // released with the first request

    // a reset invalidates the handles: calls fail with a reason, destruction is safe
    GpioOutput held({"gpiochip0", 12});
    load_rig();
    expect_error(error_of<std::runtime_error>([&] { held.set(true); }),
                 "gpio gpiochip0 line 12: cannot set the value: " + std::string(strerror(ENODEV)));
}

// The fake's libgpiod semantics, as the real library's.
void test_fake_libgpiod(void**)
{
    load_rig();
    assert_string_equal(gpiod_version_string(), "1.6.3");
    errno = 0;
    assert_null(gpiod_chip_open("/dev/gpiochip5"));
    assert_int_equal(errno, ENOENT);
    assert_null(gpiod_chip_open_by_label("nothing"));
    assert_int_equal(errno, ENOENT);

    gpiod_chip* chip = gpiod_chip_open_by_number(0);
    assert_non_null(chip);
    assert_string_equal(gpiod_chip_name(chip), "gpiochip0");
    assert_string_equal(gpiod_chip_label(chip), "fake-gpio");
    assert_int_equal(gpiod_chip_num_lines(chip), 32);
    assert_null(gpiod_chip_get_line(chip, 32));
    assert_int_equal(errno, EINVAL);

    gpiod_line* busy = gpiod_chip_get_line(chip, 7);
    assert_true(gpiod_line_is_used(busy));
    assert_string_equal(gpiod_line_consumer(busy), "other-program");
    assert_int_equal(gpiod_line_request_input(busy, "me"), -1);
    assert_int_equal(errno, EBUSY);

    // set_value on an input fails cleanly
    gpiod_line* in = gpiod_chip_get_line(chip, 13);
    assert_ptr_equal(gpiod_chip_get_line(chip, 13), in);  // one handle per line and chip
    assert_false(gpiod_line_is_used(in));
    assert_null(gpiod_line_consumer(in));
    assert_int_equal(gpiod_line_set_value(in, 1), -1);  // not requested
    assert_int_equal(errno, EPERM);
    assert_int_equal(gpiod_line_request_input(in, "me"), 0);
    assert_true(gpiod_line_is_requested(in));
    assert_string_equal(gpiod_line_consumer(in), "me");
    assert_int_equal(gpiod_line_direction(in), GPIOD_LINE_DIRECTION_INPUT);
    assert_int_equal(gpiod_line_set_value(in, 1), -1);
    assert_int_equal(errno, EPERM);
    assert_int_equal(gpiod_line_request_output(in, "me", 0), -1);  // already requested
    assert_int_equal(errno, EBUSY);
    const timespec t{0, 1000000};
    assert_int_equal(gpiod_line_event_wait(in, &t), -1);  // no events requested
    assert_int_equal(errno, EPERM);
    assert_int_equal(gpiod_line_event_get_fd(in), -1);
    assert_int_equal(gpiod_line_get_value(in), 0);
    fake_rig::gpio_input_edge("gpiochip0", 13, true, 1);  // an input follows its level
    assert_int_equal(gpiod_line_get_value(in), 1);
    gpiod_line_release(in);
    assert_false(gpiod_line_is_requested(in));

    // output: the value reads back, edges count
    assert_int_equal(gpiod_line_request_output(in, "me", 1), 0);
    assert_int_equal(gpiod_line_direction(in), GPIOD_LINE_DIRECTION_OUTPUT);
    assert_int_equal(gpiod_line_get_value(in), 1);
    assert_int_equal(gpiod_line_set_value(in, 0), 0);
    assert_int_equal(gpiod_line_set_value(in, 1), 0);
    assert_int_equal(fake_rig::output_pulses("gpiochip0", 13), 1);  // the input was high already
    assert_int_equal(gpiod_line_event_wait(in, &t), -1);
    assert_int_equal(errno, EPERM);

    // events: active-low inverts them; the fd carries struct gpiod_line_event
    gpiod_line* ev = gpiod_chip_get_line(chip, 14);
    assert_int_equal(gpiod_line_request_both_edges_events_flags(ev, "me", GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW), 0);
    assert_int_equal(gpiod_line_event_wait(ev, &t), 0);
    fake_rig::gpio_input_edge("gpiochip0", 14, true, 5 * ms);
    fake_rig::gpio_input_edge("gpiochip0", 14, false, 6 * ms);
    assert_int_equal(gpiod_line_event_wait(ev, &t), 1);
    gpiod_line_event events[4];
    assert_int_equal(gpiod_line_event_read_multiple(ev, events, 4), 2);
    assert_int_equal(events[0].event_type, GPIOD_LINE_EVENT_FALLING_EDGE);
    assert_int_equal(events[0].ts.tv_nsec, 5 * ms);
    assert_int_equal(events[1].event_type, GPIOD_LINE_EVENT_RISING_EDGE);
    assert_int_equal(gpiod_line_set_value(ev, 1), -1);
    assert_int_equal(errno, EPERM);

    // a second handle on the same chip sees the first one's requests
    gpiod_chip* other = gpiod_chip_open_lookup("fake-gpio");
    assert_non_null(other);
    gpiod_line* same = gpiod_chip_get_line(other, 14);
    assert_true(same != ev);
    assert_true(gpiod_line_is_used(same));
    assert_false(gpiod_line_is_requested(same));
    assert_int_equal(gpiod_line_request_rising_edge_events(same, "you"), -1);
    assert_int_equal(errno, EBUSY);

    // line names and lookup by name
    gpiod_chip* expander = gpiod_chip_open_lookup("/dev/gpiochip1");
    assert_non_null(expander);
    gpiod_line* button = gpiod_chip_find_line(expander, "BUTTON");
    assert_non_null(button);
    assert_int_equal(gpiod_line_offset(button), 2);
    assert_string_equal(gpiod_line_name(button), "BUTTON");
    assert_ptr_equal(gpiod_line_get_chip(button), expander);
    assert_null(gpiod_chip_find_line(expander, "NOPE"));
    assert_int_equal(errno, ENOENT);
    gpiod_chip_close(expander);

    gpiod_chip_close(other);
    gpiod_chip_close(chip);  // releases its lines
    gpiod_chip* reopened = gpiod_chip_open_by_name("gpiochip0");
    gpiod_line* again = gpiod_chip_get_line(reopened, 14);
    assert_false(gpiod_line_is_used(again));
    assert_int_equal(gpiod_line_request_falling_edge_events(again, "me"), 0);
    gpiod_chip_close(reopened);
}

}  // namespace

int main()
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_parse_gpio_line),
        cmocka_unit_test(test_output_pulses),
        cmocka_unit_test(test_output_line_is_not_an_input),
        cmocka_unit_test(test_move),
        cmocka_unit_test(test_generator_rising_edges),
        cmocka_unit_test(test_generator_both_and_falling),
        cmocka_unit_test(test_wait_timeout),
        cmocka_unit_test(test_poll_fd_and_injected_edges),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_fake_libgpiod),
    };
    // Generators still running at exit are stopped by the fake's atexit handler.
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
