// interrupt_cleanup.hpp — temporary files that a stop by SIGINT, SIGTERM or
// SIGHUP removes (docs/promises.md, "All outputs or none"): OutputSet's
// staged files, which would otherwise outlive a Ctrl-C during a long run.
//
// While a CleanupScope exists, each of those signals whose action is the
// default (the process ends) gets a handler that removes the guarded
// temporaries, then ends the process by the same signal. A signal whose action
// someone else chose (ignored, or handled as axcam capture does) is left
// alone. Within a HeldSignals scope a stop waits for the scope's end, so that
// staging a file (create, then guard) and committing a set are never cut in
// half.
#pragma once

namespace axcam {

class CleanupScope {
public:
    CleanupScope();
    ~CleanupScope();  // the last one restores the signals' actions
    CleanupScope(const CleanupScope&) = delete;
    CleanupScope& operator=(const CleanupScope&) = delete;
};

class HeldSignals {
public:
    HeldSignals();
    ~HeldSignals();  // a stop that arrived meanwhile happens here
    HeldSignals(const HeldSignals&) = delete;
    HeldSignals& operator=(const HeldSignals&) = delete;
};

struct GuardedTemp;
// path is removed if a signal stops the process before release_temporary.
// Call within a CleanupScope; any thread.
GuardedTemp* guard_temporary(const char* path);
// The file was renamed or removed: no longer the handler's.
void release_temporary(GuardedTemp* guard);

}  // namespace axcam
