// observations_reader.cpp — see observations_reader.hpp.
#include "io/observations_reader.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>

#include "io/json_reader.hpp"

namespace axcam {

namespace {

// What the value at a place in the file is to the reader; skip: a field the
// format does not define, checked as JSON and dropped.
enum class Slot { skip, root, width, height, views, view, name, corners, corner, coordinate };

// The message when the value at a slot has the wrong type.
std::string expected(Slot s)
{
    switch (s) {
    case Slot::root: return "expected a JSON object at the top level";
    case Slot::width:
    case Slot::height:
    case Slot::coordinate: return "expected a number";
    case Slot::views:
    case Slot::corners: return "expected an array";
    case Slot::view: return "expected an object";
    case Slot::name: return "expected a string";
    case Slot::corner: return "expected [X, Y, u, v]";
    case Slot::skip: break;
    }
    return "";
}

// The first corner, in file order, whose (a, b) an earlier corner of the view
// has: {later, earlier}; {0, 0} if none. Sorted copies of the keys (24 bytes
// a corner, for as long as one view is checked).
std::pair<size_t, size_t> first_repeat(const std::vector<Corner>& c, double Corner::*a, double Corner::*b)
{
    struct Key {
        double a, b;
        uint32_t i;
        bool operator<(const Key& o) const { return a != o.a ? a < o.a : b != o.b ? b < o.b : i < o.i; }
    };
    std::vector<Key> keys(c.size());
    for (size_t i = 0; i < c.size(); ++i) keys[i] = {c[i].*a, c[i].*b, uint32_t(i)};
    std::sort(keys.begin(), keys.end());
    std::pair<size_t, size_t> found{0, 0};
    for (size_t k = 1; k < keys.size(); ++k)
        if (keys[k].a == keys[k - 1].a && keys[k].b == keys[k - 1].b && (!found.first || keys[k].i < found.first))
            found = {keys[k].i, keys[k - 1].i};
    return found;
}

std::string two(const char* a, double x, const char* b, double y)
{
    char s[96];
    std::snprintf(s, sizeof s, "(%s %.9g, %s %.9g)", a, x, b, y);
    return s;
}

// A corner listed twice counts twice: the fit looks surer than it is (its
// uncertainty shrinks by sqrt(2) for a repeated view). Two corners at one
// pixel, or one board point at two pixels, contradict each other.
void refuse_repeats(const std::string& file, size_t index, const View& v)
{
    const auto pixel = first_repeat(v.corners, &Corner::u, &Corner::v);
    const auto point = first_repeat(v.corners, &Corner::X, &Corner::Y);
    if (!pixel.first && !point.first) return;
    const bool by_pixel = pixel.first && (!point.first || pixel.first <= point.first);
    const auto [later, earlier] = by_pixel ? pixel : point;
    const Corner &p = v.corners[later], &q = v.corners[earlier];
    std::string what = "corners[" + std::to_string(later) + "] ";
    const std::string other = "corners[" + std::to_string(earlier) + "]";
    if (p.X == q.X && p.Y == q.Y && p.u == q.u && p.v == q.v)
        what += "repeats " + other +
                ": a corner given twice would count twice, and the calibration look surer than it is";
    else if (by_pixel)
        what += "has the pixel " + two("u", p.u, "v", p.v) + " of " + other +
                " with another board point: one pixel sees one board point";
    else
        what += "repeats the board point " + two("X", p.X, "Y", p.Y) + " of " + other +
                " at another pixel: a view sees each board point once";
    throw std::runtime_error(file + ": views[" + std::to_string(index) + "] (" + v.name + "): " + what);
}

// Builds the Observations from the parser's events: each value's slot
// follows from its parent's slot and its key.
class ObservationsHandler : public StrictJsonHandler {
public:
    using StrictJsonHandler::StrictJsonHandler;
    Observations result;
    size_t corners = 0;  // so far, for the progress line

    bool null() override { return scalar(begin(), "null"); }
    bool boolean(bool) override { return scalar(begin(), "boolean"); }
    bool number_integer(number_integer_t v) override { return number(double(v)); }
    bool number_unsigned(number_unsigned_t v) override { return number(double(v)); }
    bool number_float(number_float_t v, const string_t&) override { return number(v); }
    bool string(string_t& s) override
    {
        const Slot slot = begin();
        if (slot != Slot::name) return scalar(slot, "string");
        result.views.back().name = std::move(s);
        has_name_ = true;
        return true;
    }
    bool binary(binary_t&) override { return scalar(begin(), "binary"); }
    bool key(string_t& k) override
    {
        path_.key(k);
        key_ = std::move(k);
        return true;
    }
    bool start_object(std::size_t) override;
    bool start_array(std::size_t) override;
    bool end_object() override;
    bool end_array() override;

private:
    Slot begin();
    bool scalar(Slot s, const char* type);
    bool number(double d);
    bool open(Slot s, bool object);
    [[noreturn]] void wrong(Slot s, const char* type) const { path_.reject(expected(s) + ", got " + type); }

