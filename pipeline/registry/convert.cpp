// The convert stage: an image in one space as joint counts of (cell, label) (stages/convert.hpp).
#include "pipeline/registry/common.hpp"
#include "pipeline/registry/registry.hpp"
#include "pipeline/registry/types.hpp"

namespace chromasweep::registry {

void declare_convert(Catalogue& c) {
    using P = ConvertParams;
    pipeline::Declaration<P, CellCounts, NormalisedImage> d("convert", "2",  // 2: compact cell-table encoding
                                                            "Joint counts of (colour cell, label) in one space at the finest bin count");
    d.choice("space", &P::space, space_choices(), pipeline::required, "colour space (case-insensitive)", true);
    d.choice("black", &P::black, {{"grey", BlackConvention::Grey}, {"zero", BlackConvention::Zero}}, "grey",
             "black convention: grey-axis limit or zero");
    d.param("bins", &P::bins, 128, {1, 256}, "finest bins per channel; coarser counts that divide it merge exactly");
    d.choice("conversion", &P::conversion, {{"cie", Conversion::Cie}, {"opencv", Conversion::OpenCV}}, "cie",
             "the CIE definitions over exact ranges, or OpenCV's cvtColor where it has the space (XYZ, Lab, Luv, HSV, HSL, YCrCb; 8-bit "
             "channels from 8-bit input) and C1C2C3 over the authors' range [-pi/2, pi/2], as the study's code")
        .convention("opencv", [](const pipeline::Json& p) {
            const auto s = find_space(p.at("space").get<std::string>());
            return !s || conversion_changes(*s);  // the others convert as under cie
        });
    // Bins decided in integers (Quantiser::pixel_cell): the cells of Opp, Copp, Nopp and I1I2I3, primed
    // or not, moved at bin edges; those of RGB, CMY and rg only at bin counts that are not powers of two
    // (R / 255 * 16 is exact in binary, R / 255 * 5 is not): tests/stages/colour/test_exact_bins.cpp.
    d.revision("exact bin edges", [](const pipeline::Json& p) {
        const auto s = find_space(p.at("space").get<std::string>());
        const std::int64_t bins = p.at("bins").get<std::int64_t>();
        const bool power_of_two = bins > 0 && (bins & (bins - 1)) == 0;
        return s && (*s == Space::Opp || *s == Space::Copp || *s == Space::Nopp || *s == Space::I1I2I3 ||
                     (!power_of_two && (*s == Space::RGB || *s == Space::CMY || *s == Space::rg)));
    });
    // A view: rebuilt from the image's distinct colours when a consumer needs
    // it (1-19 ms for the 42 of a render), where storing the 42 tables took
    // 680 MB of the paper sweep's 3.9 GB (docs/benchmarks.md, "The whole sweep").
    d.not_stored();
    d.run([](const P& p, const NormalisedImage& image) { return convert_counts(image, p); });
    d.results("convert_summary")
        .column("space", [](const CellCounts& counts) { return name(counts.space); })
        .column("normalised", &CellCounts::normalised)
        .column("bins", &CellCounts::bins)
        .column("pixels", &CellCounts::pixels)
        .column("distinct_colours", &CellCounts::distinct_colours)
        .column("cells",
                [](const CellCounts& counts) {  // distinct cells (the table holds a (cell, label) pair each)
                    std::int64_t n = 0;
                    for (std::size_t i = 0; i < counts.cells.size(); ++i) n += (i == 0 || counts.cells[i] != counts.cells[i - 1]) ? 1 : 0;
                    return n;
                })
        .column("singular_pixels", &CellCounts::singular_pixels);
    c.add(d.build());
}

}  // namespace chromasweep::registry
