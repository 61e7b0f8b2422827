// json_parser.hpp — the JSON syntax (RFC 8259) read from a stream of bytes,
// handed to a SAX handler (nlohmann's json_sax_t interface) as it is read.
//
// Why not nlohmann's own parser: it keeps every byte of whitespace it skips
// (for its messages) until the next string or number, so a file of blanks
// costs as much memory as its size, and it reads through an iterator a byte
// at a time. This one keeps only the token at hand: memory does not grow with
// the file, whatever it holds.
//
// Refused, with "FILE: invalid JSON: line L, column C: what": anything that
// is not JSON; strings that are not UTF-8 (or hold a lone surrogate escape);
// numbers beyond a double's range; nesting deeper than kMaxJsonDepth. A NUL
// byte, which no JSON text holds, is "FILE: not a text file (a NUL byte at
// offset N)": binary data (an image, /dev/zero).
#pragma once

#include <cstddef>
#include <string>

#include <nlohmann/json.hpp>

#include "io/file_reader.hpp"

namespace axcam {

constexpr size_t kMaxJsonDepth = 64;

// The bytes to parse: a file through its capped reader (progress->update()
// at each chunk; may be null), or a text already in memory.
class ByteSource {
public:
    ByteSource(FileReader& in, ReadProgress* progress) : in_(&in), progress_(progress) {}
    explicit ByteSource(const std::string& text) : p_(text.data()), end_(text.data() + text.size()) {}

    // The next byte, or -1 at the end.
    int peek() { return p_ < end_ || refill() ? static_cast<unsigned char>(*p_) : -1; }
    void skip() { ++p_; }
    // Skips blanks (space, tab, CR, LF), counting the lines and the column
    // after them; returns how many bytes it skipped.
    uint64_t skip_blanks(size_t& line, size_t& column);

private:
    bool refill();

    const char* p_ = nullptr;
    const char* end_ = nullptr;
    FileReader* in_ = nullptr;
    ReadProgress* progress_ = nullptr;
    std::string buf_;
};

// Parses one JSON text from in, calling the handler's events; where names
// it in messages (the file's path). Throws std::runtime_error.
void parse_json(ByteSource& in, nlohmann::json::json_sax_t& handler, const std::string& where);

}  // namespace axcam
