// json_reader.hpp — strict JSON reading for every JSON file the host tool
// reads (docs/promises.md, "Reading files"): the syntax of json_parser.hpp,
// files no larger than their ReadLimit (file_reader.hpp), read in chunks, and
// no duplicate key in any object, which nlohmann's parser (like most) lets
// through, the last one winning: "cam.json: lens.image_width: duplicate key".
//
// parse_json_file builds the document; a reader of large files (the
// observations) passes its own SAX handler to sax_parse_file instead and
// builds its result directly (observations_reader.hpp).
#pragma once

#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/file_reader.hpp"

namespace axcam {

// Where a SAX handler is in the document, for the messages ("views[2].corners[7]"),
// and the keys seen in each open object, to refuse a duplicate.
class JsonPath {
public:
    explicit JsonPath(std::string file) : file_(std::move(file)) {}

    void value();                    // a value starts here (the next element, in an array)
    void open(bool object);          // the value just started is an object or array: enter it
    void key(const std::string& k);  // the next member's key; refuses a duplicate
    void close();                    // leave the innermost object or array

    size_t depth() const { return frames_.size(); }
    // The current value's place: "" for the top level, "lens.cx", "views[2].corners[7]".
    std::string str() const;
    const std::string& file() const { return file_; }
    // throws std::runtime_error "FILE: PLACE: what" (no PLACE at the top level)
    [[noreturn]] void reject(const std::string& what) const;

private:
    struct Frame {
        bool object = false;
        bool started = false;    // a member or element has begun
        size_t index = 0;        // arrays: the current element
        std::string key;         // objects: the current member
        std::set<std::string> keys;
    };
    std::string file_;
    std::vector<Frame> frames_;
};

// The base of the readers' SAX handlers: the place in the document.
class StrictJsonHandler : public nlohmann::json::json_sax_t {
public:
    explicit StrictJsonHandler(std::string file) : path_(std::move(file)) {}
    bool parse_error(std::size_t position, const std::string& last_token,
                     const nlohmann::json::exception& e) override;

protected:
    JsonPath path_;
};

// Runs handler over the file (parse_json, json_parser.hpp), calling
// progress->update() as it reads (may be null).
void sax_parse_file(FileReader& in, nlohmann::json::json_sax_t& handler, ReadProgress* progress = nullptr);

// The document in path, strictly read; the default limit is for the small
// JSON files (truth, manifest, patterns, reports).
nlohmann::json parse_json_file(const std::string& path, const ReadLimit& limit = {64 << 20, "a JSON file"});

// The same for a text already in memory; where names it in messages.
nlohmann::json parse_json_text(const std::string& text, const std::string& where);

}  // namespace axcam
