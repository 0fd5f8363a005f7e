// Segmentation annotations as people have them, read into per-image 8-bit
// label masks (0 background, 1..254 a class value, 255 ignore: the rules of
// stages/classes.hpp), each format rasterised exactly as its own reference
// tool does it; and writers that make test datasets in every format.
//
// A boundary library, like the command line's parsers: it reads files and
// JSON, so it is not a stage (the stages include no JSON header); the
// stages see only the masks it gives.
//
//   COCO JSON     pycocotools' COCO.annToMask: polygons by maskApi's frPoly
//                 rule, uncompressed and compressed RLE, polygons of one
//                 annotation merged by union.
//   LabelMe JSON  labelme's shape_to_mask, which draws with Pillow's
//                 ImageDraw (matched against Pillow 9.4, Debian 12's).
//   Pascal VOC    a palette PNG whose indices are the labels.
//
// Overlaps, in every format: annotations (COCO) and shapes (LabelMe) paint in
// file order, a later one over an earlier one (labelme's shapes_to_label; a
// loop over annToMask does the same). COCO's iscrowd regions paint like any
// other.
//
// Exactness: every rule below is reproduced bit for bit, including the
// references' own arithmetic (Pillow's edge crossings are C floats, its
// vertices truncated; maskApi's boundary is traced in C ints).
// scripts/check_labelme_pil.py compares the LabelMe shapes with Pillow 9.4
// (Debian 12's) pixel for pixel over 14,000 random shapes (concave,
// self-intersecting, degenerate, on and beyond the image border) and finds
// no difference. Later Pillow releases changed the polygon corner rule:
// labelme run with those draws a few boundary pixels differently.
// Deliberately not reproduced: coordinates beyond +-2^31 (undefined in the
// references) and a COCO polygon whose first ring has two points (which
// pycocotools silently reads as a box) are errors; RLE counts of 2^31 and
// more, where maskApi's int shifts overflow, decode as the format means.
//
// Errors in a file are std::runtime_error whose message starts with the
// file's path, then names the annotation (COCO annotation id and its image
// record, LabelMe shape index and label) and the problem. The primitives
// (RLE, Pillow shapes, writers) throw std::invalid_argument on bad arguments.
// Thread-safety: pure functions; a CocoFile is immutable once read and may be
// shared between threads.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "stages/classes.hpp"

