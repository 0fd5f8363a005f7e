#include "stages/annotations/annotated_photo.hpp"

#include <map>
#include <algorithm>
#include <cctype>
#include <future>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <tuple>

#include "stages/annotations/annotations.hpp"
#include "stages/photo.hpp"

namespace chromasweep::annotations {
namespace {

// A parsed COCO file, once a process while the file is unchanged (its size
// and modification time, to the nanosecond): the first thread to ask parses
// it, outside the lock, and every other thread asking meanwhile waits for
// that parse (one DOM of a 450 MB file, not one a thread); a parse that
// failed fails alike for all of them.
std::shared_ptr<const CocoFile> cached_coco(const std::filesystem::path& file) {
    struct Entry {
        std::uintmax_t size;
        std::filesystem::file_time_type time;
        std::shared_future<std::shared_ptr<const CocoFile>> parsed;
    };
    static std::mutex mutex;
    static std::map<std::string, Entry> cache;
    std::error_code ec;
    const auto size = std::filesystem::file_size(file, ec);
    if (ec) throw std::runtime_error(file.string() + ": cannot read the COCO file (" + ec.message() + ")");
    const auto time = std::filesystem::last_write_time(file, ec);
    std::promise<std::shared_ptr<const CocoFile>> mine;
    std::shared_future<std::shared_ptr<const CocoFile>> parsed;
    bool parse_here = false;
    {
        std::lock_guard lock(mutex);
        const auto it = cache.find(file.string());
        if (it != cache.end() && it->second.size == size && it->second.time == time) {
            parsed = it->second.parsed;
        } else {
            if (cache.size() >= 16) cache.clear();  // the futures stay valid for whoever holds them
            parsed = mine.get_future().share();
            cache[file.string()] = {size, time, parsed};
            parse_here = true;
        }
    }
    if (parse_here) {
        try {
            mine.set_value(read_coco(file));
        } catch (...) {
            mine.set_exception(std::current_exception());
        }
    }
    return parsed.get();
}

const CocoImage& coco_record(const CocoFile& coco, const PhotoSource& s) {
    const CocoImage* rec = coco_find_image(coco, s.image);
    if (rec) return *rec;
    // Records of this file name whose folders do not match the photo's path: say so, and which.
    std::string near;
    if (const auto it = coco.images_by_file_name.find(s.image.filename().string()); it != coco.images_by_file_name.end())
        for (std::size_t i : it->second) near += (near.empty() ? "" : ", ") + std::string("'") + coco.images[i].file_name + "'";
    throw std::runtime_error(s.annotations.string() + ": no image record for " + s.image.string() +
                             (near.empty() ? std::string(" (records are matched by file_name: its path components and the photo's agree from the end)")
                                           : " (the records named " + near + " are in other folders than the photo)"));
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

std::vector<std::filesystem::path> list_photos(const std::filesystem::path& folder) {
    static const std::vector<std::string> kExtensions = {".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".webp"};
    std::vector<std::filesystem::path> out;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(folder, ec)) {
        std::string ext = e.path().extension().string();
        for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
        if (e.is_regular_file(ec) && std::find(kExtensions.begin(), kExtensions.end(), ext) != kExtensions.end()) out.push_back(e.path());
    }
    std::sort(out.begin(), out.end());
    return out;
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

namespace {

// The classes of a photo, the COCO file (coco) being `coco`.
std::shared_ptr<const ClassSet> classes_of(const PhotoSource& s, const CocoFile* coco) {
    if (!s.classes.empty()) return std::make_shared<const ClassSet>(read_classes_file(s.classes));
    switch (s.format) {
        case Format::Png: return nullptr;
        case Format::Voc: return std::make_shared<const ClassSet>(voc_classes());
        case Format::Labelme:
            throw std::runtime_error(annotation_path(s).string() + ": LabelMe labels need a classes file (classes: {\"classes\": [{\"value\": 1, \"name\": ...}]}) "
                                     "so that a label's value does not depend on which files use it");
        case Format::Coco: return std::make_shared<const ClassSet>(coco_classes(*coco));
    }
    return nullptr;
}

// The mask of a photo of `size`, checked; `coco` the COCO file (coco).
cv::Mat read_mask(const PhotoSource& s, cv::Size size, const ClassSet& set, const CocoFile* coco) {
    const auto file = annotation_path(s);
    cv::Mat labels;
    switch (s.format) {
        case Format::Png: return {};  // read_photo reads and checks it
        case Format::Voc: labels = read_voc_mask(file, size); break;
        case Format::Labelme: labels = labelme_mask(file, set, size); break;
        case Format::Coco: {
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

// One photo read with one look at the COCO file (its classes and its mask from the same parse).
struct Reading {
    std::shared_ptr<const CocoFile> coco;
    std::shared_ptr<const ClassSet> classes;
    explicit Reading(const PhotoSource& s)
        : coco(s.format == Format::Coco ? cached_coco(s.annotations) : nullptr), classes(classes_of(s, coco.get())) {}
};

}  // namespace

std::shared_ptr<const ClassSet> photo_classes(const PhotoSource& s) { return Reading(s).classes; }

LabelledImage read_annotated_photo(const PhotoSource& s) {
    const Reading r(s);
    const ClassSet& set = classes_or_wheel(r.classes);
    LabelledImage img;
    if (s.format == Format::Png) {
        img = read_photo(s.image, annotation_path(s), &set);
    } else {
        img.rgb = read_rgb_image(s.image.string());
        img.labels = read_mask(s, img.rgb.size(), set, r.coco.get());
    }
    img.classes = is_colour_wheel(r.classes.get()) ? nullptr : r.classes;
    return img;
}

cv::Mat check_annotated_photo(const PhotoSource& s) {
    std::optional<cv::Size> size = image_header_size(s.image.string());
    if (s.format == Format::Png || !size) return read_annotated_photo(s).labels;
    const Reading r(s);
    return read_mask(s, *size, classes_or_wheel(r.classes), r.coco.get());
}

}  // namespace chromasweep::annotations
