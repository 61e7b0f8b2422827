// json_parser.cpp — see json_parser.hpp. Recursive descent; the depth is
// bounded by kMaxJsonDepth, so is the recursion.
#include "io/json_parser.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace axcam {

bool ByteSource::refill()
{
    if (!in_) return false;
    if (progress_) progress_->update();
    buf_.resize(1 << 16);
    const size_t n = in_->read(&buf_[0], buf_.size());
    p_ = buf_.data();
    end_ = p_ + n;
    if (n == 0) in_ = nullptr;  // the end: a terminal or FIFO is not read again
    return n > 0;
}

uint64_t ByteSource::skip_blanks(size_t& line, size_t& column)
{
    uint64_t n = 0;
    do {
        for (; p_ < end_; ++p_, ++n) {
            const char c = *p_;
            if (c == '\n') ++line, column = 1;
            else if (c == ' ' || c == '\t' || c == '\r') ++column;
            else return n;
        }
    } while (refill());
    return n;
}

namespace {

using json = nlohmann::json;

// No JSON writer writes a number this long; a longer one would make the
// token as large as the file.
constexpr size_t kMaxNumberLength = 4096;

// "'x'", "byte 0x01", "the end of the file": a byte as a message shows it.
std::string shown(int c)
{
    if (c < 0) return "the end of the file";
    char s[16];
    if (c > 0x20 && c < 0x7f) std::snprintf(s, sizeof s, "'%c'", c);
    else std::snprintf(s, sizeof s, "byte 0x%02X", unsigned(c));
    return s;
}

bool is_digit(int c) { return c >= '0' && c <= '9'; }

class Parser {
public:
    Parser(ByteSource& in, json::json_sax_t& h, const std::string& where) : in_(in), h_(h), where_(where) {}

    void text()
    {
        space();
        value(0);
        space();
        if (peek() != -1) fail("unexpected " + shown(peek()) + " after the end of the JSON value");
    }

private:
    // The next byte (-1 at the end), and taking it; line and column follow.
    int peek()
    {
        const int c = in_.peek();
        if (c == 0) not_text();
        return c;
    }
    void take(int c)
    {
        in_.skip();
        ++offset_;
        if (c == '\n') ++line_, column_ = 1;
        else ++column_;
    }
    void expect(char c, const char* what)
    {
        if (peek() != c) fail(std::string("expected ") + what + ", found " + shown(peek()));
        take(c);
    }
    void space() { offset_ += in_.skip_blanks(line_, column_); }

    [[noreturn]] void fail(const std::string& what) const
    {
        throw std::runtime_error(where_ + ": invalid JSON: line " + std::to_string(line_) + ", column " +
                                 std::to_string(column_) + ": " + what);
    }
    [[noreturn]] void not_text() const
    {
        throw std::runtime_error(where_ + ": not a text file (a NUL byte at offset " + std::to_string(offset_) + ")");
    }

    void value(size_t depth);
    void container(size_t depth, bool object);
    void key();
    void literal(const char* word);
    void string(std::string& out);
    void escape(std::string& out);
    unsigned hex4();
    void utf8(std::string& out);
    void number();
    void convert();

