// json_reader.cpp — see json_reader.hpp.
#include "io/json_reader.hpp"

#include <stdexcept>

#include "io/json_parser.hpp"

namespace axcam {

using nlohmann::json;

// ---- where in the document --------------------------------------------------------

void JsonPath::value()
{
    if (frames_.empty()) return;
    Frame& f = frames_.back();
    if (!f.object) {
        f.index += f.started;
        f.started = true;
    }
}

void JsonPath::open(bool object)
{
    frames_.push_back(Frame{});
    frames_.back().object = object;
}

void JsonPath::key(const std::string& k)
{
    Frame& f = frames_.back();
    f.key = k;
    f.started = true;
    if (!f.keys.insert(k).second) reject("duplicate key (a field may be given once)");
}

void JsonPath::close() { frames_.pop_back(); }

std::string JsonPath::str() const
{
    std::string s;
    for (const Frame& f : frames_) {
        if (!f.started) break;
        if (f.object) s += (s.empty() ? "" : ".") + f.key;
        else s += "[" + std::to_string(f.index) + "]";
    }
    return s;
}

void JsonPath::reject(const std::string& what) const
{
    const std::string where = str();
    throw std::runtime_error(file_ + ": " + (where.empty() ? "" : where + ": ") + what);
}

// parse_json reports the syntax itself; nlohmann's parser, which calls this, is not used.
bool StrictJsonHandler::parse_error(std::size_t, const std::string&, const json::exception& e)
{
    throw std::runtime_error(path_.file() + ": invalid JSON: " + e.what());
}

// ---- the document ------------------------------------------------------------------

namespace {

// The document, built as nlohmann's own DOM parser builds it; the keys go
// through path_, which refuses a duplicate.
class DomBuilder : public StrictJsonHandler {
public:
    using StrictJsonHandler::StrictJsonHandler;
    json root;

    bool null() override { return put(nullptr); }
    bool boolean(bool v) override { return put(v); }
    bool number_integer(number_integer_t v) override { return put(v); }
    bool number_unsigned(number_unsigned_t v) override { return put(v); }
    bool number_float(number_float_t v, const string_t&) override { return put(v); }
    bool string(string_t& v) override { return put(std::move(v)); }
    bool binary(binary_t& v) override { return put(json::binary(std::move(v))); }
    bool start_object(std::size_t) override { return open(json::object(), true); }
    bool start_array(std::size_t) override { return open(json::array(), false); }
    bool key(string_t& k) override
    {
        path_.key(k);
        key_ = std::move(k);
        return true;
    }
    bool end_object() override { return close(); }
    bool end_array() override { return close(); }

private:
    // Where the value that starts now goes.
    json& place()
    {
        path_.value();
        if (open_.empty()) return root;
        json& c = *open_.back();
        return c.is_array() ? c.emplace_back() : c[key_];
    }
    bool put(json v)
    {
        place() = std::move(v);
        return true;
    }
    bool open(json container, bool object)
    {
        json& p = place();
        path_.open(object);
        p = std::move(container);
        open_.push_back(&p);  // stays valid: only the innermost container grows
        return true;
    }
    bool close()
    {
        path_.close();
        open_.pop_back();
        return true;
    }

    std::vector<json*> open_;
    std::string key_;
};

}  // namespace

void sax_parse_file(FileReader& in, json::json_sax_t& handler, ReadProgress* progress)
{
    ByteSource source(in, progress);
    parse_json(source, handler, in.path());
}

json parse_json_file(const std::string& path, const ReadLimit& limit)
{
    FileReader in(path, limit);
    DomBuilder b(path);
    sax_parse_file(in, b);
    return std::move(b.root);
}

json parse_json_text(const std::string& text, const std::string& where)
{
    DomBuilder b(where);
    ByteSource source(text);
    parse_json(source, b, where);
    return std::move(b.root);
}

}  // namespace axcam
