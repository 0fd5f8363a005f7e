// The annotation tools of the command line (docs/recommend.md):
//
//   chromasweep make-dataset OUT [--photos N] [--seed S]
//     photos of box objects of three classes (forklift, vest, bin) on a
//     textured background, written four times with the same masks: OUT/png
//     (index masks), OUT/voc (palette PNGs), OUT/labelme (LabelMe JSON beside
//     each photo) and OUT/coco (one COCO file: polygons, compressed and
//     uncompressed RLE), each with its classes file: a dataset every format
//     must give the same results on, to the last count.
//
//   chromasweep export-annotations DATASET --to coco|voc --out PATH
//     a dataset of index masks (labels/<name>.png) as a COCO file (one
//     compressed-RLE annotation per photo and class, categories = the
//     classes) or as Pascal VOC palette PNGs.
// Thread-safety: for the command line's own thread.
#pragma once

#include <cstdint>
#include <string>

namespace chromasweep::cli {

struct MakeDatasetArgs {
    std::string out;
    int photos = 8;
    std::uint64_t seed = 1;
};
int make_dataset_command(const MakeDatasetArgs& a);

struct ExportAnnotationsArgs {
    std::string dataset, to, out, classes;
};
int export_annotations_command(const ExportAnnotationsArgs& a);

}  // namespace chromasweep::cli
