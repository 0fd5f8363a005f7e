#include "stages/annotations/annotated_photo.hpp"

#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <tuple>

#include "stages/annotations/annotations.hpp"
#include "stages/photo.hpp"

namespace chromasweep::annotations {
namespace {

// A parsed COCO file, once a process while the file is unchanged.
std::shared_ptr<const CocoFile> cached_coco(const std::filesystem::path& file) {
    static std::mutex mutex;
    static std::map<std::string, std::tuple<std::uintmax_t, std::filesystem::file_time_type, std::shared_ptr<const CocoFile>>> cache;
    std::error_code ec;
    const auto size = std::filesystem::file_size(file, ec);
    if (ec) throw std::runtime_error(file.string() + ": cannot read the COCO file (" + ec.message() + ")");
    const auto time = std::filesystem::last_write_time(file, ec);
    {
        std::lock_guard lock(mutex);
        const auto it = cache.find(file.string());
        if (it != cache.end() && std::get<0>(it->second) == size && std::get<1>(it->second) == time) return std::get<2>(it->second);
    }
    auto parsed = read_coco(file);  // outside the lock: a slow parse does not hold up other files
    std::lock_guard lock(mutex);
    if (cache.size() > 16) cache.clear();
    cache[file.string()] = {size, time, parsed};
    return parsed;
}

const CocoImage& coco_record(const CocoFile& coco, const PhotoSource& s) {
    const CocoImage* rec = coco_find_image(coco, s.image);
    if (!rec)
        throw std::runtime_error(s.annotations.string() + ": no image record for " + s.image.filename().string() +
                                 " (records are matched by file_name, from its last path component)");
    return *rec;
}

}  // namespace

const ClassSet& voc_classes() {
    static const ClassSet set = [] {
        static const char* const names[] = {"aeroplane", "bicycle", "bird",  "boat",        "bottle", "bus",   "car",  "cat",   "chair", "cow",
                                            "diningtable", "dog",   "horse", "motorbike",   "person", "pottedplant", "sheep", "sofa", "train", "tvmonitor"};
        ClassSet s;
        for (std::uint8_t v = 1; v <= 20; ++v) s.classes.push_back({v, names[v - 1], voc_colour(v)});
        return s;
    }();
    return set;
}

std::filesystem::path annotation_path(const PhotoSource& s) {
    const auto dataset = s.image.parent_path().parent_path();
    const std::string stem = s.image.stem().string();
    switch (s.format) {
        case Format::Png: return label_path_for(s.image);
        case Format::Voc:
            if (s.image.parent_path().filename() == "JPEGImages") return dataset / "SegmentationClass" / (stem + ".png");
            return label_path_for(s.image);
        case Format::Labelme: {
            const auto beside = s.image.parent_path() / (stem + ".json");
            std::error_code ec;
            if (std::filesystem::exists(beside, ec)) return beside;
            return dataset / "labels" / (stem + ".json");
        }
        case Format::Coco: return s.annotations;
    }
    return {};
}

std::vector<std::string> whole_annotation_files(const PhotoSource& s) {
    if (s.format == Format::Coco) return {};
    return {annotation_path(s).string()};
}

std::string coco_key_text(const PhotoSource& s) {
    if (s.format != Format::Coco) return "";
    const auto coco = cached_coco(s.annotations);
    return coco_image_text(*coco, coco_record(*coco, s));
}

std::shared_ptr<const ClassSet> photo_classes(const PhotoSource& s) {
    if (!s.classes.empty()) return std::make_shared<const ClassSet>(read_classes_file(s.classes));
    switch (s.format) {
        case Format::Png: return nullptr;
        case Format::Voc: return std::make_shared<const ClassSet>(voc_classes());
        case Format::Labelme:
            throw std::runtime_error(annotation_path(s).string() + ": LabelMe labels need a classes file (classes: {\"classes\": [{\"value\": 1, \"name\": ...}]}) "
                                     "so that a label's value does not depend on which files use it");
        case Format::Coco: return std::make_shared<const ClassSet>(coco_classes(*cached_coco(s.annotations)));
    }
    return nullptr;
}

namespace {

// The mask of a photo of `size`, checked.
cv::Mat read_mask(const PhotoSource& s, cv::Size size, const ClassSet& set) {
    const auto file = annotation_path(s);
    cv::Mat labels;
    switch (s.format) {
        case Format::Png: return {};  // read_photo reads and checks it
        case Format::Voc: labels = read_voc_mask(file, size); break;
        case Format::Labelme: labels = labelme_mask(file, set, size); break;
        case Format::Coco: {
            const auto coco = cached_coco(s.annotations);
            if (!s.classes.empty() && set != coco_classes(*coco))
                throw std::runtime_error(s.classes.string() + ": the classes file (" + set.names() + ") is not the COCO file's categories (" +
                                         coco_classes(*coco).names() + "); leave it out: a COCO file's categories are its classes");
            labels = coco_mask(*coco, coco_record(*coco, s), size);
            break;
        }
    }
    check_label_values(labels, set, file);
    return labels;
}

}  // namespace

LabelledImage read_annotated_photo(const PhotoSource& s) {
    auto classes = photo_classes(s);
    const ClassSet& set = classes_or_wheel(classes);
    LabelledImage img;
    if (s.format == Format::Png) {
        img = read_photo(s.image, annotation_path(s), &set);
    } else {
        img.rgb = read_rgb_image(s.image.string());
        img.labels = read_mask(s, img.rgb.size(), set);
    }
    img.classes = is_colour_wheel(classes.get()) ? nullptr : classes;
    return img;
}

cv::Mat check_annotated_photo(const PhotoSource& s) {
    const auto classes = photo_classes(s);
    const ClassSet& set = classes_or_wheel(classes);
    std::optional<cv::Size> size = image_header_size(s.image.string());
    if (s.format == Format::Png || !size) return read_annotated_photo(s).labels;
    return read_mask(s, *size, set);
}

}  // namespace chromasweep::annotations
