// fake_gpiod.cpp — an emulated libgpiod 1.6 (the C API of <gpiod.h>) over the
// chips of the fake rig's configuration (fake_rig.hpp, "gpio"): chips, lines,
// value and edge-event requests with the library's errno conventions, event
// fds that are real pipes (poll them, read struct gpiod_line_event from them),
// output edges forwarded to the emulated cameras (fake_rig::line_edge) and
// pulse generators standing for external triggers and buttons.
//
// Linked into the host tests in place of libgpiod, and part of the preload
// library. Not emulated: the gpiod_ctxless_* helpers, bias and drive
// behaviour (flags are recorded, not simulated), chips that are not in the
// configuration (they are missing: ENOENT, never the machine's real chips).
#include "fake_rig.hpp"

#include <gpiod.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

namespace {

enum { LINE_FREE = 0, LINE_VALUES, LINE_EVENTS };
enum { EDGE_RISING = 1, EDGE_FALLING = 2 };

constexpr unsigned default_lines = 32;
constexpr unsigned max_events_per_read = 16;  // the kernel's FIFO depth, as libgpiod reads it

}  // namespace

// The handles the program holds. A chip handle owns its line handles (as in
// libgpiod, a line is valid until its chip is closed). After a reset the
// handles are "stale": every call on them fails with ENODEV, closing frees them.
struct gpiod_line {
    gpiod_chip* chip = nullptr;
    unsigned offset = 0;
    int state = LINE_FREE;
    bool output = false;      // requested for values, direction output
    bool active_low = false;
    int flags = 0;            // the GPIOD_LINE_REQUEST_FLAG_* of the request
    int value = 0;            // logical output value
    int edges = 0;            // EDGE_RISING | EDGE_FALLING for event requests
    int read_fd = -1, write_fd = -1;
    std::string consumer;
};

struct gpiod_chip {
    size_t index = 0;  // into State::chips; meaningless once stale
    bool stale = false;
    std::string name, label;
    unsigned num_lines = 0;
    std::vector<std::unique_ptr<gpiod_line>> lines;
};

struct gpiod_chip_iter {
    std::vector<gpiod_chip*> chips;
    size_t next = 0;
};

struct gpiod_line_iter {
    std::vector<gpiod_line*> lines;
    size_t next = 0;
};

