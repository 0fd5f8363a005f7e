// Datasets of box objects in every format, for tests that must read the same
// mask back from each.
#include <stdexcept>
#include <string>

#include "stages/annotations/annotations.hpp"

namespace chromasweep::annotations {
namespace {

using nlohmann::json;

void check_box(const BoxObject& b, cv::Size size, const char* what) {
    if (b.box.width < 1 || b.box.height < 1 || b.box.x < 0 || b.box.y < 0 || b.box.x + b.box.width > size.width ||
        b.box.y + b.box.height > size.height)
        throw std::invalid_argument(std::string(what) + ": box (" + std::to_string(b.box.x) + ", " + std::to_string(b.box.y) + ") " +
                                    std::to_string(b.box.width) + "x" + std::to_string(b.box.height) + " is empty or not inside the " +
                                    std::to_string(size.width) + "x" + std::to_string(size.height) + " image");
}

const ClassInfo& class_of(const BoxObject& b, const ClassSet& classes, const char* what) {
    const ClassInfo* c = classes.find(b.label);
    if (!c) throw std::invalid_argument(std::string(what) + ": label " + std::to_string(b.label) + " is not a class (" + classes.names() + ")");
    return *c;
}

}  // namespace

cv::Mat paint_boxes(cv::Size size, const std::vector<BoxObject>& boxes) {
    cv::Mat out(size, CV_8UC1, cv::Scalar(0));
    for (const BoxObject& b : boxes) {
        check_box(b, size, "paint_boxes");
        out(b.box).setTo(b.label);
    }
    return out;
}

json coco_json(const std::vector<std::pair<std::string, cv::Size>>& images, const std::vector<std::vector<BoxObject>>& objects,
               const ClassSet& classes) {
    if (images.size() != objects.size()) throw std::invalid_argument("coco_json: one list of objects per image");
    check_classes(classes);
    for (std::size_t i = 0; i < classes.classes.size(); ++i)
        if (classes.classes[i].value != i + 1)
            throw std::invalid_argument("coco_json: class values must be 1..N (COCO readers number categories by rank), '" +
                                        classes.classes[i].name + "' is " + std::to_string(classes.classes[i].value));
    json out = {{"info", {{"description", "chromasweep box dataset"}}}, {"images", json::array()}, {"annotations", json::array()},
                {"categories", json::array()}};
    for (const ClassInfo& c : classes.classes) out["categories"].push_back({{"id", c.value}, {"name", c.name}, {"supercategory", "object"}});
    std::int64_t id = 0;
    for (std::size_t i = 0; i < images.size(); ++i) {
        const cv::Size size = images[i].second;
        out["images"].push_back({{"id", i + 1}, {"file_name", images[i].first}, {"width", size.width}, {"height", size.height}});
        for (const BoxObject& b : objects[i]) {
            check_box(b, size, "coco_json");
            class_of(b, classes, "coco_json");
            ++id;
            const cv::Rect& r = b.box;
            json seg;
            bool crowd = false;
            switch ((id - 1) % 3) {
                case 0:  // frPoly of the pixel corners is exactly the box: each column x..x+w-1 gets boundary rows y and y+h
                    seg = json::array({json::array({r.x, r.y, r.x + r.width, r.y, r.x + r.width, r.y + r.height, r.x, r.y + r.height})});
                    break;
                case 1:
                case 2: {
                    cv::Mat m(size, CV_8UC1, cv::Scalar(0));
                    m(r).setTo(1);
                    const Rle rle = rle_encode(m);
                    seg = {{"size", {size.height, size.width}}};
                    if ((id - 1) % 3 == 1)
                        seg["counts"] = rle_to_string(rle);
                    else
                        seg["counts"] = rle.counts;
                    crowd = true;
                    break;
                }
            }
            out["annotations"].push_back({{"id", id},
                                          {"image_id", i + 1},
                                          {"category_id", b.label},
                                          {"segmentation", std::move(seg)},
                                          {"area", r.area()},
                                          {"bbox", {r.x, r.y, r.width, r.height}},
                                          {"iscrowd", crowd ? 1 : 0}});
        }
    }
    return out;
}

json labelme_json(const std::string& image_path, cv::Size size, const std::vector<BoxObject>& boxes, const ClassSet& classes) {
    json shapes = json::array();
    for (std::size_t i = 0; i < boxes.size(); ++i) {
        const BoxObject& b = boxes[i];
        check_box(b, size, "labelme_json");
        const ClassInfo& c = class_of(b, classes, "labelme_json");
        // Pillow fills from vertex to vertex inclusive: the last pixel's
        // coordinates are the corners.
        const double x0 = b.box.x, y0 = b.box.y, x1 = b.box.x + b.box.width - 1, y1 = b.box.y + b.box.height - 1;
        const bool polygon = i % 2 == 0;
        json points = polygon ? json::array({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}) : json::array({{x0, y0}, {x1, y1}});
        shapes.push_back({{"label", c.name},
                          {"points", std::move(points)},
                          {"group_id", nullptr},
                          {"description", ""},
                          {"shape_type", polygon ? "polygon" : "rectangle"},
                          {"flags", json::object()}});
    }
    return {{"version", "5.2.1"},     {"flags", json::object()},  {"shapes", std::move(shapes)}, {"imagePath", image_path},
            {"imageData", nullptr}, {"imageHeight", size.height}, {"imageWidth", size.width}};
}

}  // namespace chromasweep::annotations
