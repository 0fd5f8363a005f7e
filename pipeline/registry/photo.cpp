// The photo stage: a real photograph and its ground truth, in any of the
// annotation formats of stages/annotations/annotated_photo.hpp.
#include <array>

#include <opencv2/core.hpp>

#include "pipeline/registry/registry.hpp"
#include "pipeline/registry/types.hpp"
#include "stages/annotations/annotated_photo.hpp"
#include "stages/photo.hpp"

namespace chromasweep::registry {
namespace {

struct PhotoStageParams {
    annotations::PhotoSource source;
    int fold = 0;
};

// The labels 1..254 present in a mask.
std::int64_t groups_in(const cv::Mat& labels) {
    std::array<bool, 256> seen{};
    for (int y = 0; y < labels.rows; ++y)
        for (int x = 0; x < labels.cols; ++x) seen[labels.at<std::uint8_t>(y, x)] = true;
    std::int64_t groups = 0;
    for (int l = 1; l < 255; ++l) groups += seen[static_cast<std::size_t>(l)];
    return groups;
}

}  // namespace

void declare_photo(Catalogue& c) {
    using P = PhotoStageParams;
    using annotations::Format;
    pipeline::Declaration<P, LabelledImage> d("photo", "1",
                                              "A real photograph and its ground truth: an index mask (<dataset>/labels/<name>.png), a Pascal VOC palette "
                                              "PNG, a LabelMe JSON or a COCO file's record (docs/datasets.md, docs/recommend.md)");
    d.path("image", pipeline::nested(&P::source, &annotations::PhotoSource::image), "the photo; its mask is ../labels/<name>.png beside images/ (format png)");
    d.choice("format", pipeline::nested(&P::source, &annotations::PhotoSource::format),
             {{"png", Format::Png}, {"voc", Format::Voc}, {"labelme", Format::Labelme}, {"coco", Format::Coco}}, "png",
             "the ground truth: png, an 8-bit index mask in labels/; voc, a palette PNG in labels/ or ../SegmentationClass/; labelme, <name>.json "
             "beside the image or in labels/; coco, the image's record in the COCO file `annotations`")
        .omit_at_default();
    d.optional_path("annotations", pipeline::nested(&P::source, &annotations::PhotoSource::annotations),
                    "format coco: the COCO file (only this image's record and annotations count for the job's key)")
        .read_in_part();
    d.optional_path("classes", pipeline::nested(&P::source, &annotations::PhotoSource::classes),
                    "a classes file {\"classes\": [{\"value\": 1, \"name\": ...}]}; default: the colour wheel's 12 (png), VOC's 20 (voc), the "
                    "COCO categories (coco); labelme needs one");
    d.param("fold", &P::fold, 0, {0, 1000000},
            "the cross-validation fold the photo is held out in; places it (templates of fold k are the other folds' images) and is never in the "
            "job's key")
        .placement();
    d.check([](const P& p) {
        if (p.source.format == Format::Coco && p.source.annotations.empty())
            throw pipeline::ParamError("annotations", "format coco reads the COCO file given as annotations");
        if (p.source.format != Format::Coco && !p.source.annotations.empty())
            throw pipeline::ParamError("annotations", "annotations is the COCO file of format coco; the other formats find the image's own file");
    });
    d.key_files([](const P& p) { return annotations::whole_annotation_files(p.source); });
    d.key_text([](const P& p) { return annotations::coco_key_text(p.source); });
    d.run([](const P& p) { return annotations::read_annotated_photo(p.source); });
    d.results("photo_summary")
        .column("width", [](const LabelledImage& img) { return img.rgb.cols; })
        .column("height", [](const LabelledImage& img) { return img.rgb.rows; })
        .column("labelled_pixels", [](const LabelledImage& img) {
            return cv::countNonZero(img.labels) - cv::countNonZero(img.labels == kIgnoreLabel);
        })
        .column("groups", [](const LabelledImage& img) { return groups_in(img.labels); });
    c.add(d.build());
}

}  // namespace chromasweep::registry
