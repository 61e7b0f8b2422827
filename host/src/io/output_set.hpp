// output_set.hpp — how the host tool writes files: through the runtime's one
// writer (axc_write_file, docs/promises.md "Writing files"), one file at a
// time or all the outputs of one command together ("All outputs or none").
//
// A command that writes several files computes everything, adds each file
// to an OutputSet as it is ready (staged: written to a temporary beside its
// path, or kept for a device), and commits the set once everything has
// succeeded. If any step fails before the commit, the set's destructor
// discards what was staged: no output path has changed, no temporary is left
// (nor when the process is stopped by SIGINT, SIGTERM or SIGHUP meanwhile:
// io/interrupt_cleanup.hpp).
#pragma once

#include <mutex>
#include <string>
#include <vector>

#include "axcam.h"
#include "io/interrupt_cleanup.hpp"

namespace axcam {

// Writes bytes to path as axc_write_file does: a regular file (or none yet)
// replaced atomically, missing folders created, a replaced file's mode kept;
// a symbolic link followed; a device or FIFO written in place; a folder
// refused. On failure std::runtime_error naming path and the cause
// (strerror), and path as it was.
void write_text_atomic(const std::string& path, const std::string& bytes);

// Whether a and b name the same file (after "." and "..", and the symbolic
// links of the parts that exist).
bool same_output(const std::string& a, const std::string& b);

class OutputSet {
public:
    OutputSet() = default;
    ~OutputSet();  // discards what was not committed
    OutputSet(const OutputSet&) = delete;
    OutputSet& operator=(const OutputSet&) = delete;

    // Stages bytes for path (axc_stage_file); nothing at path changes before
    // commit(). Throws std::invalid_argument if the set already has a file
    // for the same path (same_output), std::runtime_error naming path and
    // the cause if it cannot be staged. Safe from several threads.
    void add(const std::string& path, const std::string& bytes);

    // Writes every staged file: devices and FIFOs first (the one write that
    // can still fail, e.g. a full device), then the renames. On failure
    // std::runtime_error naming the file and the cause; the files not yet
    // committed are discarded.
    void commit();

private:
    struct Staged {
        std::string path, identity;
        axc_staged_file* file;
        bool in_place;       // a device or FIFO: no temporary
        GuardedTemp* guard;  // the temporary, for a stop by a signal
    };
    void commit_one(Staged& s);
    void discard_staged();  // with mutex_ held

    CleanupScope cleanup_;
    std::mutex mutex_;
    std::vector<Staged> staged_;
};

}  // namespace axcam