namespace {

// What the kernel knows about a line, whoever holds a handle to it.
struct KernelLine {
    std::string name;          // "names" in the configuration; empty: unnamed
    std::string busy;          // consumer of another program ("busy")
    gpiod_line* owner = nullptr;
    bool level = false;        // physical level
    bool is_output = false;    // direction, kept after a release
    unsigned pulses = 0;       // rising edges the program drove
};

struct Chip {
    std::string name, label;
    std::vector<KernelLine> lines;
};

struct Generator {
    size_t chip = 0;
    std::string chip_name;
    unsigned line = 0;
    double rate_hz = 10;
    unsigned count = 0;        // 0: until reset
    int64_t start_ns = 0;
    int64_t width_ns = 1000000;
};

// An edge the program drove on an output, handed to the cameras once the
// fake's lock is released (line_edge runs fake_v4l2 code).
struct DrivenEdge {
    std::string chip;
    unsigned line;
    bool rising;
    int64_t ts_ns;
};

struct State {
    std::mutex m;
    std::condition_variable cv;   // wakes sleeping generators and the launcher
    bool loaded = false;          // chips and generators taken from the configuration
    bool stopping = false;        // reset or exit in progress: threads return
    bool exiting = false;
    bool have_origin = false;
    int64_t origin_ns = 0;        // generators count start_ms from here
    std::vector<Chip> chips;
    std::vector<std::unique_ptr<gpiod_chip>> handles;  // open (or stale) chip handles
    std::vector<std::thread> threads;
};

// Never destroyed: handles and threads may outlive every static destructor
// (threads are stopped by an atexit handler instead).
State& st()
{
    static State* s = new State;
    return *s;
}

// A call into the fake: holds the lock, and forwards driven edges to the
// cameras after releasing it.
struct Call {
    std::unique_lock<std::mutex> lock{st().m};
    std::vector<DrivenEdge> edges;
    ~Call()
    {
        lock.unlock();
        const int saved = errno;  // the caller's result stands
        for (const DrivenEdge& e : edges) {
            try {
                fake_rig::line_edge(e.chip, e.line, e.rising, e.ts_ns);
            } catch (...) {  // an emulator bug must not unwind through C callers
            }
        }
        errno = saved;
    }
};

int fail(int err)
{
    errno = err;
    return -1;
}

template <class T>
T* fail_null(int err)
{
    errno = err;
    return nullptr;
}

bool is_uint(const std::string& s)
{
    return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
}

// ---- configuration ---------------------------------------------------------

void warn(const std::string& what) { std::fprintf(stderr, "fake gpiod: %s\n", what.c_str()); }

Chip parse_chip(const nlohmann::json& j, size_t index)
{
    Chip c;
    c.name = j.value("name", "gpiochip" + std::to_string(index));
    c.label = j.value("label", "fake-" + c.name);
    const unsigned n = j.value("lines", default_lines);
    c.lines.resize(std::min(std::max(n, 1u), 1024u));
    for (const char* key : {"busy", "names"}) {
        auto it = j.find(key);
        if (it == j.end() || !it->is_object()) continue;
        for (auto e = it->begin(); e != it->end(); ++e) {
            if (!is_uint(e.key()) || !e->is_string()) continue;
            const unsigned long k = std::stoul(e.key());
            if (k >= c.lines.size()) continue;
            (std::strcmp(key, "busy") == 0 ? c.lines[k].busy : c.lines[k].name) = e->get<std::string>();
        }
    }
    return c;
}

// The chip a description names, as gpiod_chip_open_lookup resolves it: a
// number, a label, a path under /dev, a name. -1 if none.
int find_chip(const State& s, const std::string& descr)
{
    std::string name = descr;
    if (is_uint(descr)) {
        name = "gpiochip" + std::to_string(std::stoul(descr));
    } else {
        for (size_t i = 0; i < s.chips.size(); ++i)
            if (s.chips[i].label == descr) return int(i);
        if (descr.compare(0, 5, "/dev/") == 0) name = descr.substr(5);
    }
    for (size_t i = 0; i < s.chips.size(); ++i)
        if (s.chips[i].name == name) return int(i);
    return -1;
}

bool parse_generator(const State& s, const nlohmann::json& j, Generator& g)
{
    const std::string line = j.value("line", "");
    const size_t colon = line.rfind(':');
    if (colon == std::string::npos || !is_uint(line.substr(colon + 1))) {
        warn("generator line '" + line + "' is not CHIP:LINE");
        return false;
    }
    const int chip = find_chip(s, line.substr(0, colon));
    const unsigned long offset = std::stoul(line.substr(colon + 1));
    if (chip < 0 || offset >= s.chips[size_t(chip)].lines.size()) {
        warn("generator line '" + line + "' is not a configured chip and line");
        return false;
    }
    g.chip = size_t(chip);
    g.chip_name = s.chips[g.chip].name;
    g.line = unsigned(offset);
    g.rate_hz = j.value("rate_hz", 10.0);
    g.count = j.value("count", 0u);
    g.start_ns = int64_t(j.value("start_ms", 0.0) * 1e6);
    g.width_ns = int64_t(j.value("width_us", 1000.0) * 1e3);
    if (!(g.rate_hz > 0)) {
        warn("generator on '" + line + "': rate_hz must be positive");
        return false;
    }
    const int64_t period = int64_t(1e9 / g.rate_hz);
    if (g.width_ns <= 0 || g.width_ns >= period) g.width_ns = period / 2;  // keep a pulse a pulse
    return true;
}

// ---- generators --------------------------------------------------------------

// Sleeps until t_ns (CLOCK_MONOTONIC); false if the fake is being reset.
bool sleep_until(State& s, int64_t t_ns)
{
    std::unique_lock<std::mutex> lock(s.m);
    while (!s.stopping) {
        const int64_t left = t_ns - fake_rig::now_ns();
        if (left <= 0) return true;
        s.cv.wait_for(lock, std::chrono::nanoseconds(left));
    }
    return false;
}

void generator_edge(const Generator& g, bool rising)
{
    const int64_t ts = fake_rig::now_ns();
    fake_rig::line_edge(g.chip_name, g.line, rising, ts);
    fake_rig::gpio_input_edge(g.chip_name, g.line, rising, ts);
}

void run_generator(Generator g, int64_t origin_ns)
{
    State& s = st();
    const int64_t period = int64_t(1e9 / g.rate_hz);
    int64_t next = std::max(origin_ns + g.start_ns, fake_rig::now_ns());
    for (unsigned k = 0; g.count == 0 || k < g.count; ++k) {
        if (!sleep_until(s, next)) return;
        const int64_t rise = fake_rig::now_ns();
        generator_edge(g, true);
        if (!sleep_until(s, rise + g.width_ns)) return;
        generator_edge(g, false);
        // On schedule, but never two pulses closer than a period: woken late
        // (a loaded machine), the train shifts rather than bursts.
        next = std::max(next + period, rise + period);
    }
}

// Moves the threads out under the lock, joins them without it (they take it).
void stop_threads(State& s, std::unique_lock<std::mutex>& lock)
{
    s.stopping = true;
    s.cv.notify_all();
    std::vector<std::thread> threads;
    threads.swap(s.threads);
    lock.unlock();
    for (std::thread& t : threads) t.join();
    lock.lock();
    s.stopping = false;
}

// At exit, before the statics that generators reach (the cameras) are gone.
void stop_at_exit()
{
    State& s = st();
    std::unique_lock<std::mutex> lock(s.m);
    s.exiting = true;
    stop_threads(s, lock);
}

void spawn(State& s, std::thread t)
{
    s.threads.push_back(std::move(t));
    // Registered again with every batch of threads: a handler runs before the
    // destructors of the statics constructed before it was registered.
    std::atexit(stop_at_exit);
}

// Reads the configuration once after a reset (or on first use) and starts the
// generators. Called with the lock held.
void ensure_loaded(State& s)
{
    if (s.loaded || s.exiting || s.stopping) return;
    s.loaded = true;
    if (!s.have_origin) {
        s.origin_ns = fake_rig::now_ns();
        s.have_origin = true;
    }
    const nlohmann::json& config = fake_rig::config();
    auto gpio = config.find("gpio");
    if (gpio == config.end() || !gpio->is_object()) return;
    auto chips = gpio->find("chips");
    if (chips != gpio->end() && chips->is_array()) {
        for (size_t i = 0; i < chips->size(); ++i) {
            try {
                if ((*chips)[i].is_object()) s.chips.push_back(parse_chip((*chips)[i], i));
            } catch (const nlohmann::json::exception& e) {
                warn("chip " + std::to_string(i) + ": " + e.what());
            }
        }
    }
    auto gens = gpio->find("generators");
    if (gens == gpio->end() || !gens->is_array()) return;
    for (const nlohmann::json& j : *gens) {
        Generator g;
        try {
            if (!j.is_object() || !parse_generator(s, j, g)) continue;
        } catch (const nlohmann::json::exception& e) {
            warn(std::string("generator: ") + e.what());
            continue;
        }
        spawn(s, std::thread(run_generator, g, s.origin_ns));
    }
}

// After load(): fake_rig stores the new configuration only after the reset
// returns, so it is read a moment later (or at the program's first call).
void run_launcher()
{
    State& s = st();
    std::unique_lock<std::mutex> lock(s.m);
    s.cv.wait_for(lock, std::chrono::milliseconds(5), [&s] { return s.stopping; });
    if (!s.stopping) ensure_loaded(s);
}

// ---- lines -------------------------------------------------------------------

KernelLine& kernel_line(gpiod_line* line) { return st().chips[line->chip->index].lines[line->offset]; }

bool stale(const gpiod_line* line) { return !line || !line->chip || line->chip->stale; }

void close_pipe(gpiod_line* line)
{
    if (line->read_fd >= 0) close(line->read_fd);
    if (line->write_fd >= 0) close(line->write_fd);
    line->read_fd = line->write_fd = -1;
}

void release_line(gpiod_line* line)
{
    if (line->state == LINE_FREE) return;
    if (!line->chip->stale) {
        KernelLine& k = kernel_line(line);
        if (k.owner == line) k.owner = nullptr;
    }
    close_pipe(line);
    line->state = LINE_FREE;
    line->consumer.clear();
}

// Drives an output to a logical value; a change of level is an edge.
void drive(Call& call, gpiod_line* line, int logical)
{
    line->value = logical ? 1 : 0;
    const bool level = bool(line->value) != line->active_low;
    KernelLine& k = kernel_line(line);
    if (level == k.level) return;
    k.level = level;
    if (level) ++k.pulses;
    call.edges.push_back({line->chip->name, line->offset, level, fake_rig::now_ns()});
}

bool is_direction(int type)
{
    return type == GPIOD_LINE_REQUEST_DIRECTION_AS_IS || type == GPIOD_LINE_REQUEST_DIRECTION_INPUT ||
           type == GPIOD_LINE_REQUEST_DIRECTION_OUTPUT;
}

bool is_event(int type)
{
    return type == GPIOD_LINE_REQUEST_EVENT_RISING_EDGE || type == GPIOD_LINE_REQUEST_EVENT_FALLING_EDGE ||
           type == GPIOD_LINE_REQUEST_EVENT_BOTH_EDGES;
}

int check_flags(int type, int flags)
{
    const int drive_flags = GPIOD_LINE_REQUEST_FLAG_OPEN_DRAIN | GPIOD_LINE_REQUEST_FLAG_OPEN_SOURCE;
    if ((flags & drive_flags) && type != GPIOD_LINE_REQUEST_DIRECTION_OUTPUT) return fail(EINVAL);
    if ((flags & drive_flags) == drive_flags) return fail(EINVAL);
    return 0;
}

// The event pipe: the program's end blocks like the kernel's event fd, the
// fake's end never does (a full FIFO drops events, as the kernel's does).
int open_pipe(gpiod_line* line)
{
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) < 0) return -1;
    fcntl(fds[1], F_SETFL, fcntl(fds[1], F_GETFL) | O_NONBLOCK);
    line->read_fd = fds[0];
    line->write_fd = fds[1];
    return 0;
}

