// file_reader.cpp — see file_reader.hpp.
#include "io/file_reader.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace axcam {

std::string size_text(uint64_t bytes)
{
    static const char* const units[] = {"GiB", "MiB", "KiB"};
    for (int k = 0; k < 3; ++k) {
        const uint64_t unit = uint64_t(1) << (10 * (3 - k));
        if (bytes >= unit && bytes % unit == 0) return std::to_string(bytes / unit) + " " + units[k];
    }
    return std::to_string(bytes) + " bytes";
}

void throw_too_large(const std::string& path, const ReadLimit& limit)
{
    throw std::runtime_error(path + ": larger than the " + size_text(limit.bytes) + " " + limit.what + " may be");
}

FileReader::FileReader(const std::string& path, const ReadLimit& limit) : path_(path), limit_(limit)
{
    // A FIFO blocks here until a writer opens it, as for any reader of a FIFO.
    fd_ = open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) throw std::runtime_error(path + ": cannot open: " + std::strerror(errno));
    struct stat st;
    if (fstat(fd_, &st) != 0 || S_ISDIR(st.st_mode)) {
        const int cause = S_ISDIR(st.st_mode) ? EISDIR : errno;
        close(fd_);
        throw std::runtime_error(path + ": cannot read: " + std::strerror(cause));
    }
    if (S_ISREG(st.st_mode)) {
        size_ = uint64_t(st.st_size);
        if (size_ > limit_.bytes) {
            close(fd_);
            throw_too_large(path_, limit_);
        }
    }
}

FileReader::~FileReader() { close(fd_); }

size_t FileReader::read(char* buf, size_t n)
{
    // One byte past the cap at most: enough to know the file is too large,
    // however endless what feeds it (/dev/zero, a FIFO).
    n = size_t(std::min<uint64_t>(n, limit_.bytes - consumed_ + 1));
    ssize_t got;
    do got = ::read(fd_, buf, n);
    while (got < 0 && errno == EINTR);
    if (got < 0) throw std::runtime_error(path_ + ": cannot read: " + std::strerror(errno));
    consumed_ += uint64_t(got);
    if (consumed_ > limit_.bytes) throw_too_large(path_, limit_);
    return size_t(got);
}

std::string read_file(const std::string& path, const ReadLimit& limit)
{
    FileReader in(path, limit);
    std::string text;
    text.reserve(size_t(in.size()));
    char buf[1 << 16];
    while (const size_t n = in.read(buf, sizeof buf)) text.append(buf, n);
    return text;
}

// ---- progress -------------------------------------------------------------------

namespace {

double now_s()
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

ReadProgress::ReadProgress(const FileReader& reader, std::function<std::string()> detail)
    : reader_(reader), detail_(std::move(detail)), terminal_(isatty(STDERR_FILENO)), start_s_(now_s()),
      next_s_(start_s_ + 1)
{
}

ReadProgress::~ReadProgress()
{
    if (drawn_) std::fputc('\n', stderr);
}

void ReadProgress::update()
{
    if (!terminal_) return;
    const double t = now_s();
    if (t < next_s_) return;
    next_s_ = t + 1;
    draw();
}

void ReadProgress::finish()
{
    if (drawn_) draw();
}

void ReadProgress::draw()
{
    const double mb = double(reader_.consumed()) / 1e6;
    char line[160];
    if (reader_.size())
        std::snprintf(line, sizeof line, "reading %s: %.0f%% of %.0f MB", reader_.path().c_str(),
                      100.0 * double(reader_.consumed()) / double(reader_.size()), double(reader_.size()) / 1e6);
    else
        std::snprintf(line, sizeof line, "reading %s: %.0f MB", reader_.path().c_str(), mb);
    const std::string more = detail_ ? detail_() : "";
    // \r and "erase to the end of the line": the line is redrawn in place
    std::fprintf(stderr, "\r%s%s%s, %.0f s\033[K", line, more.empty() ? "" : ", ", more.c_str(), now_s() - start_s_);
    std::fflush(stderr);
    drawn_ = true;
}

}  // namespace axcam
