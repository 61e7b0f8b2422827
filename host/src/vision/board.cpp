// board.cpp — see board.hpp.
#include "vision/board.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include <opencv2/aruco/dictionary.hpp>

namespace axcam {

int aruco_dictionary_id(const std::string& name)
{
    struct Entry {
        const char* name;
        int id;
    };
    static const Entry table[] = {
        {"DICT_4X4_50", cv::aruco::DICT_4X4_50},     {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
        {"DICT_4X4_250", cv::aruco::DICT_4X4_250},   {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
        {"DICT_5X5_50", cv::aruco::DICT_5X5_50},     {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
        {"DICT_5X5_250", cv::aruco::DICT_5X5_250},   {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
        {"DICT_6X6_50", cv::aruco::DICT_6X6_50},     {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
        {"DICT_6X6_250", cv::aruco::DICT_6X6_250},   {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
        {"DICT_7X7_50", cv::aruco::DICT_7X7_50},     {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
        {"DICT_7X7_250", cv::aruco::DICT_7X7_250},   {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
        {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL},
    };
    for (const Entry& e : table)
        if (name == e.name) return e.id;
    return -1;
}

BoardSpec parse_board(const std::string& spec)
{
    auto bad = [&](const std::string& why) {
        return std::invalid_argument("--board '" + spec + "': " + why +
                                     " (checkerboard:COLSxROWS:SQUARE, charuco:COLSxROWS:SQUARE[:MARKER[:DICT]] or "
                                     "aprilgrid:COLSxROWS:TAG:SPACING)");
    };
    std::vector<std::string> parts;
    size_t start = 0;
    for (size_t i = 0; i <= spec.size(); ++i)
        if (i == spec.size() || spec[i] == ':') {
            parts.push_back(spec.substr(start, i - start));
            start = i + 1;
        }
    BoardSpec b;
    if (parts[0] == "checkerboard") b.kind = BoardSpec::Checkerboard;
    else if (parts[0] == "charuco") b.kind = BoardSpec::Charuco;
    else if (parts[0] == "aprilgrid") b.kind = BoardSpec::AprilGrid;
    else throw bad("unknown board kind '" + parts[0] + "'");
    const size_t min_parts = b.kind == BoardSpec::AprilGrid ? 4 : 3;
    const size_t max_parts = b.kind == BoardSpec::Charuco ? 5 : min_parts;
    if (parts.size() < min_parts || parts.size() > max_parts) throw bad("wrong number of fields");
    auto number = [&](const std::string& s, const std::string& why) {
        char* end = nullptr;
        const double v = std::strtod(s.c_str(), &end);
        if (s.empty() || *end || !std::isfinite(v) || !(v > 0)) throw bad(why);
        return v;
    };
    auto length = [&](const std::string& s, const char* what) {
        return number(s, std::string(what) + " must be a length > 0 in metres");
    };
    char tail = 0;
    if (b.kind == BoardSpec::AprilGrid) {
        // COLSxROWS counts tags; the corner grid has two corners per tag along each axis
        int tags_c = 0, tags_r = 0;
        if (std::sscanf(parts[1].c_str(), "%dx%d%c", &tags_c, &tags_r, &tail) != 2 || tags_c < 1 || tags_r < 1 ||
            tags_c > kAprilTags36h11 || tags_r > kAprilTags36h11)
            throw bad("COLSxROWS must be two integers >= 1 (tags), e.g. 6x6");
        if (tags_c * tags_r > kAprilTags36h11)
            throw bad(std::to_string(tags_c * tags_r) + " tags, but AprilTag 36h11 has only " +
                      std::to_string(kAprilTags36h11));
        b.cols = 2 * tags_c;
        b.rows = 2 * tags_r;
        b.square_m = length(parts[2], "TAG");
        b.spacing = number(parts[3], "SPACING must be the gap between tags as a fraction of the tag, 0 < SPACING <= 1");
        if (b.spacing > 1) throw bad("SPACING must be the gap between tags as a fraction of the tag, 0 < SPACING <= 1");
        return b;
    }
    if (std::sscanf(parts[1].c_str(), "%dx%d%c", &b.cols, &b.rows, &tail) != 2 || b.cols < 2 || b.rows < 2 ||
        b.cols > 1000 || b.rows > 1000)
        throw bad("COLSxROWS must be two integers >= 2 (inner corners), e.g. 14x10");
    b.square_m = length(parts[2], "SQUARE");
    if (b.kind == BoardSpec::Charuco) {
        b.marker_m = parts.size() > 3 ? length(parts[3], "MARKER") : 0.7 * b.square_m;
        if (!(b.marker_m < b.square_m)) throw bad("MARKER must be smaller than SQUARE");
        if (parts.size() > 4) b.dictionary = parts[4];
        if (aruco_dictionary_id(b.dictionary) < 0) throw bad("unknown dictionary '" + b.dictionary + "'");
        // every white square carries a marker: the dictionary must have enough
        const int markers = ((b.cols + 1) * (b.rows + 1) + 1) / 2;
        const size_t last = b.dictionary.rfind('_');
        const int size = std::atoi(b.dictionary.c_str() + last + 1);
        if (b.dictionary != "DICT_ARUCO_ORIGINAL" && size < markers)
            throw bad("dictionary " + b.dictionary + " has fewer than the " + std::to_string(markers) +
                      " markers the board needs");
    }
    return b;
}

}  // namespace axcam
