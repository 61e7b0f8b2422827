// file_reader.hpp — reading one input file with a size cap, for every reader of
// the host tool (docs/promises.md, "Reading files"). Whatever the path names
// (a regular file, a FIFO or pipe, a device such as /dev/zero), no more than
// the cap is read: a regular file larger than it is refused before reading,
// anything else once the cap is passed, with the message
// "obs.json: larger than the 1 GiB an observations file may be".
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace axcam {

// The most a reader takes from one file, and what the message calls the file.
struct ReadLimit {
    uint64_t bytes;
    const char* what;  // "an observations file"
};

// "1 GiB", "64 MiB", "64 KiB", "100 bytes": the cap as the messages say it.
std::string size_text(uint64_t bytes);

// "PATH: larger than the 1 GiB an observations file may be"
[[noreturn]] void throw_too_large(const std::string& path, const ReadLimit& limit);

// One file read in order, in chunks; std::runtime_error naming the file when
// it cannot be opened or read, or holds more than the limit.
class FileReader {
public:
    FileReader(const std::string& path, const ReadLimit& limit);
    ~FileReader();
    FileReader(const FileReader&) = delete;
    FileReader& operator=(const FileReader&) = delete;

    // Up to n bytes into buf; 0 at the end of the file.
    size_t read(char* buf, size_t n);

    const std::string& path() const { return path_; }
    uint64_t consumed() const { return consumed_; }
    uint64_t size() const { return size_; }  // a regular file's size; 0 if unknown (FIFO, device)

private:
    std::string path_;
    ReadLimit limit_;
    int fd_ = -1;
    uint64_t consumed_ = 0, size_ = 0;
};

// The whole file (at most limit.bytes).
std::string read_file(const std::string& path, const ReadLimit& limit);

// Reports the progress of a long read on stderr, redrawn in place, when
// stderr is a terminal (as calibrate's iterations): nothing for the first
// second, then a line a second, "reading dense.json: 45% of 83 MB, 560000
// corners, 2 s", and the final figures at finish(). detail() gives the words
// after the size ("560000 corners"; may be empty).
class ReadProgress {
public:
    ReadProgress(const FileReader& reader, std::function<std::string()> detail);
    ~ReadProgress();  // ends the line it drew, if any
    void update();    // cheap: looks at the clock, draws at most once a second
    void finish();    // the whole file read: the final figures, if a line was drawn

private:
    void draw();

    const FileReader& reader_;
    std::function<std::string()> detail_;
    bool terminal_;
    double start_s_, next_s_;
    bool drawn_ = false;
};

}  // namespace axcam
