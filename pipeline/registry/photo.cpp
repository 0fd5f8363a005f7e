// The photo stage: a real photograph and its label mask (stages/photo.hpp).
#include <array>

#include <opencv2/core.hpp>

#include "pipeline/registry/registry.hpp"
#include "pipeline/registry/types.hpp"
#include "stages/photo.hpp"

namespace chromasweep::registry {
namespace {

// The labels 1..255 present in a mask.
std::int64_t groups_in(const cv::Mat& labels) {
    std::array<bool, 256> seen{};
    for (int y = 0; y < labels.rows; ++y)
        for (int x = 0; x < labels.cols; ++x) seen[labels.at<std::uint8_t>(y, x)] = true;
    std::int64_t groups = 0;
    for (int l = 1; l < 256; ++l) groups += seen[static_cast<std::size_t>(l)];
    return groups;
}

}  // namespace

void declare_photo(Catalogue& c) {
    using P = PhotoParams;
    pipeline::Declaration<P, LabelledImage> d("photo", "1",
                                              "A real photograph and its label mask: <dataset>/images/<name>.* and <dataset>/labels/<name>.png "
                                              "(docs/datasets.md)");
    d.path("image", &P::image, "the photo; its mask is ../labels/<name>.png beside images/");
    d.key_files([](const P& p) { return std::vector<std::string>{label_path_for(p.image).string()}; });
    d.run([](const P& p) { return read_photo(p.image, label_path_for(p.image)); });
    d.results("photo_summary")
        .column("width", [](const LabelledImage& img) { return img.rgb.cols; })
        .column("height", [](const LabelledImage& img) { return img.rgb.rows; })
        .column("labelled_pixels", [](const LabelledImage& img) { return cv::countNonZero(img.labels); })
        .column("groups", [](const LabelledImage& img) { return groups_in(img.labels); });
    c.add(d.build());
}

}  // namespace chromasweep::registry
