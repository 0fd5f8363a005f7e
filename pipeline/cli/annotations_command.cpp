#include "pipeline/cli/annotations_command.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pipeline/scaleout/run_folder.hpp"
#include "stages/annotations/annotated_photo.hpp"
#include "stages/annotations/annotations.hpp"
#include "stages/detail/random.hpp"

namespace chromasweep::cli {
namespace {

namespace fs = std::filesystem;
constexpr int kBadInput = 2;

struct Rng {
    detail::SplitMix64 g;
    double uniform() { return (static_cast<double>(g.next() >> 11) + 0.5) * 0x1.0p-53; }
    int below(int n) { return static_cast<int>(uniform() * n); }
    double gaussian() { return std::sqrt(-2.0 * std::log(uniform())) * std::cos(2.0 * 3.14159265358979323846 * uniform()); }
};

const ClassSet& made_classes() {
    static const ClassSet set{{{1, "forklift", std::array<std::uint8_t, 3>{235, 190, 20}},
                               {2, "vest", std::array<std::uint8_t, 3>{250, 110, 20}},
                               {3, "bin", std::array<std::uint8_t, 3>{30, 90, 200}}}};
    return set;
}

void write_png(const fs::path& file, const cv::Mat& rgb_or_grey) {
    cv::Mat out;  // a new buffer: converting into a shallow copy would swap the caller's channels
    if (rgb_or_grey.channels() == 3) cv::cvtColor(rgb_or_grey, out, cv::COLOR_RGB2BGR);
    else out = rgb_or_grey;
    if (!cv::imwrite(file.string(), out)) throw std::runtime_error(file.string() + ": cannot write");
}

}  // namespace

int make_dataset_command(const MakeDatasetArgs& a) {
    if (a.photos < 2 || a.photos > 1000) {
        std::cerr << "chromasweep: make-dataset --photos: 2 to 1000\n";
        return kBadInput;
    }
    const fs::path out = a.out;
    const ClassSet& classes = made_classes();
    const cv::Size size(160, 120);
    Rng rng{{a.seed}};
    std::vector<std::pair<std::string, cv::Size>> records;
    std::vector<std::vector<annotations::BoxObject>> objects;
    for (const char* f : {"png", "voc", "labelme", "coco"}) fs::create_directories(out / f / "images");
    fs::create_directories(out / "png" / "labels");
    fs::create_directories(out / "voc" / "labels");
    for (int i = 0; i < a.photos; ++i) {
        const std::string name = "photo" + std::to_string(100 + i);
        std::vector<annotations::BoxObject> boxes;
        const int n = 2 + rng.below(3);
        for (int k = 0; k < n; ++k) {
            const int w = 20 + rng.below(50), h = 16 + rng.below(40);
            const int x = rng.below(size.width - w), y = rng.below(size.height - h);
            boxes.push_back({static_cast<std::uint8_t>(1 + rng.below(3)), cv::Rect(x, y, w, h)});  // may overlap: later paints over earlier
        }
        const cv::Mat mask = annotations::paint_boxes(size, boxes);
        cv::Mat rgb(size, CV_8UC3);
        for (int y = 0; y < size.height; ++y)
            for (int x = 0; x < size.width; ++x) {
                const std::uint8_t l = mask.at<std::uint8_t>(y, x);
                const double shade = 0.55 + 0.45 * (1.0 - static_cast<double>(y) / size.height) + 0.05 * std::sin(x * 0.3);
                std::array<double, 3> base{110.0 + 30 * std::sin(x * 0.07 + i), 105.0 + 25 * std::cos(y * 0.05), 100.0};
                if (l != 0)
                    for (int c = 0; c < 3; ++c) base[static_cast<std::size_t>(c)] = classes.find(l)->colour->at(static_cast<std::size_t>(c));
                for (int c = 0; c < 3; ++c)
                    rgb.at<cv::Vec3b>(y, x)[c] = static_cast<std::uint8_t>(std::clamp(std::lround(base[static_cast<std::size_t>(c)] * shade + 6 * rng.gaussian()), 0L, 255L));
            }
        for (const char* f : {"png", "voc", "labelme", "coco"}) write_png(out / f / "images" / (name + ".png"), rgb);
        write_png(out / "png" / "labels" / (name + ".png"), mask);
        annotations::write_voc_mask(out / "voc" / "labels" / (name + ".png"), mask, classes);
        scaleout::write_atomically(out / "labelme" / "images" / (name + ".json"),
                                   annotations::labelme_json(name + ".png", size, boxes, classes).dump(2) + "\n");
        records.emplace_back(name + ".png", size);
        objects.push_back(boxes);
    }
    scaleout::write_atomically(out / "coco" / "annotations.json", annotations::coco_json(records, objects, classes).dump(1) + "\n");
    for (const char* f : {"png", "voc", "labelme"}) scaleout::write_atomically(out / f / "classes.json", annotations::classes_file_text(classes));
    std::cout << "made " << a.photos << " photos of " << classes.names() << " in " << out.string()
              << "/{png,voc,labelme,coco}: the same masks as index PNGs, VOC palette PNGs, LabelMe JSON and one COCO file\n";
    return 0;
}

int export_annotations_command(const ExportAnnotationsArgs& a) {
    try {
        const fs::path root = a.dataset;
        std::error_code ec;
        if (!fs::is_directory(root / "images", ec) || !fs::is_directory(root / "labels", ec))
            throw std::runtime_error(root.string() + ": expected DATASET/images/ and DATASET/labels/ (index masks)");
        const std::vector<fs::path> images = annotations::list_photos(root / "images");
        if (images.empty()) throw std::runtime_error((root / "images").string() + ": no photos");
        annotations::PhotoSource s;
        s.format = annotations::Format::Png;
        if (!a.classes.empty()) s.classes = a.classes;
        else if (fs::is_regular_file(root / "classes.json", ec)) s.classes = root / "classes.json";
        s.image = images.front();
        const ClassSet classes = classes_or_wheel(annotations::photo_classes(s));
        if (a.to == "coco") {
            nlohmann::json coco = {{"images", nlohmann::json::array()}, {"annotations", nlohmann::json::array()}, {"categories", nlohmann::json::array()}};
            for (const auto& c : classes.classes) coco["categories"].push_back({{"id", c.value}, {"name", c.name}});
            std::int64_t ann_id = 0;
            for (std::size_t i = 0; i < images.size(); ++i) {
                s.image = images[i];
                const LabelledImage img = annotations::read_annotated_photo(s);
                if (const int ignored = cv::countNonZero(img.labels == kIgnoreLabel); ignored > 0)
                    throw std::runtime_error(annotations::annotation_path(s).string() + ": " + std::to_string(ignored) +
                                             " pixels are labelled 255 (ignore), which COCO cannot say (they would become background); "
                                             "--to voc keeps them");
                coco["images"].push_back({{"id", i + 1}, {"file_name", images[i].filename().string()}, {"width", img.rgb.cols}, {"height", img.rgb.rows}});
                for (const auto& c : classes.classes) {
                    const cv::Mat binary = img.labels == c.value;
                    if (cv::countNonZero(binary) == 0) continue;
                    const annotations::Rle rle = annotations::rle_encode(binary);
                    coco["annotations"].push_back({{"id", ++ann_id},
                                                   {"image_id", i + 1},
                                                   {"category_id", c.value},
                                                   {"iscrowd", 0},
                                                   {"area", annotations::rle_area(rle)},
                                                   {"segmentation", {{"size", {rle.h, rle.w}}, {"counts", annotations::rle_to_string(rle)}}}});
                }
            }
            if (fs::path(a.out).has_parent_path()) fs::create_directories(fs::path(a.out).parent_path());
            scaleout::write_atomically(a.out, coco.dump() + "\n");
            std::cout << "wrote " << images.size() << " images, " << ann_id << " annotations (compressed RLE), " << classes.classes.size() << " categories to " << a.out << '\n';
        } else {
            fs::create_directories(a.out);
            for (const auto& image : images) {
                s.image = image;
                const LabelledImage img = annotations::read_annotated_photo(s);
                annotations::write_voc_mask(fs::path(a.out) / (image.stem().string() + ".png"), img.labels, classes);
            }
            std::cout << "wrote " << images.size() << " Pascal VOC palette masks to " << a.out << '\n';
        }
        return 0;
    } catch (const std::exception& e) {
        std::cerr << "chromasweep: " << e.what() << '\n';
        return kBadInput;
    }
}

}  // namespace chromasweep::cli