int request_line(Call& call, gpiod_line* line, const gpiod_line_request_config* config, int default_val)
{
    if (stale(line)) return fail(ENODEV);
    if (!config) return fail(EINVAL);
    if (line->state != LINE_FREE) return fail(EBUSY);
    KernelLine& k = kernel_line(line);
    if (k.owner || !k.busy.empty()) return fail(EBUSY);
    const int type = config->request_type;
    if (!is_direction(type) && !is_event(type)) return fail(EINVAL);
    if (check_flags(type, config->flags) < 0) return -1;
    if (is_event(type) && open_pipe(line) < 0) return -1;

    line->flags = config->flags;
    line->active_low = config->flags & GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW;
    line->consumer = config->consumer ? std::string(config->consumer).substr(0, 31) : "";
    line->edges = type == GPIOD_LINE_REQUEST_EVENT_RISING_EDGE    ? EDGE_RISING
                  : type == GPIOD_LINE_REQUEST_EVENT_FALLING_EDGE ? EDGE_FALLING
                  : type == GPIOD_LINE_REQUEST_EVENT_BOTH_EDGES   ? EDGE_RISING | EDGE_FALLING
                                                                  : 0;
    line->state = is_event(type) ? LINE_EVENTS : LINE_VALUES;
    line->output = type == GPIOD_LINE_REQUEST_DIRECTION_OUTPUT ||
                   (type == GPIOD_LINE_REQUEST_DIRECTION_AS_IS && k.is_output);
    k.owner = line;
    k.is_output = line->output;
    if (type == GPIOD_LINE_REQUEST_DIRECTION_OUTPUT)
        drive(call, line, default_val);
    else if (line->output)
        line->value = int(k.level != line->active_low);
    return 0;
}

bool same_chip(const gpiod_line_bulk* bulk)
{
    for (unsigned i = 1; i < bulk->num_lines; ++i)
        if (!bulk->lines[i] || bulk->lines[i]->chip != bulk->lines[0]->chip) return false;
    return true;
}

// Checks a bulk: non-empty, lines of one chip, not stale.
int check_bulk(const gpiod_line_bulk* bulk)
{
    if (!bulk || bulk->num_lines == 0 || bulk->num_lines > GPIOD_LINE_BULK_MAX_LINES) return fail(EINVAL);
    if (!same_chip(bulk)) return fail(EINVAL);
    for (unsigned i = 0; i < bulk->num_lines; ++i)
        if (stale(bulk->lines[i])) return fail(ENODEV);
    return 0;
}

int request_bulk(gpiod_line_bulk* bulk, const gpiod_line_request_config* config, const int* defaults)
{
    Call call;
    ensure_loaded(st());
    if (check_bulk(bulk) < 0) return -1;
    for (unsigned i = 0; i < bulk->num_lines; ++i)
        if (bulk->lines[i]->state != LINE_FREE) return fail(EBUSY);
    for (unsigned i = 0; i < bulk->num_lines; ++i) {
        if (request_line(call, bulk->lines[i], config, defaults ? defaults[i] : 0) < 0) {
            const int err = errno;
            for (unsigned r = 0; r < i; ++r) release_line(bulk->lines[r]);
            return fail(err);
        }
    }
    return 0;
}

