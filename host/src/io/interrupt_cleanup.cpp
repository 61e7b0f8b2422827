// interrupt_cleanup.cpp — see interrupt_cleanup.hpp. The handler only reads
// lock-free atomics and immutable strings and calls unlink, sigaction and
// raise, all async-signal-safe.
#include "io/interrupt_cleanup.hpp"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <mutex>
#include <string>

namespace axcam {

// A node of the list the handler walks: pushed at the head, never unlinked
// while a handler may run, freed when the last CleanupScope ends.
struct GuardedTemp {
    const std::string path;
    std::atomic<bool> live{true};
    GuardedTemp* next = nullptr;
};

namespace {

constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP};
constexpr int kCount = int(sizeof kStopSignals / sizeof kStopSignals[0]);

static_assert(std::atomic<GuardedTemp*>::is_always_lock_free && std::atomic<int>::is_always_lock_free &&
                  std::atomic<bool>::is_always_lock_free,
              "the signal handler needs lock-free atomics");

std::atomic<GuardedTemp*> guarded{nullptr};
std::atomic<int> held{0}, pending{0};

std::mutex scopes_mutex;  // guards what follows
int scopes = 0;
struct sigaction previous[kCount];
bool installed[kCount];

void remove_guarded()
{
    for (GuardedTemp* t = guarded.load(); t; t = t->next)
        if (t->live.load()) unlink(t->path.c_str());
}

// Removes the temporaries and ends the process by sig, as its default action
// would have (in the handler, sig is blocked: it arrives on return).
void stop_by(int sig)
{
    remove_guarded();
    struct sigaction dfl = {};
    dfl.sa_handler = SIG_DFL;
    sigemptyset(&dfl.sa_mask);
    sigaction(sig, &dfl, nullptr);
    raise(sig);
}

// pending first, held second (HeldSignals' end reads them the other way):
// a stop is never lost, at worst both end the process.
extern "C" void on_stop(int sig)
{
    pending.store(sig);
    if (held.load() == 0) stop_by(sig);
}

void install()
{
    struct sigaction sa = {};
    sa.sa_handler = on_stop;
    sa.sa_flags = SA_RESTART;
    sigemptyset(&sa.sa_mask);
    for (int s : kStopSignals) sigaddset(&sa.sa_mask, s);
    for (int k = 0; k < kCount; ++k) {
        installed[k] = sigaction(kStopSignals[k], nullptr, &previous[k]) == 0 &&
                       !(previous[k].sa_flags & SA_SIGINFO) && previous[k].sa_handler == SIG_DFL &&
                       sigaction(kStopSignals[k], &sa, nullptr) == 0;
    }
}

void uninstall()
{
    for (int k = 0; k < kCount; ++k)
        if (installed[k]) sigaction(kStopSignals[k], &previous[k], nullptr);
    for (GuardedTemp* t = guarded.exchange(nullptr); t;) {
        GuardedTemp* next = t->next;
        delete t;
        t = next;
    }
    pending.store(0);
}

}  // namespace

CleanupScope::CleanupScope()
{
    std::lock_guard<std::mutex> lock(scopes_mutex);
    if (scopes++ == 0) install();
}

CleanupScope::~CleanupScope()
{
    std::lock_guard<std::mutex> lock(scopes_mutex);
    if (--scopes == 0) uninstall();
}

HeldSignals::HeldSignals() { held.fetch_add(1); }

HeldSignals::~HeldSignals()
{
    if (held.fetch_sub(1) == 1 && pending.load() != 0) stop_by(pending.load());
}

GuardedTemp* guard_temporary(const char* path)
{
    GuardedTemp* t = new GuardedTemp{path};
    t->next = guarded.load();
    while (!guarded.compare_exchange_weak(t->next, t)) {
    }
    return t;
}

void release_temporary(GuardedTemp* guard)
{
    if (guard) guard->live.store(false);
}

}  // namespace axcam