    std::vector<Slot> open_;  // the slots of the open objects and arrays
    std::string key_;
    size_t coordinates_ = 0;  // elements of the corner being read
    double corner_[5] = {0, 0, 0, 0, 0};
    bool has_width_ = false, has_height_ = false, has_views_ = false, has_name_ = false, has_corners_ = false;
};

// The slot of the value that starts now.
Slot ObservationsHandler::begin()
{
    path_.value();
    if (open_.empty()) return Slot::root;
    switch (open_.back()) {
    case Slot::root:
        return key_ == "image_width" ? Slot::width
             : key_ == "image_height" ? Slot::height
             : key_ == "views" ? Slot::views : Slot::skip;
    case Slot::views: return Slot::view;
    case Slot::view: return key_ == "name" ? Slot::name : key_ == "corners" ? Slot::corners : Slot::skip;
    case Slot::corners: return Slot::corner;
    case Slot::corner:  // [X, Y, u, v] or [X, Y, u, v, sigma_px]; a sixth is counted, then skipped
        return coordinates_++ < 5 ? Slot::coordinate : Slot::skip;
    default: return Slot::skip;
    }
}

// A value other than a number or a name: only where the format has none.
bool ObservationsHandler::scalar(Slot s, const char* type)
{
    if (s != Slot::skip) wrong(s, type);
    return true;
}

bool ObservationsHandler::number(double d)
{
    const Slot s = begin();
    if (s == Slot::coordinate) {
        if (coordinates_ == 5 && !(d >= 0 && d < 1e6)) path_.reject("expected sigma_px, a number >= 0 (px; 0: unknown)");
        corner_[coordinates_ - 1] = d;
    } else if (s == Slot::width || s == Slot::height) {
        if (!(d >= 1 && d <= 1e6 && d == std::floor(d))) path_.reject("expected a positive integer (at most 1000000)");
        (s == Slot::width ? result.image_width : result.image_height) = int(d);
        (s == Slot::width ? has_width_ : has_height_) = true;
    } else if (s != Slot::skip) {
        wrong(s, "number");
    }
    return true;
}

bool ObservationsHandler::open(Slot s, bool object)
{
    path_.open(object);
    open_.push_back(s);
    return true;
}

bool ObservationsHandler::start_object(std::size_t)
{
    const Slot s = begin();
    if (s == Slot::view) {
        result.views.emplace_back();
        has_name_ = has_corners_ = false;
    } else if (s != Slot::root && s != Slot::skip) {
        wrong(s, "object");
    }
    return open(s, true);
}

bool ObservationsHandler::start_array(std::size_t)
{
    const Slot s = begin();
    if (s == Slot::views) has_views_ = true;
    else if (s == Slot::corners) has_corners_ = true;
    else if (s == Slot::corner) coordinates_ = 0, corner_[4] = 0;
    else if (s != Slot::skip) wrong(s, "array");
    return open(s, false);
}

bool ObservationsHandler::end_object()
{
    const Slot s = open_.back();
    open_.pop_back();
    path_.close();  // the place is now the object's own
    if (s == Slot::view) {
        if (!has_name_) path_.reject("missing field \"name\"");
        if (!has_corners_) path_.reject("missing field \"corners\"");
        refuse_repeats(path_.file(), result.views.size() - 1, result.views.back());
    } else if (s == Slot::root) {
        if (!has_width_) path_.reject("missing field \"image_width\"");
        if (!has_height_) path_.reject("missing field \"image_height\"");
        if (!has_views_) path_.reject("missing field \"views\"");
    }
    return true;
}

bool ObservationsHandler::end_array()
{
    const Slot s = open_.back();
    open_.pop_back();
    path_.close();
    if (s == Slot::corner) {
        if (coordinates_ != 4 && coordinates_ != 5)
            path_.reject("expected [X, Y, u, v], got " + std::to_string(coordinates_) +
                         " elements (or [X, Y, u, v, sigma_px])");
        result.views.back().corners.push_back({corner_[0], corner_[1], corner_[2], corner_[3], corner_[4]});
        ++corners;
    }
    return true;
}

}  // namespace

Observations read_observations(const std::string& path, const ReadLimit& limit)
{
    FileReader in(path, limit);
    ObservationsHandler h(path);
    ReadProgress progress(in, [&] { return std::to_string(h.corners) + " corners"; });
    sax_parse_file(in, h, &progress);
    progress.finish();
    return std::move(h.result);
}

}  // namespace axcam
