// A photograph and its ground truth in any of the annotation formats people
// have: what the photo stage reads (pipeline/registry/photo.cpp).
//
//   png      <dataset>/labels/<name>.png, 8-bit single channel: the values
//            themselves (the shipped datasets' layout, docs/datasets.md)
//   voc      a Pascal VOC palette PNG, index = label: <dataset>/labels/<name>.png,
//            or VOC's own ../SegmentationClass/<name>.png beside JPEGImages/
//   labelme  <name>.json beside the image (labelme's own layout), else
//            <dataset>/labels/<name>.json
//   coco     one COCO file for the dataset (`annotations`); the image's
//            record is found by its file name
//
// The classes: a classes file (stages/annotations/annotations.hpp), else the
// COCO file's categories (coco), VOC's twenty (voc), the colour wheel's
// twelve (png); labelme needs a classes file, since a label's value must not
// depend on which other files use which labels. Every value in a mask is
// 0 (background), 255 (ignore) or a declared class: anything else is an
// error naming the file, the value and a pixel that has it.
// Thread-safety: pure functions; COCO files are parsed once a process
// (cached by path, size and modification time), safe from any thread.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "stages/image.hpp"

namespace chromasweep::annotations {

enum class Format { Png, Voc, Labelme, Coco };

struct PhotoSource {
    std::filesystem::path image;
    Format format = Format::Png;
    std::filesystem::path annotations;  // coco: the COCO file
    std::filesystem::path classes;      // "": the format's default (see above)
};

// Where the image's own annotation file is (png, voc, labelme); the COCO
// file for coco.
std::filesystem::path annotation_path(const PhotoSource& s);

// The files a job reads wholly besides the image and the classes file: the
// mask or LabelMe file (none for coco, read in part: coco_key_text).
std::vector<std::string> whole_annotation_files(const PhotoSource& s);

// coco: the canonical text of what decides this image's mask in the shared
// file (its record, its annotations, the categories); "" for the others.
// Throws std::runtime_error naming the file for a missing or bad COCO file
// or an image it has no record of.
std::string coco_key_text(const PhotoSource& s);

// The classes a photo's labels are read with.
std::shared_ptr<const ClassSet> photo_classes(const PhotoSource& s);

// The photo and its mask, with its class set (nullptr for the wheel's).
// Throws std::runtime_error naming the file and the problem.
LabelledImage read_annotated_photo(const PhotoSource& s);

// The checks read_annotated_photo makes of the annotations, without decoding
// the image where its header gives its size: what `recommend` runs over a
// whole dataset before anything is computed. Returns the mask.
cv::Mat check_annotated_photo(const PhotoSource& s);

// The photos of a folder: its regular files named as images (.png, .jpg,
// .jpeg, .tif, .tiff, .bmp, .webp, any case), sorted; what recommend and
// export-annotations take for a dataset's photos (the photo stage then reads
// each by its content).
std::vector<std::filesystem::path> list_photos(const std::filesystem::path& folder);

// VOC's twenty classes (values 1..20, VOC's colour map); 0 is background.
const ClassSet& voc_classes();

}  // namespace chromasweep::annotations
