// output_set.cpp — see output_set.hpp.
#include "io/output_set.hpp"

#include <sys/stat.h>

#include <filesystem>
#include <stdexcept>

#include "core/errors.hpp"

namespace axcam {

namespace fs = std::filesystem;

namespace {

// What names one file: device and inode if it exists, else the absolute
// path with links followed (a dangling link names the file it would create).
std::string output_identity(const std::string& path)
{
    struct stat st;
    if (stat(path.c_str(), &st) == 0) return "#" + std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
    std::error_code ec;
    fs::path p = fs::absolute(path, ec);
    for (int hops = 0; hops < 40 && fs::is_symlink(fs::symlink_status(p, ec)); ++hops) {
        const fs::path next = fs::read_symlink(p, ec);
        if (ec) break;
        p = next.is_absolute() ? next : p.parent_path() / next;
    }
    const fs::path canonical = fs::weakly_canonical(p, ec);
    return (ec ? p.lexically_normal() : canonical).string();
}

}  // namespace

void write_text_atomic(const std::string& path, const std::string& bytes)
{
    check_axc(axc_write_file(path.c_str(), bytes.data(), bytes.size()), path);
}

bool same_output(const std::string& a, const std::string& b) { return output_identity(a) == output_identity(b); }

OutputSet::~OutputSet()
{
    std::lock_guard<std::mutex> lock(mutex_);
    discard_staged();
}

void OutputSet::add(const std::string& path, const std::string& bytes)
{
    std::lock_guard<std::mutex> lock(mutex_);
    const std::string identity = output_identity(path);
    for (const Staged& s : staged_)
        if (s.identity == identity)
            throw std::invalid_argument(path + ": written twice by one command" +
                                        (s.path == path ? std::string() : " (also as " + s.path + ")"));
    HeldSignals held;  // the temporary is guarded as soon as it exists
    axc_staged_file* file = nullptr;
    check_axc(axc_stage_file(&file, path.c_str(), bytes.data(), bytes.size()), path);
    const char* temp = axc_staged_temp_path(file);
    staged_.push_back({path, identity, file, !temp, temp ? guard_temporary(temp) : nullptr});
}

void OutputSet::commit_one(Staged& s)
{
    axc_staged_file* file = s.file;
    s.file = nullptr;
    const int err = axc_commit_file(file);
    release_temporary(s.guard);
    check_axc(err, s.path);
}

void OutputSet::commit()
{
    std::lock_guard<std::mutex> lock(mutex_);
    HeldSignals held;  // a stop waits: the set lands whole
    try {
        // Devices and FIFOs first: their write can fail, a rename hardly.
        for (Staged& s : staged_)
            if (s.in_place) commit_one(s);
        for (Staged& s : staged_)
            if (!s.in_place) commit_one(s);
    } catch (...) {
        discard_staged();
        throw;
    }
    staged_.clear();
}

void OutputSet::discard_staged()
{
    // Last staged first, so that a folder made for several files goes with the last.
    for (auto it = staged_.rbegin(); it != staged_.rend(); ++it) {
        axc_discard_file(it->file);
        release_temporary(it->guard);
    }
    staged_.clear();
}

}  // namespace axcam