namespace chromasweep::annotations {

// ---------------------------------------------------------------- class files
// {"classes": [{"value": 1, "name": "forklift", "colour": "#ffcc00"}, ...]}:
// colour optional, "#rrggbb" or [r, g, b]; classes in ascending value, the
// rules of check_classes(). No other keys. Errors name the file and the JSON
// pointer of the offending value (/classes/2/value).
ClassSet read_classes_file(const std::filesystem::path& file);
// The same format, one class a line, keys in the order above: the same set
// always gives the same bytes, and read_classes_file reads it back equal.
std::string classes_file_text(const ClassSet& classes);

// ---------------------------------------------------------------- RLE (pycocotools' maskApi)
// Run lengths of a binary h x w mask in column-major order, the first run
// zeros (possibly empty), then alternating.
struct Rle {
    int h = 0, w = 0;
    std::vector<std::uint32_t> counts;
    bool operator==(const Rle&) const = default;
};

// maskApi's rleFrPoly: vertices (x0, y0, x1, y1, ...) scaled by 5 and
// rounded, the boundary traced densely between them, each change of column
// taken back to pixel coordinates by its (v + 0.5) / 5 - 0.5 rule (integral
// columns in [0, w-1] only; rows clamped to [0, h] and rounded up), the
// column-major positions sorted and turned into runs (coinciding boundary
// points cancel in pairs). At least one vertex, an even count.
Rle rle_from_polygon(std::span<const double> xy, int h, int w);
// maskApi's compressed counts: a LEB128-like code, 5 bits a character
// offset by 48 ('0'..'o'), bit 0x20 "more follows", sign from bit 0x10 of the
// last character, each count from the third on stored as the difference to
// the count two before. Throws on a malformed string or counts that do not
// sum to h * w.
Rle rle_from_string(std::string_view s, int h, int w);
std::string rle_to_string(const Rle& rle);
// CV_8UC1, any non-zero pixel set; the canonical runs (no empty run after the first).
Rle rle_encode(const cv::Mat& binary);
// CV_8UC1 of 0 and 1; throws unless the counts sum to h * w.
cv::Mat rle_decode(const Rle& rle);
// Union of masks of one size (canonical runs); at least one.
Rle rle_union(const std::vector<Rle>& rles);
// Pixels set.
std::uint64_t rle_area(const Rle& rle);

// ---------------------------------------------------------------- COCO
struct CocoSegmentation {
    enum class Kind { polygons, rle_counts, rle_string };
    Kind kind = Kind::polygons;
    std::vector<std::vector<double>> polygons;  // polygons: x0, y0, x1, y1, ...
    int rle_h = 0, rle_w = 0;                   // RLE: its "size" field, [h, w]
    std::vector<std::uint32_t> counts;          // rle_counts: "counts" a list
    std::string counts_string;                  // rle_string: "counts" a string
};

struct CocoAnnotation {
    std::int64_t id = 0;
    std::int64_t category_id = 0;
    bool iscrowd = false;
    CocoSegmentation segmentation;
};

struct CocoImage {
    std::string id;  // the record's id as JSON text (COCO's are integers; some tools write strings)
    std::string file_name;
    int width = 0, height = 0;
    std::vector<std::size_t> annotations;  // indices into CocoFile::annotations, in file order
};

struct CocoCategory {
    std::int64_t id = 0;
    std::string name;
};

// A COCO instance or semantic segmentation file, parsed once: every record
// checked for its fields and their types, ids unique, every annotation's
// image and category known. The geometry (vertices inside the image, RLE
// sizes and sums) is checked when an image's mask is made.
struct CocoFile {
    std::filesystem::path path;
    std::vector<CocoImage> images;            // file order
    std::vector<CocoAnnotation> annotations;  // file order
    std::vector<CocoCategory> categories;     // file order
    // Last path component of each file_name -> indices into images.
    std::unordered_map<std::string, std::vector<std::size_t>> images_by_file_name;
};

std::shared_ptr<const CocoFile> read_coco(const std::filesystem::path& file);
// Categories sorted by id get values 1..N in that order, named by their
// names, without colours. Throws for more than 254, duplicate ids or names,
// an empty name.
ClassSet coco_classes(const CocoFile& coco);
// The image record for a photo: its file_name's path components and the
// photo path's agree as far as the shorter goes, from the end ("img1.jpg"
// and "train/img1.jpg" both match /data/train/img1.jpg; "val/img1.jpg" does
// not). nullptr if none; throws if two records match.
const CocoImage* coco_find_image(const CocoFile& coco, const std::filesystem::path& image);
// Everything that decides the image's mask, as canonical text for a cache
// key: the record's file_name, width and height, its annotations in paint
// (file) order with their ids, categories and segmentations, and the
// category list sorted by id. Independent of other images, key order,
// whitespace and number spelling (10 and 10.0).
std::string coco_image_text(const CocoFile& coco, const CocoImage& image);
// CV_8UC1 of the record's size, which must be photo_size: every annotation
// rasterised as annToMask does (coco_classes' value where set), later over
// earlier. Throws for an image without annotations, vertices outside
// [0, width] x [0, height], a polygon of fewer than 3 points or an odd count,
// RLE whose size is not the record's or whose counts do not sum to its area.
cv::Mat coco_mask(const CocoFile& coco, const CocoImage& image, cv::Size photo_size);

// ---------------------------------------------------------------- Pascal VOC
// A palette PNG (bit depth 8, or 1, 2, 4 unpacked) gives its palette indices,
// not its colours; an 8-bit (or lower) greyscale PNG its values. 255 stays
// 255 (ignore: VOC's object boundaries). Throws for another file type, RGB,
// RGBA, grey+alpha, 16 bits, a size other than photo_size, a truncated or
// corrupt file.
cv::Mat read_voc_mask(const std::filesystem::path& png, cv::Size photo_size);
// A palette PNG, index = label; palette entries from the class colours, VOC's
// colour map (voc_colour) for every other index (so 255 is (224, 224, 192)).
void write_voc_mask(const std::filesystem::path& png, const cv::Mat& labels, const ClassSet& classes);
// VOC's colour map: index bits 0, 1, 2 go to the top bits of R, G, B, then
// bits 3, 4, 5 to the next, and so on.
std::array<std::uint8_t, 3> voc_colour(std::uint8_t index);

// ---------------------------------------------------------------- LabelMe
// Pillow's rule for one labelme shape on a size.width x size.height image,
// CV_8UC1 of 0 and 1 (clipped to the image, as Pillow draws):
//   polygon    ImageDraw.polygon(xy, outline=1, fill=1): vertices truncated
//              to integers, scanline fill of the edges' float crossings
//              (at least 3 points, as labelme asserts);
//   rectangle  ImageDraw.rectangle(xy, outline=1, fill=1) of the two corner
//              points, truncated: both corners' rows and columns included;
//   circle     centre and a point on it: ImageDraw.ellipse of the box
//              centre -+ distance, truncated, by Pillow's integer quarter walk.
enum class ShapeType { polygon, rectangle, circle };
cv::Mat pillow_shape_mask(ShapeType type, std::span<const cv::Point2d> points, cv::Size size);

// A LabelMe file's shapes painted in order, later over earlier, each with the
// value of its label in `classes`. Throws for a label not in classes (naming
// the shape, its label and the known names), shapes without area (line,
// linestrip, point), other shape types, imageWidth/imageHeight other than
// photo_size, vertices outside [0, w] x [0, h].
cv::Mat labelme_mask(const std::filesystem::path& json, const ClassSet& classes, cv::Size photo_size);
// The labels a LabelMe file uses, in order of first use.
std::vector<std::string> labelme_labels(const std::filesystem::path& json);

// ---------------------------------------------------------------- writers (test datasets)
// An axis-aligned object: pixels [x, x+w) x [y, y+h), painted in order.
struct BoxObject {
    std::uint8_t label = 0;
    cv::Rect box;
};
// The reference mask: CV_8UC1, zeros, each box painted with its label in order.
// Throws unless every box is non-empty and inside the image.
cv::Mat paint_boxes(cv::Size size, const std::vector<BoxObject>& boxes);
// A COCO file of these images (file_name, size) and their boxes: image ids
// 1.., annotation ids 1.. in order, category id = class value (so the set's
// values must be 1..N for coco_classes to give them back). The encodings
// cycle by annotation id: polygon (corners (x, y), (x+w, y), (x+w, y+h),
// (x, y+h), which frPoly turns into exactly the box), compressed RLE,
// uncompressed RLE (both of the whole box). Overlaps resolve by paint order,
// as in paint_boxes.
nlohmann::json coco_json(const std::vector<std::pair<std::string, cv::Size>>& images,
                         const std::vector<std::vector<BoxObject>>& objects, const ClassSet& classes);
// A LabelMe file of the boxes, alternately a polygon of the inclusive corners
// (x, y), (x+w-1, y), (x+w-1, y+h-1), (x, y+h-1) and a rectangle of (x, y),
// (x+w-1, y+h-1): Pillow fills exactly the box with either.
nlohmann::json labelme_json(const std::string& image_path, cv::Size size, const std::vector<BoxObject>& boxes,
                            const ClassSet& classes);

}  // namespace chromasweep::annotations