int request_one(gpiod_line* line, const char* consumer, int type, int flags, int default_val)
{
    gpiod_line_request_config config{consumer, type, flags};
    gpiod_line_bulk bulk = GPIOD_LINE_BULK_INITIALIZER;
    gpiod_line_bulk_add(&bulk, line);
    return request_bulk(&bulk, &config, &default_val);
}

int request_each(gpiod_line_bulk* bulk, const char* consumer, int type, int flags, const int* defaults)
{
    gpiod_line_request_config config{consumer, type, flags};
    return request_bulk(bulk, &config, defaults);
}

int get_value_locked(gpiod_line* line)
{
    if (stale(line)) return fail(ENODEV);
    if (line->state == LINE_FREE) return fail(EPERM);
    if (line->state == LINE_VALUES && line->output) return line->value;
    return int(kernel_line(line).level != line->active_low);
}

int set_value_locked(Call& call, gpiod_line* line, int value)
{
    if (stale(line)) return fail(ENODEV);
    if (line->state != LINE_VALUES || !line->output) return fail(EPERM);
    drive(call, line, value);
    return 0;
}

int set_config_locked(Call& call, gpiod_line* line, int direction, int flags, int value)
{
    if (stale(line)) return fail(ENODEV);
    if (line->state != LINE_VALUES) return fail(EPERM);
    if (!is_direction(direction)) return fail(EINVAL);
    const bool output = direction == GPIOD_LINE_REQUEST_DIRECTION_OUTPUT ||
                        (direction == GPIOD_LINE_REQUEST_DIRECTION_AS_IS && line->output);
    if (check_flags(output ? GPIOD_LINE_REQUEST_DIRECTION_OUTPUT : GPIOD_LINE_REQUEST_DIRECTION_INPUT, flags) < 0)
        return -1;
    line->flags = flags;
    line->active_low = flags & GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW;
    line->output = output;
    kernel_line(line).is_output = output;
    if (direction == GPIOD_LINE_REQUEST_DIRECTION_OUTPUT) drive(call, line, value);
    return 0;
}

int event_fd_locked(gpiod_line* line)
{
    if (stale(line)) return fail(ENODEV);
    if (line->state != LINE_EVENTS) return fail(EPERM);
    return line->read_fd;
}

// ---- chips -------------------------------------------------------------------

gpiod_chip* open_chip(int index)
{
    State& s = st();
    if (index < 0) return fail_null<gpiod_chip>(ENOENT);
    const Chip& c = s.chips[size_t(index)];
    auto h = std::make_unique<gpiod_chip>();
    h->index = size_t(index);
    h->name = c.name;
    h->label = c.label;
    h->num_lines = unsigned(c.lines.size());
    h->lines.resize(c.lines.size());
    s.handles.push_back(std::move(h));
    return s.handles.back().get();
}

gpiod_chip* open_path(const char* path)
{
    Call call;
    State& s = st();
    ensure_loaded(s);
    if (!path) return fail_null<gpiod_chip>(EINVAL);
    const std::string p(path);
    if (p.compare(0, 5, "/dev/") != 0) return fail_null<gpiod_chip>(ENOENT);
    for (size_t i = 0; i < s.chips.size(); ++i)
        if (s.chips[i].name == p.substr(5)) return open_chip(int(i));
    return fail_null<gpiod_chip>(ENOENT);
}

void close_chip_locked(gpiod_chip* chip)
{
    State& s = st();
    for (auto& line : chip->lines)
        if (line) release_line(line.get());
    auto it = std::find_if(s.handles.begin(), s.handles.end(), [chip](const auto& h) { return h.get() == chip; });
    if (it != s.handles.end()) s.handles.erase(it);
}

gpiod_line* get_line_locked(gpiod_chip* chip, unsigned offset)
{
    if (!chip) return fail_null<gpiod_line>(EINVAL);
    if (chip->stale) return fail_null<gpiod_line>(ENODEV);
    if (offset >= chip->num_lines) return fail_null<gpiod_line>(EINVAL);
    auto& slot = chip->lines[offset];
    if (!slot) {
        slot = std::make_unique<gpiod_line>();
        slot->chip = chip;
        slot->offset = offset;
    }
    return slot.get();
}

}  // namespace

// ---- fake_rig entry points -------------------------------------------------------

namespace fake_rig {

void gpio_input_edge(const std::string& chip, unsigned line, bool rising, int64_t ts_ns)
{
    Call call;
    State& s = st();
    ensure_loaded(s);
    const int c = find_chip(s, chip);
    if (c < 0 || line >= s.chips[size_t(c)].lines.size()) return;
    KernelLine& k = s.chips[size_t(c)].lines[line];
    k.level = rising;
    gpiod_line* owner = k.owner;
    if (!owner || owner->state != LINE_EVENTS) return;
    const bool logical_rising = rising != owner->active_low;  // edges of the logical value, as the kernel reports
    if (!(owner->edges & (logical_rising ? EDGE_RISING : EDGE_FALLING))) return;
    gpiod_line_event ev{};
    ev.ts.tv_sec = time_t(ts_ns / 1000000000);
    ev.ts.tv_nsec = long(ts_ns % 1000000000);
    ev.event_type = logical_rising ? GPIOD_LINE_EVENT_RISING_EDGE : GPIOD_LINE_EVENT_FALLING_EDGE;
    if (write(owner->write_fd, &ev, sizeof ev) < 0) {
        // EAGAIN: the FIFO is full and the event is lost, like the kernel's.
    }
}

unsigned output_pulses(const std::string& chip, unsigned line)
{
    Call call;
    State& s = st();
    ensure_loaded(s);
    const int c = find_chip(s, chip);
    if (c < 0 || line >= s.chips[size_t(c)].lines.size()) return 0;
    return s.chips[size_t(c)].lines[line].pulses;
}

namespace detail {

void gpiod_reset()
{
    State& s = st();
    std::unique_lock<std::mutex> lock(s.m);
    stop_threads(s, lock);
    for (auto& h : s.handles) {
        for (auto& line : h->lines)
            if (line) {
                close_pipe(line.get());
                line->state = LINE_FREE;
            }
        h->stale = true;  // the program may still close it
    }
    s.chips.clear();
    s.loaded = false;
    s.origin_ns = now_ns();
    s.have_origin = true;
    if (!s.exiting) spawn(s, std::thread(run_launcher));
}

}  // namespace detail
}  // namespace fake_rig

