// LabelMe JSON: labelme's shapes_to_label over shape_to_mask, the shapes
// drawn by pillow_draw.cpp's rules.
#include <algorithm>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "stages/annotations/annotations.hpp"
#include "stages/annotations/detail.hpp"

namespace chromasweep::annotations {
namespace {

using detail::fail;
using nlohmann::json;

struct Shape {
    std::string label;
    std::string type_name;  // as written; "polygon" when absent or null (labelme's default)
    std::vector<cv::Point2d> points;
};

std::string shape_name(std::size_t index, const std::string& label) { return "shape " + std::to_string(index) + " '" + label + "'"; }

const json& shapes_of(const json& j, const std::filesystem::path& file) {
    if (!j.is_object()) fail(file, "a LabelMe file is a JSON object");
    const auto it = j.find("shapes");
    if (it == j.end()) fail(file, "no 'shapes': not a LabelMe file");
    if (!it->is_array()) fail(file, "'shapes' is " + detail::show(*it) + ", not a list");
    return *it;
}

Shape parse_shape(const json& s, std::size_t index, const std::filesystem::path& file) {
    const std::string where = "shape " + std::to_string(index);
    if (!s.is_object()) fail(file, where + " is " + detail::show(s) + ", not an object");
    Shape out;
    const auto label = s.find("label");
    if (label == s.end() || !label->is_string()) fail(file, where + ": 'label' is missing or not a string");
    out.label = label->get<std::string>();
    const std::string named = shape_name(index, out.label);
    const auto type = s.find("shape_type");
    if (type == s.end() || type->is_null())
        out.type_name = "polygon";
    else if (type->is_string())
        out.type_name = type->get<std::string>();
    else
        fail(file, named + ": 'shape_type' is " + detail::show(*type) + ", not a string");
    const auto points = s.find("points");
    if (points == s.end() || !points->is_array()) fail(file, named + ": 'points' is missing or not a list");
    for (std::size_t k = 0; k < points->size(); ++k) {
        const json& p = (*points)[k];
        std::optional<double> x, y;
        if (p.is_array() && p.size() == 2) {
            x = detail::as_finite(p[0]);
            y = detail::as_finite(p[1]);
        }
        if (!x || !y) fail(file, named + ": point " + std::to_string(k) + " is " + detail::show(p) + ", not [x, y]");
        out.points.emplace_back(*x, *y);
    }
    return out;
}

}  // namespace

cv::Mat labelme_mask(const std::filesystem::path& file, const ClassSet& classes, cv::Size photo_size) {
    const json j = detail::read_json_file(file);
    const json& shapes = shapes_of(j, file);
    std::optional<std::int64_t> w, h;
    if (const auto it = j.find("imageWidth"); it != j.end()) w = detail::as_integer(*it);
    if (const auto it = j.find("imageHeight"); it != j.end()) h = detail::as_integer(*it);
    if (!w || !h || *w < 0 || *h < 0) fail(file, "'imageWidth' and 'imageHeight' must both be given, as non-negative integers");
    if (*w != photo_size.width || *h != photo_size.height)
        fail(file, "imageWidth x imageHeight is " + std::to_string(*w) + "x" + std::to_string(*h) + ", the photo is " +
                       std::to_string(photo_size.width) + "x" + std::to_string(photo_size.height));
    cv::Mat out(photo_size, CV_8UC1, cv::Scalar(0));
    for (std::size_t i = 0; i < shapes.size(); ++i) {
        const Shape s = parse_shape(shapes[i], i, file);
        const std::string named = shape_name(i, s.label);
        ShapeType type;
        if (s.type_name == "polygon") {
            type = ShapeType::polygon;
            if (s.points.size() < 3) fail(file, named + ": a polygon needs more than 2 points, it has " + std::to_string(s.points.size()));
        } else if (s.type_name == "rectangle" || s.type_name == "circle") {
            type = s.type_name == "rectangle" ? ShapeType::rectangle : ShapeType::circle;
            if (s.points.size() != 2)
                fail(file, named + ": a " + s.type_name + " has exactly 2 points, it has " + std::to_string(s.points.size()));
        } else if (s.type_name == "line" || s.type_name == "linestrip" || s.type_name == "point" || s.type_name == "points") {
            fail(file, named + ": shape_type '" + s.type_name + "' has no area (only polygon, rectangle and circle shapes make a mask)");
        } else {
            fail(file, named + ": shape_type '" + s.type_name + "' is not supported (polygon, rectangle, circle)");
        }
        const ClassInfo* c = classes.find(s.label);
        if (!c) fail(file, named + ": label '" + s.label + "' is not a class (known: " + classes.names() + ")");
        for (std::size_t k = 0; k < s.points.size(); ++k) {
            const cv::Point2d& p = s.points[k];
            if (p.x < 0 || p.x > *w || p.y < 0 || p.y > *h)
                fail(file, named + ": point " + std::to_string(k) + " (" + detail::show(p.x) + ", " + detail::show(p.y) +
                               ") is outside the image [0, " + std::to_string(*w) + "] x [0, " + std::to_string(*h) + "]");
        }
        out.setTo(c->value, pillow_shape_mask(type, s.points, photo_size));
    }
    return out;
}

std::vector<std::string> labelme_labels(const std::filesystem::path& file) {
    const json j = detail::read_json_file(file);
    const json& shapes = shapes_of(j, file);
    std::vector<std::string> out;
    for (std::size_t i = 0; i < shapes.size(); ++i) {
        const json& s = shapes[i];
        const auto label = s.is_object() ? s.find("label") : s.end();
        if (!s.is_object() || label == s.end() || !label->is_string())
            fail(file, "shape " + std::to_string(i) + ": 'label' is missing or not a string");
        const std::string l = label->get<std::string>();
        if (std::find(out.begin(), out.end(), l) == out.end()) out.push_back(l);
    }
    return out;
}

}  // namespace chromasweep::annotations
