#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>

#include "stages/backproject.hpp"
#include "stages/colour/quantise.hpp"
#include "stages/colour/reference.hpp"
#include "stages/distinct.hpp"
#include "stages/swatches.hpp"
#include "stages/templates.hpp"

namespace chromasweep {
namespace {

std::shared_ptr<const LabelledImage> swatches(int w, int h, std::uint64_t seed, double shade, double noise) {
    return std::make_shared<const LabelledImage>(make_swatches({w, h, seed, shade, noise}));
}

CellCounts counts(const std::shared_ptr<const LabelledImage>& img, Space s, bool norm, int bins = 128) {
    return convert_counts({img, norm, nullptr}, {s, BlackConvention::Grey, bins});
}

// ---- per-pixel references, the obvious way ----------------------------------

struct PixelTruth {
    std::vector<double> score;  // h(cell) / max h, per pixel
    std::vector<std::uint8_t> label;
};

// The template of `label` built pixel by pixel from tpl, and its map over img.
PixelTruth per_pixel_map(const LabelledImage& img, const LabelledImage& tpl, std::uint8_t label, Space s, bool norm, int bins) {
    const ConvertOptions opt{norm, BlackConvention::Grey};
    const Quantiser q(s, opt, bins);
    auto cell = [&](const cv::Vec3b& p) { return q.cell(convert_reference(s, p[0], p[1], p[2], opt)); };
    std::map<std::uint32_t, double> h;
    double max = 0;
    for (int y = 0; y < tpl.rgb.rows; ++y)
        for (int x = 0; x < tpl.rgb.cols; ++x)
            if (tpl.labels.at<std::uint8_t>(y, x) == label) max = std::max(max, ++h[cell(tpl.rgb.at<cv::Vec3b>(y, x))]);
    PixelTruth t;
    for (int y = 0; y < img.rgb.rows; ++y)
        for (int x = 0; x < img.rgb.cols; ++x) {
            const auto it = h.find(cell(img.rgb.at<cv::Vec3b>(y, x)));
            t.score.push_back(it == h.end() ? 0.0 : it->second / max);
            t.label.push_back(img.labels.at<std::uint8_t>(y, x));
        }
    return t;
}

// scikit-learn's average_precision_score, written out: distinct scores
// descending, sum of (R_k - R_{k-1}) P_k.
double per_pixel_ap(const PixelTruth& t, std::uint8_t label) {
    std::vector<std::size_t> order(t.score.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return t.score[a] > t.score[b]; });
    double positives = 0;
    for (auto l : t.label) positives += l == label;
    double tp = 0, n = 0, recall = 0, ap = 0;
    for (std::size_t k = 0; k < order.size();) {
        const double v = t.score[order[k]];
        for (; k < order.size() && t.score[order[k]] == v; ++k) tp += t.label[order[k]] == label, ++n;
        ap += (tp / positives - recall) * (tp / n);
        recall = tp / positives;
    }
    return ap;
}

TEST(Backproject, CountsAndAveragePrecisionEqualAPerPixelReference) {
    const auto img = swatches(80, 60, 5, 0.25, 8.0), tpl = swatches(64, 48, 9, 0.6, 5.0);
    for (Space s : {Space::RGB, Space::HSV, Space::rg, Space::C1C2C3, Space::Lab, Space::I1I2I3})
        for (bool norm : {false, true})
            for (int bins : {16, 32, 64, 128})
                for (double theta : {0.05, 0.3}) {
                    const Templates t = make_templates(counts(tpl, s, norm));
                    ASSERT_EQ(t.colours.size(), 12u);
                    const Detections d = detect(counts(img, s, norm), t, {bins, theta});
                    ASSERT_EQ(d.colours.size(), 12u);
                    for (const ColourDetection& c : d.colours) {
                        const PixelTruth truth = per_pixel_map(*img, *tpl, c.label, s, norm, bins);
                        std::uint64_t tp = 0, fp = 0, fn = 0, pos = 0;
                        for (std::size_t i = 0; i < truth.score.size(); ++i) {
                            const bool detected = truth.score[i] >= theta, mine = truth.label[i] == c.label;
                            tp += detected && mine, fp += detected && !mine, fn += !detected && mine, pos += mine;
                        }
                        const std::string where = std::string(name(s)) + (norm ? "'" : "") + " bins " + std::to_string(bins) + " theta " +
                                                  std::to_string(theta) + " label " + std::to_string(c.label);
                        EXPECT_EQ(c.positives, pos) << where;
                        EXPECT_EQ(c.tp, tp) << where;
                        EXPECT_EQ(c.fp, fp) << where;
                        EXPECT_EQ(c.fn, fn) << where;
                        EXPECT_NEAR(c.ap, per_pixel_ap(truth, c.label), 1e-12) << where;
                    }
                }
}

TEST(Backproject, MergesFrom128BinsEqualConvertingAtTheCoarserCount) {
    const auto img = swatches(96, 72, 3, 0.3, 6.0);
    for (const SpaceInfo& s : all_spaces())
        for (bool norm : {false, true}) {
            const CellCounts fine = counts(img, s.space, norm, 128);
            CellCounts previous = fine;
            for (int bins : {64, 32, 16}) {
                const CellCounts direct = counts(img, s.space, norm, bins);
                const CellCounts merged = merge_counts(fine, bins), stepwise = merge_counts(previous, bins);
                EXPECT_EQ(merged.cells, direct.cells) << s.name << (norm ? "'" : "") << " " << bins;
                EXPECT_EQ(merged.labels, direct.labels) << s.name << " " << bins;
                EXPECT_EQ(merged.counts, direct.counts) << s.name << " " << bins;
                EXPECT_EQ(stepwise.cells, direct.cells) << s.name << " 128 -> ... -> " << bins;
                EXPECT_EQ(stepwise.counts, direct.counts) << s.name << " 128 -> ... -> " << bins;
                previous = stepwise;
            }
        }
}

TEST(Backproject, MergeCellDividesEachChannel) {
    // (b0, b1, b2) = (127, 5, 64) at 128 bins -> (15, 0, 8) at 16.
    const std::uint32_t cell = 127 + 128 * (5 + 128 * 64);
    EXPECT_EQ(merge_cell(cell, 128, 16, 3), 15u + 16u * (0u + 16u * 8u));
    EXPECT_EQ(merge_cell(127 + 128 * 5, 128, 32, 2), 31u + 32u * 1u);
    EXPECT_EQ(merge_cell(cell, 128, 128, 3), cell);
}

TEST(Backproject, ThresholdIsInclusiveAndTemplateOnlyPixelsAreMissed) {
    // A hand-made image: cells 1 and 2 of a 1-channel-like layout. Template:
    // label 3 with 10 pixels in cell 1 and 1 pixel in cell 2 (value 0.1).
    CellCounts img;
    img.space = Space::RGB;
    img.bins = 128;
    img.channels = 3;
    img.cells = {1, 1, 2, 5};
    img.labels = {0, 3, 3, 3};
    img.counts = {4, 6, 2, 7};
    img.pixels = 19;
    Templates t;
    t.space = Space::RGB;
    t.bins = 128;
    t.channels = 3;
    t.colours = {{3, 11, {1, 2}, {10, 1}}};
    const ColourDetection at = detect(img, t, {128, 0.1}).colours[0];
    EXPECT_EQ(at.positives, 15u);
    EXPECT_EQ(at.tp, 8u);  // cells 1 and 2: h / max = 1 and 0.1 >= 0.1
    EXPECT_EQ(at.fp, 4u);
    EXPECT_EQ(at.fn, 7u);  // cell 5 is not in the template
    const ColourDetection above = detect(img, t, {128, 0.11}).colours[0];
    EXPECT_EQ(above.tp, 6u);
    EXPECT_EQ(above.fp, 4u);
    // AP: level 1 (cell 1): R 6/15, P 6/10; level 0.1 (cell 2): R 8/15, P 8/12;
    // level 0 (the rest): R 1, P 15/19.
    EXPECT_NEAR(at.ap, 6.0 / 15 * 0.6 + 2.0 / 15 * (8.0 / 12) + 7.0 / 15 * (15.0 / 19), 1e-15);
}

TEST(Backproject, AbsentColourHasNoAveragePrecisionAndMismatchesAreRejected) {
    const auto img = swatches(48, 36, 1, 0.4, 3.0);
    CellCounts c = counts(img, Space::HSV, false);
    Templates t = make_templates(counts(img, Space::HSV, false));
    // Remove label 4 from the image: recall is undefined, AP NaN.
    for (std::size_t i = 0; i < c.labels.size(); ++i)
        if (c.labels[i] == 4) c.labels[i] = 0;
    const Detections d = detect(c, t, {32, 0.1});
    EXPECT_EQ(d.colours[3].label, 4);
    EXPECT_EQ(d.colours[3].positives, 0u);
    EXPECT_TRUE(std::isnan(d.colours[3].ap));
    EXPECT_THROW(detect(counts(img, Space::HSV, true), t, {32, 0.1}), std::invalid_argument);
    EXPECT_THROW(detect(counts(img, Space::HSL, false), t, {32, 0.1}), std::invalid_argument);
    EXPECT_THROW(detect(c, t, {48, 0.1}), std::invalid_argument);
    EXPECT_THROW(detect(c, t, {32, 0.0}), std::invalid_argument);
}

TEST(Backproject, TemplatesAndDetectionsRoundTripAndRejectDamage) {
    const auto img = swatches(48, 36, 2, 0.4, 3.0);
    const Templates t = make_templates(counts(img, Space::Luv, true));
    const Templates t2 = decode_templates(encode_templates(t));
    ASSERT_EQ(t2.colours.size(), t.colours.size());
    EXPECT_EQ(t2.space, Space::Luv);
    EXPECT_TRUE(t2.normalised);
    for (std::size_t i = 0; i < t.colours.size(); ++i) {
        EXPECT_EQ(t2.colours[i].cells, t.colours[i].cells);
        EXPECT_EQ(t2.colours[i].counts, t.colours[i].counts);
        EXPECT_EQ(t2.colours[i].pixels, t.colours[i].pixels);
    }
    const Detections d = detect(counts(img, Space::Luv, true), t, {64, 0.2});
    const Detections d2 = decode_detections(encode_detections(d));
    ASSERT_EQ(d2.colours.size(), d.colours.size());
    for (std::size_t i = 0; i < d.colours.size(); ++i) {
        EXPECT_EQ(d2.colours[i].tp, d.colours[i].tp);
        EXPECT_EQ(d2.colours[i].ap, d.colours[i].ap);
    }
    auto bytes = encode_templates(t);
    bytes.resize(bytes.size() - 3);
    EXPECT_THROW(decode_templates(bytes), std::runtime_error);
    auto det = encode_detections(d);
    for (std::size_t n = 0; n < det.size(); ++n)
        EXPECT_THROW(decode_detections(std::span<const std::uint8_t>(det.data(), n)), std::runtime_error) << n << " bytes";
    det[0] ^= 1;
    EXPECT_THROW(decode_detections(det), std::runtime_error);
}

TEST(Backproject, DetectionsOfTheFixedWidthFormatAreStillRead) {
    // Format 1, written here to its description: 8-byte counts, a 4-byte template cell count.
    std::vector<std::uint8_t> b;
    auto raw = [&b](const auto& v) {
        const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
        b.insert(b.end(), p, p + sizeof v);
    };
    raw(std::uint32_t{0x54454443}), raw(std::uint32_t{1});
    raw(std::int32_t{static_cast<std::int32_t>(Space::Lab)}), raw(std::int32_t{1}), raw(std::int32_t{32}), raw(0.1), raw(std::uint64_t{1000});
    raw(std::uint32_t{1});
    raw(std::uint8_t{3}), raw(std::uint64_t{400}), raw(std::uint64_t{300}), raw(std::uint64_t{20}), raw(std::uint64_t{100}), raw(0.625),
        raw(std::uint32_t{17});
    const Detections d = decode_detections(b);
    EXPECT_EQ(d.space, Space::Lab);
    EXPECT_TRUE(d.normalised);
    EXPECT_EQ(d.bins, 32);
    EXPECT_EQ(d.pixels, 1000u);
    ASSERT_EQ(d.colours.size(), 1u);
    EXPECT_EQ(d.colours[0].label, 3);
    EXPECT_EQ(d.colours[0].positives, 400u);
    EXPECT_EQ(d.colours[0].tp, 300u);
    EXPECT_EQ(d.colours[0].fp, 20u);
    EXPECT_EQ(d.colours[0].fn, 100u);
    EXPECT_EQ(d.colours[0].ap, 0.625);
    EXPECT_EQ(d.colours[0].template_cells, 17u);
    // Written again, it is format 2 and smaller, and reads back the same.
    const auto now = encode_detections(d);
    EXPECT_LT(now.size(), b.size());
    const Detections again = decode_detections(now);
    EXPECT_EQ(again.colours[0].fn, 100u);
    EXPECT_EQ(again.colours[0].template_cells, 17u);
}

TEST(DistinctColours, SharedTableGivesTheSameCountsAsTheImage) {
    const auto img = swatches(64, 48, 4, 0.3, 5.0);
    const DistinctColours dc = distinct_colours(*img);
    std::uint64_t total = 0;
    for (auto n : dc.counts) total += n;
    EXPECT_EQ(total, img->rgb.total());
    EXPECT_TRUE(std::is_sorted(dc.keys.begin(), dc.keys.end()));
    EXPECT_EQ(std::adjacent_find(dc.keys.begin(), dc.keys.end()), dc.keys.end());
    const auto shared = std::make_shared<const DistinctColours>(dc);
    for (Space s : {Space::YIQ, Space::HSI})
        for (bool norm : {false, true}) {
            const CellCounts a = convert_counts({img, norm, shared}, {s, BlackConvention::Grey, 128});
            const CellCounts b = counts(img, s, norm);
            EXPECT_EQ(a.cells, b.cells);
            EXPECT_EQ(a.counts, b.counts);
            EXPECT_EQ(a.distinct_colours, b.distinct_colours);
        }
}

// ---- against OpenCV's calcHist + calcBackProject ----------------------------

// Our map beside OpenCV's, on float images of the same channel values and
// the same ranges. Pixels in [1, 254] keep every value below the ranges'
// upper ends (OpenCV's ranges are half-open, ours close the last bin).
// Pixels whose float32 value falls in another bin than its double are the
// only ones allowed to differ, and they must be rare.
void expect_map_equals_opencv(Space s, int bins) {
    // The template: each colour's pixels in a less noisy render of the same swatches.
    LabelledImage img = make_swatches({120, 90, 7, 0.3, 3.0});
    LabelledImage tpl = make_swatches({120, 90, 8, 0.3, 2.0});
    for (LabelledImage* m : {&img, &tpl}) {
        cv::max(m->rgb, cv::Scalar(1, 1, 1), m->rgb);
        cv::min(m->rgb, cv::Scalar(254, 254, 254), m->rgb);
    }
    const ConvertOptions opt{false, BlackConvention::Grey};
    const Quantiser q(s, opt, bins);
    auto to_float = [&](const cv::Mat& rgb, cv::Mat& out, cv::Mat& same_bin) {
        out.create(rgb.size(), CV_32FC3);
        same_bin.create(rgb.size(), CV_8UC1);
        for (int y = 0; y < rgb.rows; ++y)
            for (int x = 0; x < rgb.cols; ++x) {
                const auto p = rgb.at<cv::Vec3b>(y, x);
                const Channels v = convert_reference(s, p[0], p[1], p[2], opt);
                Channels f{};
                for (int c = 0; c < 3; ++c) f[c] = static_cast<float>(v[c]), out.at<cv::Vec3f>(y, x)[c] = static_cast<float>(v[c]);
                same_bin.at<std::uint8_t>(y, x) = q.cell(v) == q.cell(f);
            }
    };
    cv::Mat img_f, tpl_f, img_same, tpl_same;
    to_float(img.rgb, img_f, img_same);
    to_float(tpl.rgb, tpl_f, tpl_same);
    ASSERT_EQ(cv::countNonZero(tpl_same), static_cast<int>(tpl_same.total())) << "a template pixel changes bin in float";
    const int channels[] = {0, 1, 2};
    const int sizes[] = {bins, bins, bins};
    float r0[2], r1[2], r2[2];
    float* ranges_p[] = {r0, r1, r2};
    for (int c = 0; c < 3; ++c) {
        const ChannelRange r = histogram_range(s, c, opt);
        ranges_p[c][0] = static_cast<float>(r.lo);
        ranges_p[c][1] = static_cast<float>(r.hi);
    }
    const float* ranges[] = {r0, r1, r2};
    int compared = 0, label_checked = 0;
    for (std::uint8_t label : {1, 5, 7, 12}) {
        const cv::Mat mask = tpl.labels == label;
        cv::Mat hist;
        cv::calcHist(&tpl_f, 1, channels, mask, hist, 3, sizes, ranges);
        double max = 0;
        cv::minMaxIdx(hist, nullptr, &max);
        cv::Mat cv_map;
        cv::calcBackProject(&img_f, 1, channels, hist, cv_map, ranges, 1.0);
        const cv::Mat ours = backproject_map(img.rgb, tpl.rgb, mask, s, false, BlackConvention::Grey, bins);
        int differ = 0;
        for (int y = 0; y < img.rgb.rows; ++y)
            for (int x = 0; x < img.rgb.cols; ++x) {
                if (!img_same.at<std::uint8_t>(y, x)) continue;
                ++compared;
                const auto expected = static_cast<int>(std::lround(255.0 * cv_map.at<float>(y, x) / max));
                differ += ours.at<std::uint8_t>(y, x) != expected;
            }
        EXPECT_EQ(differ, 0) << name(s) << " label " << int(label);
        EXPECT_GT(cv::countNonZero(ours), 50) << "a template that detects nothing proves little";
        ++label_checked;
    }
    EXPECT_EQ(label_checked, 4);
    EXPECT_GE(compared, static_cast<int>(0.999 * 4 * img.rgb.total())) << "too many pixels change bin in float32";
}

TEST(BackprojectMap, EqualsOpenCVCalcBackProjectInRGB) {
    for (int bins : {16, 32, 128}) expect_map_equals_opencv(Space::RGB, bins);
}

TEST(BackprojectMap, EqualsOpenCVCalcBackProjectInHSV) {
    for (int bins : {16, 32, 128}) expect_map_equals_opencv(Space::HSV, bins);
}

}  // namespace
}  // namespace chromasweep
