// COCO instance/semantic segmentation files: parsed once into typed records,
// each image's mask made as pycocotools' annToMask makes each annotation's.
#include <algorithm>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "stages/annotations/annotations.hpp"
#include "stages/annotations/detail.hpp"

namespace chromasweep::annotations {
namespace {

using detail::fail;
using nlohmann::json;

const json& required_array(const json& j, const char* key, const std::filesystem::path& file) {
    const auto it = j.find(key);
    if (it == j.end()) fail(file, std::string("no '") + key + "' list: not a COCO segmentation file");
    if (!it->is_array()) fail(file, std::string("'") + key + "' is " + detail::show(*it) + ", not a list");
    return *it;
}

const json& member(const json& obj, const char* key, const std::string& where, const std::filesystem::path& file) {
    const auto it = obj.find(key);
    if (it == obj.end()) fail(file, where + ": no '" + key + "'");
    return *it;
}

std::int64_t integer_member(const json& obj, const char* key, const std::string& where, const std::filesystem::path& file) {
    const json& v = member(obj, key, where, file);
    const auto i = detail::as_integer(v);
    if (!i) fail(file, where + ": '" + key + "' is " + detail::show(v) + ", not an integer");
    return *i;
}

// Image ids are integers in COCO; some converters write strings. The key is
// the id's JSON text, so 3 and "3" stay different, as in Python.
std::string image_id_key(const json& v, const std::string& where, const char* key, const std::filesystem::path& file) {
    if (const auto i = detail::as_integer(v)) return std::to_string(*i);
    if (v.is_string()) return v.dump();
    fail(file, where + ": '" + key + "' is " + detail::show(v) + ", not an integer or a string");
}

CocoSegmentation parse_segmentation(const json& s, const std::string& where, const std::filesystem::path& file) {
    CocoSegmentation out;
    if (s.is_array()) {
        out.kind = CocoSegmentation::Kind::polygons;
        for (std::size_t p = 0; p < s.size(); ++p) {
            const json& poly = s[p];
            if (!poly.is_array()) fail(file, where + ": polygon " + std::to_string(p) + " is " + detail::show(poly) + ", not a list of coordinates");
            std::vector<double> xy;
            xy.reserve(poly.size());
            for (std::size_t k = 0; k < poly.size(); ++k) {
                const auto v = detail::as_finite(poly[k]);
                if (!v) fail(file, where + ": polygon " + std::to_string(p) + " coordinate " + std::to_string(k) + " is " + detail::show(poly[k]));
                xy.push_back(*v);
            }
            out.polygons.push_back(std::move(xy));
        }
        return out;
    }
    if (!s.is_object()) fail(file, where + ": 'segmentation' is " + detail::show(s) + ", neither a list of polygons nor an RLE object");
    const json& size = member(s, "size", where + ": RLE segmentation", file);
    std::optional<std::int64_t> h, w;
    if (size.is_array() && size.size() == 2) {
        h = detail::as_integer(size[0]);
        w = detail::as_integer(size[1]);
    }
    if (!h || !w || *h < 0 || *w < 0 || *h > 1 << 30 || *w > 1 << 30)
        fail(file, where + ": RLE 'size' is " + detail::show(size) + ", not [height, width]");
    out.rle_h = static_cast<int>(*h);
    out.rle_w = static_cast<int>(*w);
    const json& counts = member(s, "counts", where + ": RLE segmentation", file);
    if (counts.is_string()) {
        out.kind = CocoSegmentation::Kind::rle_string;
        out.counts_string = counts.get<std::string>();
    } else if (counts.is_array()) {
        out.kind = CocoSegmentation::Kind::rle_counts;
        out.counts.reserve(counts.size());
        for (std::size_t k = 0; k < counts.size(); ++k) {
            const auto c = detail::as_integer(counts[k]);
            if (!c || *c < 0 || *c > 0xffffffffLL) fail(file, where + ": RLE count " + std::to_string(k) + " is " + detail::show(counts[k]));
            out.counts.push_back(static_cast<std::uint32_t>(*c));
        }
    } else {
        fail(file, where + ": RLE 'counts' is " + detail::show(counts) + ", neither a list nor a string");
    }
    return out;
}

std::vector<std::string> path_parts(const std::string& s) {
    std::vector<std::string> out;
    std::string part;
    for (char c : s + '/') {
        if (c == '/' || c == '\\') {
            if (!part.empty() && part != ".") out.push_back(part);
            part.clear();
        } else {
            part.push_back(c);
        }
    }
    return out;
}

std::string image_name(const CocoImage& im) { return "image " + im.id + " '" + im.file_name + "'"; }

std::string annotation_name(const CocoAnnotation& a, const CocoImage& im) {
    return "annotation " + std::to_string(a.id) + " (" + image_name(im) + ")";
}

// Category id -> mask value, the order of coco_classes.
std::vector<std::int64_t> sorted_category_ids(const CocoFile& coco) {
    std::vector<std::int64_t> ids;
    for (const CocoCategory& c : coco.categories) ids.push_back(c.id);
    std::sort(ids.begin(), ids.end());
    return ids;
}

json segmentation_json(const CocoSegmentation& s) {
    switch (s.kind) {
        case CocoSegmentation::Kind::polygons:
            return s.polygons;
        case CocoSegmentation::Kind::rle_counts:
            return {{"size", {s.rle_h, s.rle_w}}, {"counts", s.counts}};
        case CocoSegmentation::Kind::rle_string:
            return {{"size", {s.rle_h, s.rle_w}}, {"counts", s.counts_string}};
    }
    return nullptr;
}

// One annotation as annToMask sees it, its geometry checked against the record.
Rle annotation_rle(const CocoFile& coco, const CocoImage& im, const CocoAnnotation& a) {
    const std::string named = annotation_name(a, im);
    const CocoSegmentation& s = a.segmentation;
    const int h = im.height, w = im.width;
    if (s.kind == CocoSegmentation::Kind::polygons) {
        if (s.polygons.empty()) fail(coco.path, named + ": the segmentation has no polygons");
        std::vector<Rle> parts;
        for (std::size_t p = 0; p < s.polygons.size(); ++p) {
            const std::vector<double>& xy = s.polygons[p];
            const std::string which = named + ": polygon " + std::to_string(p);
            if (xy.size() % 2 != 0) fail(coco.path, which + " has an odd number of coordinates (" + std::to_string(xy.size()) + ")");
            if (xy.size() < 6) fail(coco.path, which + " has " + std::to_string(xy.size() / 2) + " points; a polygon needs at least 3");
            for (std::size_t k = 0; k < xy.size(); k += 2)
                if (xy[k] < 0 || xy[k] > w || xy[k + 1] < 0 || xy[k + 1] > h)
                    fail(coco.path, which + " vertex " + std::to_string(k / 2) + " (" + detail::show(xy[k]) + ", " + detail::show(xy[k + 1]) +
                                        ") is outside the image [0, " + std::to_string(w) + "] x [0, " + std::to_string(h) + "]");
            parts.push_back(rle_from_polygon(xy, h, w));
        }
        return parts.size() == 1 ? parts[0] : rle_union(parts);
    }
    if (s.rle_h != h || s.rle_w != w)
        fail(coco.path, named + ": the RLE size is [" + std::to_string(s.rle_h) + ", " + std::to_string(s.rle_w) + "], the image record's [" +
                            std::to_string(h) + ", " + std::to_string(w) + "] (height, width)");
    if (s.kind == CocoSegmentation::Kind::rle_string) {
        try {
            return rle_from_string(s.counts_string, h, w);
        } catch (const std::invalid_argument& e) {
            fail(coco.path, named + ": " + e.what());
        }
    }
    std::uint64_t total = 0;
    for (std::uint32_t c : s.counts) total += c;
    if (total != static_cast<std::uint64_t>(h) * static_cast<std::uint64_t>(w))
        fail(coco.path, named + ": the RLE counts sum to " + std::to_string(total) + ", not " + std::to_string(h) + " x " + std::to_string(w));
    return Rle{h, w, s.counts};
}

}  // namespace

std::shared_ptr<const CocoFile> read_coco(const std::filesystem::path& file) {
    const json j = detail::read_json_file(file);
    if (!j.is_object()) fail(file, "a COCO file is a JSON object");
    auto out = std::make_shared<CocoFile>();
    out->path = file;
    const json& images = required_array(j, "images", file);
    const json& annotations = required_array(j, "annotations", file);
    const json& categories = required_array(j, "categories", file);

    std::unordered_map<std::string, std::size_t> image_index;
    for (std::size_t i = 0; i < images.size(); ++i) {
        const json& rec = images[i];
        std::string where = "images[" + std::to_string(i) + "]";
        if (!rec.is_object()) fail(file, where + " is " + detail::show(rec) + ", not an object");
        CocoImage im;
        im.id = image_id_key(member(rec, "id", where, file), where, "id", file);
        where += " (id " + im.id + ")";
        const json& name = member(rec, "file_name", where, file);
        if (!name.is_string() || name.get<std::string>().empty()) fail(file, where + ": 'file_name' is " + detail::show(name) + ", not a file name");
        im.file_name = name.get<std::string>();
        const std::int64_t w = integer_member(rec, "width", where, file), h = integer_member(rec, "height", where, file);
        if (w < 1 || h < 1 || w > 1 << 30 || h > 1 << 30)
            fail(file, where + ": the size " + std::to_string(w) + "x" + std::to_string(h) + " is not an image's");
        im.width = static_cast<int>(w);
        im.height = static_cast<int>(h);
        const auto [at, fresh] = image_index.emplace(im.id, i);
        if (!fresh) fail(file, where + ": the id is also images[" + std::to_string(at->second) + "]'s");
        const std::vector<std::string> parts = path_parts(im.file_name);
        if (parts.empty()) fail(file, where + ": 'file_name' '" + im.file_name + "' names no file");
        out->images_by_file_name[parts.back()].push_back(i);
        out->images.push_back(std::move(im));
    }

    std::unordered_map<std::int64_t, std::size_t> category_index;
    for (std::size_t i = 0; i < categories.size(); ++i) {
        const json& rec = categories[i];
        const std::string where = "categories[" + std::to_string(i) + "]";
        if (!rec.is_object()) fail(file, where + " is " + detail::show(rec) + ", not an object");
        CocoCategory c;
        c.id = integer_member(rec, "id", where, file);
        const json& name = member(rec, "name", where, file);
        if (!name.is_string()) fail(file, where + ": 'name' is " + detail::show(name) + ", not a string");
        c.name = name.get<std::string>();
        const auto [at, fresh] = category_index.emplace(c.id, i);
        if (!fresh) fail(file, where + ": category id " + std::to_string(c.id) + " is also categories[" + std::to_string(at->second) + "]'s");
        out->categories.push_back(std::move(c));
    }

    std::unordered_map<std::int64_t, std::size_t> annotation_index;
    for (std::size_t i = 0; i < annotations.size(); ++i) {
        const json& rec = annotations[i];
        std::string where = "annotations[" + std::to_string(i) + "]";
        if (!rec.is_object()) fail(file, where + " is " + detail::show(rec) + ", not an object");
        CocoAnnotation a;
        a.id = integer_member(rec, "id", where, file);
        where = "annotation " + std::to_string(a.id) + " (" + where + ")";
        const auto [at, fresh] = annotation_index.emplace(a.id, i);
        if (!fresh) fail(file, where + ": the id is also annotations[" + std::to_string(at->second) + "]'s (duplicate annotation id)");
        const std::string image_key = image_id_key(member(rec, "image_id", where, file), where, "image_id", file);
        const auto image = image_index.find(image_key);
        if (image == image_index.end()) fail(file, where + ": image_id " + image_key + " is not among the images");
        a.category_id = integer_member(rec, "category_id", where, file);
        if (!category_index.count(a.category_id))
            fail(file, where + ": category_id " + std::to_string(a.category_id) + " is not among the categories");
        if (const auto crowd = rec.find("iscrowd"); crowd != rec.end()) {
            const auto c = crowd->is_boolean() ? std::optional<std::int64_t>(crowd->get<bool>()) : detail::as_integer(*crowd);
            if (!c || (*c != 0 && *c != 1)) fail(file, where + ": 'iscrowd' is " + detail::show(*crowd) + ", not 0 or 1");
            a.iscrowd = *c == 1;
        }
        a.segmentation = parse_segmentation(member(rec, "segmentation", where, file), where, file);
        out->images[image->second].annotations.push_back(out->annotations.size());
        out->annotations.push_back(std::move(a));
    }
    return out;
}

ClassSet coco_classes(const CocoFile& coco) {
    std::vector<const CocoCategory*> sorted;
    for (const CocoCategory& c : coco.categories) sorted.push_back(&c);
    std::sort(sorted.begin(), sorted.end(), [](const CocoCategory* a, const CocoCategory* b) { return a->id < b->id; });
    if (sorted.size() > 254) fail(coco.path, std::to_string(sorted.size()) + " categories; a mask has values for 254");
    ClassSet out;
    for (std::size_t i = 0; i < sorted.size(); ++i) {
        const CocoCategory& c = *sorted[i];
        const std::string named = "category id " + std::to_string(c.id);
        if (i > 0 && sorted[i - 1]->id == c.id) fail(coco.path, named + " is given twice");
        if (c.name.empty()) fail(coco.path, named + " has an empty name");
        for (std::size_t k = 0; k < i; ++k)
            if (sorted[k]->name == c.name)
                fail(coco.path, named + " and category id " + std::to_string(sorted[k]->id) + " are both named '" + c.name + "'");
        out.classes.push_back({static_cast<std::uint8_t>(i + 1), c.name, std::nullopt});
    }
    try {
        check_classes(out);
    } catch (const std::invalid_argument& e) {
        fail(coco.path, std::string("categories: ") + e.what());
    }
    return out;
}

const CocoImage* coco_find_image(const CocoFile& coco, const std::filesystem::path& image) {
    std::vector<std::string> photo;
    for (const auto& part : image.lexically_normal()) {
        const std::string s = part.string();
        if (part == image.root_name() || part == image.root_directory() || s.empty() || s == ".") continue;
        photo.push_back(s);
    }
    if (photo.empty()) return nullptr;
    const auto it = coco.images_by_file_name.find(photo.back());
    if (it == coco.images_by_file_name.end()) return nullptr;
    const CocoImage* found = nullptr;
    for (std::size_t index : it->second) {
        const CocoImage& im = coco.images[index];
        const std::vector<std::string> rec = path_parts(im.file_name);
        const std::size_t n = std::min(rec.size(), photo.size());
        if (!std::equal(rec.end() - static_cast<std::ptrdiff_t>(n), rec.end(), photo.end() - static_cast<std::ptrdiff_t>(n))) continue;
        if (found)
            fail(coco.path, "the photo " + image.string() + " matches two image records, " + image_name(*found) + " and " + image_name(im) +
                                "; give the photo's path with more of its folders");
        found = &im;
    }
    return found;
}

std::string coco_image_text(const CocoFile& coco, const CocoImage& image) {
    json anns = json::array();
    for (std::size_t index : image.annotations) {
        const CocoAnnotation& a = coco.annotations.at(index);
        anns.push_back({{"id", a.id}, {"category_id", a.category_id}, {"segmentation", segmentation_json(a.segmentation)}});
    }
    std::vector<const CocoCategory*> cats;
    for (const CocoCategory& c : coco.categories) cats.push_back(&c);
    std::sort(cats.begin(), cats.end(), [](const CocoCategory* a, const CocoCategory* b) { return a->id < b->id; });
    json categories = json::array();
    for (const CocoCategory* c : cats) categories.push_back({c->id, c->name});
    const json text = {{"format", "coco-annToMask-1"},
                       {"image", {{"file_name", image.file_name}, {"width", image.width}, {"height", image.height}}},
                       {"annotations", std::move(anns)},
                       {"categories", std::move(categories)}};
    return text.dump();
}

cv::Mat coco_mask(const CocoFile& coco, const CocoImage& image, cv::Size photo_size) {
    if (photo_size != cv::Size(image.width, image.height))
        fail(coco.path, image_name(image) + ": the record is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                            " (width x height), the photo " + std::to_string(photo_size.width) + "x" + std::to_string(photo_size.height));
    if (image.annotations.empty()) fail(coco.path, image_name(image) + " has no annotations");
    coco_classes(coco);  // the values below are its
    const std::vector<std::int64_t> ids = sorted_category_ids(coco);
    cv::Mat out(photo_size, CV_8UC1, cv::Scalar(0));
    const std::uint64_t h = static_cast<std::uint64_t>(image.height);
    for (std::size_t index : image.annotations) {
        const CocoAnnotation& a = coco.annotations.at(index);
        const auto id = std::lower_bound(ids.begin(), ids.end(), a.category_id);
        if (id == ids.end() || *id != a.category_id)
            fail(coco.path, annotation_name(a, image) + ": category_id " + std::to_string(a.category_id) + " is not among the categories");
        const auto value = static_cast<std::uint8_t>(id - ids.begin() + 1);
        const Rle rle = annotation_rle(coco, image, a);
        std::uint64_t at = 0;
        for (std::size_t i = 0; i < rle.counts.size(); ++i) {
            if (i % 2 == 1)
                for (std::uint64_t p = at; p < at + rle.counts[i]; ++p)
                    out.at<std::uint8_t>(static_cast<int>(p % h), static_cast<int>(p / h)) = value;
            at += rle.counts[i];
        }
    }
    return out;
}

}  // namespace chromasweep::annotations
