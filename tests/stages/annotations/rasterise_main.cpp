// Test-only: labelme shapes through pillow_shape_mask, for
// scripts/check_labelme_pil.py. Reads {"width", "height", "shapes": [{"type":
// "polygon"|"rectangle"|"circle", "points": [[x, y], ...]}, ...]} on stdin and
// writes each shape's mask, width * height bytes of 0 or 1 row by row, to
// stdout, one after another.
#include <cstdio>
#include <exception>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "stages/annotations/annotations.hpp"

int main() {
    using chromasweep::annotations::ShapeType;
    try {
        const nlohmann::json in = nlohmann::json::parse(std::cin);
        const cv::Size size(in.at("width").get<int>(), in.at("height").get<int>());
        std::string out;
        for (const auto& s : in.at("shapes")) {
            const std::string t = s.at("type").get<std::string>();
            if (t != "polygon" && t != "rectangle" && t != "circle") throw std::runtime_error("unknown shape type " + t);
            const ShapeType type = t == "polygon" ? ShapeType::polygon : t == "rectangle" ? ShapeType::rectangle : ShapeType::circle;
            std::vector<cv::Point2d> points;
            for (const auto& p : s.at("points")) points.emplace_back(p.at(0).get<double>(), p.at(1).get<double>());
            const cv::Mat m = chromasweep::annotations::pillow_shape_mask(type, points, size);
            for (int y = 0; y < m.rows; ++y) out.append(reinterpret_cast<const char*>(m.ptr<unsigned char>(y)), static_cast<std::size_t>(m.cols));
        }
        std::fwrite(out.data(), 1, out.size(), stdout);
        return 0;
    } catch (const std::exception& e) {
        std::cerr << "annotations_rasterise: " << e.what() << "\n";
        return 1;
    }
}