    ByteSource& in_;
    json::json_sax_t& h_;
    const std::string& where_;
    size_t line_ = 1, column_ = 1;
    uint64_t offset_ = 0;
    std::string token_;  // the string or number at hand
};

void Parser::value(size_t depth)
{
    const int c = peek();
    switch (c) {
    case '{': return container(depth + 1, true);
    case '[': return container(depth + 1, false);
    case '"':
        string(token_);
        h_.string(token_);
        return;
    case 't':
        literal("true");
        h_.boolean(true);
        return;
    case 'f':
        literal("false");
        h_.boolean(false);
        return;
    case 'n':
        literal("null");
        h_.null();
        return;
    default:
        if (c == '-' || is_digit(c)) return number();
        fail("expected a value, found " + shown(c));
    }
}

// An object or an array: its members or elements, then the closing bracket.
void Parser::container(size_t depth, bool object)
{
    if (depth > kMaxJsonDepth) fail("nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
    const char close = object ? '}' : ']';
    take(object ? '{' : '[');
    object ? h_.start_object(std::size_t(-1)) : h_.start_array(std::size_t(-1));
    space();
    if (peek() == close) take(close);
    else
        for (;;) {
            if (object) key();
            value(depth);
            space();
            const int c = peek();
            if (c != ',' && c != close)
                fail(std::string("expected ',' or '") + close + "' after " + (object ? "a member" : "an element") +
                     ", found " + shown(c));
            take(c);
            if (c == close) break;
            space();
        }
    object ? h_.end_object() : h_.end_array();
}

// A member's key and its colon.
void Parser::key()
{
    if (peek() != '"') fail("expected a key (a string in double quotes), found " + shown(peek()));
    string(token_);
    h_.key(token_);
    space();
    expect(':', "':' after the key");
    space();
}

void Parser::literal(const char* word)
{
    for (const char* w = word; *w; ++w) {
        if (peek() != *w) fail("expected a value (" + std::string(word) + "?), found " + shown(peek()));
        take(*w);
    }
}

void Parser::string(std::string& out)
{
    out.clear();
    take('"');
    for (;;) {
        const int c = peek();
        if (c == '"') break;
        if (c < 0) fail("the file ends inside a string");
        if (c < 0x20) fail("a control character (" + shown(c) + ") in a string: write it as \\u00XX");
        if (c == '\\') {
            take(c);
            escape(out);
        } else if (c < 0x80) {
            out.push_back(char(c));
            take(c);
        } else {
            utf8(out);
        }
    }
    take('"');
}

void Parser::escape(std::string& out)
{
    const int c = peek();
    static const char from[] = "\"\\/bfnrt", to[] = "\"\\/\b\f\n\r\t";
    for (int k = 0; from[k]; ++k)
        if (c == from[k]) {
            out.push_back(to[k]);
            take(c);
            return;
        }
    if (c != 'u') fail("unknown escape \\" + std::string(1, char(c > 0x20 && c < 0x7f ? c : '?')));
    take(c);
    unsigned cp = hex4();
    if (cp >= 0xDC00 && cp <= 0xDFFF) fail("a low surrogate \\u escape without the high one before it");
    if (cp >= 0xD800 && cp <= 0xDBFF) {
        expect('\\', "the low surrogate's \\u after a high surrogate");
        expect('u', "the low surrogate's \\u after a high surrogate");
        const unsigned low = hex4();
        if (low < 0xDC00 || low > 0xDFFF) fail("a high surrogate \\u escape without its low one");
        cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
    }
    // UTF-8: 1 to 4 bytes
    if (cp < 0x80) out.push_back(char(cp));
    else if (cp < 0x800) out += {char(0xC0 | cp >> 6), char(0x80 | (cp & 0x3F))};
    else if (cp < 0x10000) out += {char(0xE0 | cp >> 12), char(0x80 | (cp >> 6 & 0x3F)), char(0x80 | (cp & 0x3F))};
    else
        out += {char(0xF0 | cp >> 18), char(0x80 | (cp >> 12 & 0x3F)), char(0x80 | (cp >> 6 & 0x3F)),
                char(0x80 | (cp & 0x3F))};
}

unsigned Parser::hex4()
{
    unsigned v = 0;
    for (int k = 0; k < 4; ++k) {
        const int c = peek();
        const int d = is_digit(c) ? c - '0' : (c | 0x20) >= 'a' && (c | 0x20) <= 'f' ? (c | 0x20) - 'a' + 10 : -1;
        if (d < 0) fail("\\u needs four hex digits, found " + shown(c));
        v = v * 16 + unsigned(d);
        take(c);
    }
    return v;
}

// One UTF-8 sequence (RFC 3629): no overlong forms, no surrogates, at most U+10FFFF.
void Parser::utf8(std::string& out)
{
    const int lead = peek();
    const int n = lead >= 0xC2 && lead <= 0xDF ? 1
                : lead >= 0xE0 && lead <= 0xEF ? 2
                : lead >= 0xF0 && lead <= 0xF4 ? 3 : 0;  // continuation bytes to follow
    if (!n) fail("not UTF-8 text (" + shown(lead) + " in a string)");
    int lo = 0x80, hi = 0xBF;  // the second byte's range
    if (lead == 0xE0) lo = 0xA0;
    if (lead == 0xED) hi = 0x9F;
    if (lead == 0xF0) lo = 0x90;
    if (lead == 0xF4) hi = 0x8F;
    out.push_back(char(lead));
    take(lead);
    for (int k = 0; k < n; ++k) {
        const int c = peek();
        if (c < lo || c > hi) fail("not UTF-8 text (" + shown(c) + " in a string)");
        out.push_back(char(c));
        take(c);
        lo = 0x80, hi = 0xBF;
    }
}

void Parser::number()
{
    token_.clear();
    auto digits = [&] {
        if (!is_digit(peek())) fail("expected a digit in the number, found " + shown(peek()));
        for (int c = peek(); is_digit(c); c = peek()) {
            if (token_.size() == kMaxNumberLength)
                fail("a number longer than " + std::to_string(kMaxNumberLength) + " characters");
            token_.push_back(char(c));
            take(c);
        }
    };
    auto sign = [&](char a, char b) {
        const int c = peek();
        if (c == a || c == b) token_.push_back(char(c)), take(c);
    };
    sign('-', '-');
    if (peek() == '0') token_.push_back('0'), take('0');
    else digits();
    if (peek() == '.') {
        token_.push_back('.'), take('.');
        digits();
    }
    if (peek() == 'e' || peek() == 'E') {
        token_.push_back('e'), take(peek());
        sign('+', '-');
        digits();
    }
    convert();
}

// Integers stay integers (a timestamp in ns needs all 64 bits), as in
// nlohmann's parser; others, and integers beyond 64 bits, are doubles.
void Parser::convert()
{
    const char *first = token_.data(), *last = first + token_.size();
    if (token_.find_first_of(".e") == std::string::npos) {
        if (token_[0] == '-') {
            int64_t i;
            if (std::from_chars(first, last, i).ec == std::errc()) {
                h_.number_integer(i);
                return;
            }
        } else {
            uint64_t u;
            if (std::from_chars(first, last, u).ec == std::errc()) {
                h_.number_unsigned(u);
                return;
            }
        }
    }
    double d = 0;
    if (std::from_chars(first, last, d).ec == std::errc::result_out_of_range) {
        d = std::strtod(first, nullptr);  // 0 or a subnormal if it underflows: kept
        if (!std::isfinite(d)) fail("the number " + token_ + " is beyond the range of a double");
    }
    h_.number_float(d, token_);
}

}  // namespace

void parse_json(ByteSource& in, json::json_sax_t& handler, const std::string& where)
{
    Parser(in, handler, where).text();
}

}  // namespace axcam