// ---- the libgpiod C API ----------------------------------------------------------

extern "C" {

const char* gpiod_version_string(void) { return "1.6.3"; }

struct gpiod_chip* gpiod_chip_open(const char* path) { return open_path(path); }

struct gpiod_chip* gpiod_chip_open_by_name(const char* name)
{
    if (!name) return fail_null<gpiod_chip>(EINVAL);
    return open_path(("/dev/" + std::string(name)).c_str());
}

struct gpiod_chip* gpiod_chip_open_by_number(unsigned int num)
{
    return open_path(("/dev/gpiochip" + std::to_string(num)).c_str());
}

struct gpiod_chip* gpiod_chip_open_by_label(const char* label)
{
    Call call;
    State& s = st();
    ensure_loaded(s);
    if (!label) return fail_null<gpiod_chip>(EINVAL);
    for (size_t i = 0; i < s.chips.size(); ++i)
        if (s.chips[i].label == label) return open_chip(int(i));
    return fail_null<gpiod_chip>(ENOENT);
}

struct gpiod_chip* gpiod_chip_open_lookup(const char* descr)
{
    Call call;
    State& s = st();
    ensure_loaded(s);
    if (!descr) return fail_null<gpiod_chip>(EINVAL);
    return open_chip(find_chip(s, descr));
}

void gpiod_chip_close(struct gpiod_chip* chip)
{
    if (!chip) return;
    Call call;
    close_chip_locked(chip);
}

const char* gpiod_chip_name(struct gpiod_chip* chip) { return chip->name.c_str(); }
const char* gpiod_chip_label(struct gpiod_chip* chip) { return chip->label.c_str(); }
unsigned int gpiod_chip_num_lines(struct gpiod_chip* chip) { return chip->num_lines; }

struct gpiod_line* gpiod_chip_get_line(struct gpiod_chip* chip, unsigned int offset)
{
    Call call;
    return get_line_locked(chip, offset);
}

int gpiod_chip_get_lines(struct gpiod_chip* chip, unsigned int* offsets, unsigned int num_offsets,
                         struct gpiod_line_bulk* bulk)
{
    Call call;
    if (!offsets || !bulk || num_offsets > GPIOD_LINE_BULK_MAX_LINES) return fail(EINVAL);
    gpiod_line_bulk_init(bulk);
    for (unsigned i = 0; i < num_offsets; ++i) {
        gpiod_line* line = get_line_locked(chip, offsets[i]);
        if (!line) return -1;
        gpiod_line_bulk_add(bulk, line);
    }
    return 0;
}

int gpiod_chip_get_all_lines(struct gpiod_chip* chip, struct gpiod_line_bulk* bulk)
{
    if (!chip || chip->num_lines > GPIOD_LINE_BULK_MAX_LINES) return fail(EINVAL);
    std::vector<unsigned> offsets(chip->num_lines);
    for (unsigned i = 0; i < chip->num_lines; ++i) offsets[i] = i;
    return gpiod_chip_get_lines(chip, offsets.data(), chip->num_lines, bulk);
}

struct gpiod_line* gpiod_chip_find_line(struct gpiod_chip* chip, const char* name)
{
    Call call;
    if (!chip || !name) return fail_null<gpiod_line>(EINVAL);
    if (chip->stale) return fail_null<gpiod_line>(ENODEV);
    const Chip& c = st().chips[chip->index];
    for (unsigned i = 0; i < chip->num_lines; ++i)
        if (c.lines[i].name == name) return get_line_locked(chip, i);
    return fail_null<gpiod_line>(ENOENT);
}

int gpiod_chip_find_lines(struct gpiod_chip* chip, const char** names, struct gpiod_line_bulk* bulk)
{
    if (!names || !bulk) return fail(EINVAL);
    gpiod_line_bulk_init(bulk);
    for (size_t i = 0; names[i]; ++i) {
        if (i >= GPIOD_LINE_BULK_MAX_LINES) return fail(EINVAL);
        gpiod_line* line = gpiod_chip_find_line(chip, names[i]);
        if (!line) return -1;
        gpiod_line_bulk_add(bulk, line);
    }
    return 0;
}

// Line info: what the kernel reports now (libgpiod caches it; the fake's
// answers are always fresh, which only matters for lines of other programs).
unsigned int gpiod_line_offset(struct gpiod_line* line) { return line->offset; }

const char* gpiod_line_name(struct gpiod_line* line)
{
    Call call;
    if (stale(line)) return nullptr;
    const KernelLine& k = kernel_line(line);
    return k.name.empty() ? nullptr : k.name.c_str();
}

const char* gpiod_line_consumer(struct gpiod_line* line)
{
    Call call;
    if (stale(line)) return nullptr;
    const KernelLine& k = kernel_line(line);
    if (k.owner) return k.owner->consumer.empty() ? nullptr : k.owner->consumer.c_str();
    return k.busy.empty() ? nullptr : k.busy.c_str();
}

int gpiod_line_direction(struct gpiod_line* line)
{
    Call call;
    if (stale(line)) return GPIOD_LINE_DIRECTION_INPUT;
    const KernelLine& k = kernel_line(line);
    const bool out = k.owner ? k.owner->output : k.is_output;
    return out ? GPIOD_LINE_DIRECTION_OUTPUT : GPIOD_LINE_DIRECTION_INPUT;
}

int gpiod_line_active_state(struct gpiod_line* line)
{
    Call call;
    const bool low = !stale(line) && kernel_line(line).owner && kernel_line(line).owner->active_low;
    return low ? GPIOD_LINE_ACTIVE_STATE_LOW : GPIOD_LINE_ACTIVE_STATE_HIGH;
}

int gpiod_line_bias(struct gpiod_line* line)
{
    Call call;
    const gpiod_line* owner = stale(line) ? nullptr : kernel_line(line).owner;
    const int f = owner ? owner->flags : 0;
    if (f & GPIOD_LINE_REQUEST_FLAG_BIAS_DISABLE) return GPIOD_LINE_BIAS_DISABLE;
    if (f & GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_UP) return GPIOD_LINE_BIAS_PULL_UP;
    if (f & GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_DOWN) return GPIOD_LINE_BIAS_PULL_DOWN;
    return GPIOD_LINE_BIAS_AS_IS;
}

bool gpiod_line_is_used(struct gpiod_line* line)
{
    Call call;
    if (stale(line)) return false;
    const KernelLine& k = kernel_line(line);
    return k.owner || !k.busy.empty();
}

bool gpiod_line_is_open_drain(struct gpiod_line* line)
{
    Call call;
    const gpiod_line* owner = stale(line) ? nullptr : kernel_line(line).owner;
    return owner && (owner->flags & GPIOD_LINE_REQUEST_FLAG_OPEN_DRAIN);
}

bool gpiod_line_is_open_source(struct gpiod_line* line)
{
    Call call;
    const gpiod_line* owner = stale(line) ? nullptr : kernel_line(line).owner;
    return owner && (owner->flags & GPIOD_LINE_REQUEST_FLAG_OPEN_SOURCE);
}

int gpiod_line_update(struct gpiod_line* line)
{
    Call call;
    return stale(line) ? fail(ENODEV) : 0;
}

bool gpiod_line_needs_update(struct gpiod_line*) { return false; }

int gpiod_line_request(struct gpiod_line* line, const struct gpiod_line_request_config* config, int default_val)
{
    gpiod_line_bulk bulk = GPIOD_LINE_BULK_INITIALIZER;
    gpiod_line_bulk_add(&bulk, line);
    return request_bulk(&bulk, config, &default_val);
}

int gpiod_line_request_input(struct gpiod_line* line, const char* consumer)
{
    return request_one(line, consumer, GPIOD_LINE_REQUEST_DIRECTION_INPUT, 0, 0);
}

int gpiod_line_request_output(struct gpiod_line* line, const char* consumer, int default_val)
{
    return request_one(line, consumer, GPIOD_LINE_REQUEST_DIRECTION_OUTPUT, 0, default_val);
}

int gpiod_line_request_rising_edge_events(struct gpiod_line* line, const char* consumer)
{
    return request_one(line, consumer, GPIOD_LINE_REQUEST_EVENT_RISING_EDGE, 0, 0);
}

int gpiod_line_request_falling_edge_events(struct gpiod_line* line, const char* consumer)
{
    return request_one(line, consumer, GPIOD_LINE_REQUEST_EVENT_FALLING_EDGE, 0, 0);
}

int gpiod_line_request_both_edges_events(struct gpiod_line* line, const char* consumer)
{
    return request_one(line, consumer, GPIOD_LINE_REQUEST_EVENT_BOTH_EDGES, 0, 0);
}

int gpiod_line_request_input_flags(struct gpiod_line* line, const char* consumer, int flags)
{
    return request_one(line, consumer, GPIOD_LINE_REQUEST_DIRECTION_INPUT, flags, 0);
}

int gpiod_line_request_output_flags(struct gpiod_line* line, const char* consumer, int flags, int default_val)
{
    return request_one(line, consumer, GPIOD_LINE_REQUEST_DIRECTION_OUTPUT, flags, default_val);
}

int gpiod_line_request_rising_edge_events_flags(struct gpiod_line* line, const char* consumer, int flags)
{
    return request_one(line, consumer, GPIOD_LINE_REQUEST_EVENT_RISING_EDGE, flags, 0);
}

int gpiod_line_request_falling_edge_events_flags(struct gpiod_line* line, const char* consumer, int flags)
{
    return request_one(line, consumer, GPIOD_LINE_REQUEST_EVENT_FALLING_EDGE, flags, 0);
}

int gpiod_line_request_both_edges_events_flags(struct gpiod_line* line, const char* consumer, int flags)
{
    return request_one(line, consumer, GPIOD_LINE_REQUEST_EVENT_BOTH_EDGES, flags, 0);
}

int gpiod_line_request_bulk(struct gpiod_line_bulk* bulk, const struct gpiod_line_request_config* config,
                            const int* default_vals)
{
    return request_bulk(bulk, config, default_vals);
}

int gpiod_line_request_bulk_input(struct gpiod_line_bulk* bulk, const char* consumer)
{
    return request_each(bulk, consumer, GPIOD_LINE_REQUEST_DIRECTION_INPUT, 0, nullptr);
}

int gpiod_line_request_bulk_output(struct gpiod_line_bulk* bulk, const char* consumer, const int* default_vals)
{
    return request_each(bulk, consumer, GPIOD_LINE_REQUEST_DIRECTION_OUTPUT, 0, default_vals);
}

int gpiod_line_request_bulk_rising_edge_events(struct gpiod_line_bulk* bulk, const char* consumer)
{
    return request_each(bulk, consumer, GPIOD_LINE_REQUEST_EVENT_RISING_EDGE, 0, nullptr);
}

int gpiod_line_request_bulk_falling_edge_events(struct gpiod_line_bulk* bulk, const char* consumer)
{
    return request_each(bulk, consumer, GPIOD_LINE_REQUEST_EVENT_FALLING_EDGE, 0, nullptr);
}

int gpiod_line_request_bulk_both_edges_events(struct gpiod_line_bulk* bulk, const char* consumer)
{
    return request_each(bulk, consumer, GPIOD_LINE_REQUEST_EVENT_BOTH_EDGES, 0, nullptr);
}

int gpiod_line_request_bulk_input_flags(struct gpiod_line_bulk* bulk, const char* consumer, int flags)
{
    return request_each(bulk, consumer, GPIOD_LINE_REQUEST_DIRECTION_INPUT, flags, nullptr);
}

int gpiod_line_request_bulk_output_flags(struct gpiod_line_bulk* bulk, const char* consumer, int flags,
                                         const int* default_vals)
{
    return request_each(bulk, consumer, GPIOD_LINE_REQUEST_DIRECTION_OUTPUT, flags, default_vals);
}

int gpiod_line_request_bulk_rising_edge_events_flags(struct gpiod_line_bulk* bulk, const char* consumer, int flags)
{
    return request_each(bulk, consumer, GPIOD_LINE_REQUEST_EVENT_RISING_EDGE, flags, nullptr);
}

int gpiod_line_request_bulk_falling_edge_events_flags(struct gpiod_line_bulk* bulk, const char* consumer,
                                                      int flags)
{
    return request_each(bulk, consumer, GPIOD_LINE_REQUEST_EVENT_FALLING_EDGE, flags, nullptr);
}

int gpiod_line_request_bulk_both_edges_events_flags(struct gpiod_line_bulk* bulk, const char* consumer, int flags)
{
    return request_each(bulk, consumer, GPIOD_LINE_REQUEST_EVENT_BOTH_EDGES, flags, nullptr);
}

void gpiod_line_release(struct gpiod_line* line)
{
    if (!line) return;
    Call call;
    release_line(line);
}

void gpiod_line_release_bulk(struct gpiod_line_bulk* bulk)
{
    if (!bulk) return;
    Call call;
    for (unsigned i = 0; i < bulk->num_lines; ++i)
        if (bulk->lines[i]) release_line(bulk->lines[i]);
}

bool gpiod_line_is_requested(struct gpiod_line* line)
{
    Call call;
    return line->state != LINE_FREE;
}

bool gpiod_line_is_free(struct gpiod_line* line)
{
    Call call;
    return line->state == LINE_FREE;
}

int gpiod_line_get_value(struct gpiod_line* line)
{
    Call call;
    return get_value_locked(line);
}

int gpiod_line_get_value_bulk(struct gpiod_line_bulk* bulk, int* values)
{
    Call call;
    if (check_bulk(bulk) < 0) return -1;
    if (!values) return fail(EINVAL);
    for (unsigned i = 0; i < bulk->num_lines; ++i) {
        const int v = get_value_locked(bulk->lines[i]);
        if (v < 0) return -1;
        values[i] = v;
    }
    return 0;
}

int gpiod_line_set_value(struct gpiod_line* line, int value)
{
    Call call;
    return set_value_locked(call, line, value);
}

int gpiod_line_set_value_bulk(struct gpiod_line_bulk* bulk, const int* values)
{
    Call call;
    if (check_bulk(bulk) < 0) return -1;
    for (unsigned i = 0; i < bulk->num_lines; ++i)
        if (bulk->lines[i]->state != LINE_VALUES || !bulk->lines[i]->output) return fail(EPERM);
    for (unsigned i = 0; i < bulk->num_lines; ++i) set_value_locked(call, bulk->lines[i], values ? values[i] : 0);
    return 0;
}

int gpiod_line_set_config(struct gpiod_line* line, int direction, int flags, int value)
{
    Call call;
    return set_config_locked(call, line, direction, flags, value);
}

int gpiod_line_set_config_bulk(struct gpiod_line_bulk* bulk, int direction, int flags, const int* values)
{
    Call call;
    if (check_bulk(bulk) < 0) return -1;
    for (unsigned i = 0; i < bulk->num_lines; ++i)
        if (bulk->lines[i]->state != LINE_VALUES) return fail(EPERM);
    for (unsigned i = 0; i < bulk->num_lines; ++i)
        if (set_config_locked(call, bulk->lines[i], direction, flags, values ? values[i] : 0) < 0) return -1;
    return 0;
}

int gpiod_line_set_flags(struct gpiod_line* line, int flags)
{
    return gpiod_line_set_config(line, GPIOD_LINE_REQUEST_DIRECTION_AS_IS, flags, line->value);
}

int gpiod_line_set_flags_bulk(struct gpiod_line_bulk* bulk, int flags)
{
    if (check_bulk(bulk) < 0) return -1;
    for (unsigned i = 0; i < bulk->num_lines; ++i)
        if (gpiod_line_set_flags(bulk->lines[i], flags) < 0) return -1;
    return 0;
}

int gpiod_line_set_direction_input(struct gpiod_line* line)
{
    return gpiod_line_set_config(line, GPIOD_LINE_REQUEST_DIRECTION_INPUT, line->flags, 0);
}

int gpiod_line_set_direction_input_bulk(struct gpiod_line_bulk* bulk)
{
    if (check_bulk(bulk) < 0) return -1;
    return gpiod_line_set_config_bulk(bulk, GPIOD_LINE_REQUEST_DIRECTION_INPUT, bulk->lines[0]->flags, nullptr);
}

int gpiod_line_set_direction_output(struct gpiod_line* line, int value)
{
    return gpiod_line_set_config(line, GPIOD_LINE_REQUEST_DIRECTION_OUTPUT, line->flags, value);
}

int gpiod_line_set_direction_output_bulk(struct gpiod_line_bulk* bulk, const int* values)
{
    if (check_bulk(bulk) < 0) return -1;
    return gpiod_line_set_config_bulk(bulk, GPIOD_LINE_REQUEST_DIRECTION_OUTPUT, bulk->lines[0]->flags, values);
}

int gpiod_line_event_wait_bulk(struct gpiod_line_bulk* bulk, const struct timespec* timeout,
                               struct gpiod_line_bulk* event_bulk)
{
    pollfd fds[GPIOD_LINE_BULK_MAX_LINES];
    unsigned n = 0;
    {
        Call call;
        if (check_bulk(bulk) < 0) return -1;
        for (n = 0; n < bulk->num_lines; ++n) {
            fds[n].fd = event_fd_locked(bulk->lines[n]);
            if (fds[n].fd < 0) return -1;
            fds[n].events = POLLIN | POLLPRI;
            fds[n].revents = 0;
        }
    }
    const int rv = ppoll(fds, n, timeout, nullptr);  // without the lock: edges arrive meanwhile
    if (rv <= 0) return rv < 0 ? -1 : 0;
    if (event_bulk) gpiod_line_bulk_init(event_bulk);
    for (unsigned i = 0; i < n; ++i) {
        if (fds[i].revents & POLLNVAL) return fail(EINVAL);
        if (fds[i].revents && event_bulk) gpiod_line_bulk_add(event_bulk, bulk->lines[i]);
    }
    return 1;
}

int gpiod_line_event_wait(struct gpiod_line* line, const struct timespec* timeout)
{
    gpiod_line_bulk bulk = GPIOD_LINE_BULK_INITIALIZER;
    gpiod_line_bulk_add(&bulk, line);
    return gpiod_line_event_wait_bulk(&bulk, timeout, nullptr);
}

int gpiod_line_event_get_fd(struct gpiod_line* line)
{
    Call call;
    return event_fd_locked(line);
}

// The pipes carry struct gpiod_line_event as is, so these read them directly.
int gpiod_line_event_read_fd_multiple(int fd, struct gpiod_line_event* events, unsigned int num_events)
{
    if (!events || num_events == 0) return fail(EINVAL);
    num_events = std::min(num_events, max_events_per_read);
    const ssize_t rd = read(fd, events, num_events * sizeof *events);
    if (rd < 0) return -1;
    if (size_t(rd) < sizeof *events) return fail(EIO);
    return int(size_t(rd) / sizeof *events);
}

int gpiod_line_event_read_fd(int fd, struct gpiod_line_event* event)
{
    return gpiod_line_event_read_fd_multiple(fd, event, 1) < 0 ? -1 : 0;
}

int gpiod_line_event_read_multiple(struct gpiod_line* line, struct gpiod_line_event* events, unsigned int num_events)
{
    const int fd = gpiod_line_event_get_fd(line);
    if (fd < 0) return -1;
    return gpiod_line_event_read_fd_multiple(fd, events, num_events);
}

int gpiod_line_event_read(struct gpiod_line* line, struct gpiod_line_event* event)
{
    return gpiod_line_event_read_multiple(line, event, 1) < 0 ? -1 : 0;
}

struct gpiod_line* gpiod_line_get(const char* device, unsigned int offset)
{
    gpiod_chip* chip = gpiod_chip_open_lookup(device);
    if (!chip) return nullptr;
    gpiod_line* line = gpiod_chip_get_line(chip, offset);
    if (!line) {
        const int err = errno;
        gpiod_chip_close(chip);
        errno = err;
    }
    return line;
}

struct gpiod_line* gpiod_line_find(const char* name)
{
    std::vector<std::string> names;
    {
        Call call;
        ensure_loaded(st());
        for (const Chip& c : st().chips) names.push_back(c.name);
    }
    for (const std::string& n : names) {
        gpiod_chip* chip = gpiod_chip_open_by_name(n.c_str());
        if (!chip) continue;
        if (gpiod_line* line = gpiod_chip_find_line(chip, name)) return line;
        gpiod_chip_close(chip);
    }
    return fail_null<gpiod_line>(ENOENT);
}

void gpiod_line_close_chip(struct gpiod_line* line) { gpiod_chip_close(gpiod_line_get_chip(line)); }

struct gpiod_chip* gpiod_line_get_chip(struct gpiod_line* line) { return line->chip; }

// Iterators: every configured chip, then every line of a chip.
struct gpiod_chip_iter* gpiod_chip_iter_new(void)
{
    std::vector<std::string> names;
    {
        Call call;
        ensure_loaded(st());
        for (const Chip& c : st().chips) names.push_back(c.name);
    }
    auto* iter = new gpiod_chip_iter;
    for (const std::string& n : names)
        if (gpiod_chip* chip = gpiod_chip_open_by_name(n.c_str())) iter->chips.push_back(chip);
    return iter;
}

void gpiod_chip_iter_free_noclose(struct gpiod_chip_iter* iter)
{
    if (!iter) return;
    for (size_t i = iter->next; i < iter->chips.size(); ++i) gpiod_chip_close(iter->chips[i]);
    delete iter;
}

void gpiod_chip_iter_free(struct gpiod_chip_iter* iter)
{
    if (!iter) return;
    if (iter->next > 0 && iter->next <= iter->chips.size()) gpiod_chip_close(iter->chips[iter->next - 1]);
    gpiod_chip_iter_free_noclose(iter);
}

struct gpiod_chip* gpiod_chip_iter_next_noclose(struct gpiod_chip_iter* iter)
{
    return iter->next < iter->chips.size() ? iter->chips[iter->next++] : nullptr;
}

struct gpiod_chip* gpiod_chip_iter_next(struct gpiod_chip_iter* iter)
{
    if (iter->next > 0 && iter->next <= iter->chips.size()) {
        gpiod_chip_close(iter->chips[iter->next - 1]);
        iter->chips[iter->next - 1] = nullptr;
    }
    return gpiod_chip_iter_next_noclose(iter);
}

struct gpiod_line_iter* gpiod_line_iter_new(struct gpiod_chip* chip)
{
    if (!chip) return fail_null<gpiod_line_iter>(EINVAL);
    auto* iter = new gpiod_line_iter;
    for (unsigned i = 0; i < chip->num_lines; ++i) {
        gpiod_line* line = gpiod_chip_get_line(chip, i);
        if (!line) {
            const int err = errno;
            delete iter;
            return fail_null<gpiod_line_iter>(err);
        }
        iter->lines.push_back(line);
    }
    return iter;
}

void gpiod_line_iter_free(struct gpiod_line_iter* iter) { delete iter; }

struct gpiod_line* gpiod_line_iter_next(struct gpiod_line_iter* iter)
{
    return iter->next < iter->lines.size() ? iter->lines[iter->next++] : nullptr;
}

}  // extern "C"
