// The study's conventions as switches (docs/conventions.md): 8-bit
// normalisation, OpenCV's conversions, bin widths and the "> 0" threshold,
// each checked against OpenCV or an independent computation here.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <set>

#include <opencv2/imgproc.hpp>

#include "stages/backproject.hpp"
#include "stages/colour/quantise.hpp"
#include "stages/colour/reference.hpp"
#include "stages/convert.hpp"
#include "stages/distinct.hpp"
#include "stages/templates.hpp"

namespace chromasweep {
namespace {

// A random labelled image, with black, white and greys among its pixels.
LabelledImage random_image(int w, int h, std::uint32_t seed) {
    std::mt19937 rng(seed);
    LabelledImage img;
    img.rgb.create(h, w, CV_8UC3);
    img.labels.create(h, w, CV_8UC1);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            cv::Vec3b px{static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(rng())};
            const int k = static_cast<int>(rng() % 16);
            if (k == 0) px = {0, 0, 0};
            if (k == 1) px = {255, 255, 255};
            if (k == 2) px[1] = px[2] = px[0];
            img.rgb.at<cv::Vec3b>(y, x) = px;
            img.labels.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(rng() % 4);
        }
    return img;
}

// (cell, label) -> pixels, from a cell function of each pixel.
template <class CellOf>
std::map<std::pair<std::uint32_t, int>, std::uint64_t> counts_of(const LabelledImage& img, CellOf cell_of) {
    std::map<std::pair<std::uint32_t, int>, std::uint64_t> out;
    for (int y = 0; y < img.rgb.rows; ++y)
        for (int x = 0; x < img.rgb.cols; ++x) ++out[{cell_of(y, x), img.labels.at<std::uint8_t>(y, x)}];
    return out;
}

std::map<std::pair<std::uint32_t, int>, std::uint64_t> counts_of(const CellCounts& c) {
    std::map<std::pair<std::uint32_t, int>, std::uint64_t> out;
    for (std::size_t i = 0; i < c.cells.size(); ++i) out[{c.cells[i], c.labels[i]}] += c.counts[i];
    return out;
}

TEST(Conventions, Uint8NormalisationIsOpenCvsRoundingOfTheDoubleRatio) {
    // Every (c, sum) an 8-bit pixel can have, against OpenCV's convertTo of
    // 255 c / sum computed in double (halves to even).
    std::vector<double> ratios;
    std::vector<std::pair<int, int>> pairs;
    for (int sum = 1; sum <= 765; ++sum)
        for (int c = 0; c <= std::min(sum, 255); ++c) ratios.push_back(255.0 * c / sum), pairs.emplace_back(c, sum);
    cv::Mat rounded;
    cv::Mat(ratios).convertTo(rounded, CV_8U);
    int halves = 0;
    for (std::size_t i = 0; i < pairs.size(); ++i) {
        const auto [c, sum] = pairs[i];
        ASSERT_EQ(normalised_uint8(c, sum), rounded.at<std::uint8_t>(static_cast<int>(i))) << c << " / " << sum;
        halves += (2 * 255 * c) % (2 * sum) == sum;
    }
    EXPECT_GT(halves, 100);  // the ties to even were exercised
    EXPECT_EQ(normalised_uint8(0, 0), 0);
    EXPECT_EQ(normalised_uint8(1, 6), 42);  // 42.5: to even
    EXPECT_EQ(normalised_uint8(1, 2), 128);  // 127.5: to even
}

TEST(Conventions, Uint8NormalisedImageConvertsAsThe8BitImageItStoresFor) {
    const auto img = std::make_shared<const LabelledImage>(random_image(61, 47, 3));
    // The normalised image as the study's code makes it: OpenCV arithmetic in double, rounded to 8 bits.
    cv::Mat f, sum, rounded;
    img->rgb.convertTo(f, CV_64FC3);
    std::vector<cv::Mat> ch;
    cv::split(f, ch);
    sum = ch[0] + ch[1] + ch[2];
    for (auto& c : ch) {
        cv::Mat q;
        cv::divide(c * 255.0, sum, q);  // OpenCV's divide: 0 where sum is 0
        c = q;
    }
    cv::merge(ch, f);
    f.convertTo(rounded, CV_8UC3);
    const auto as_8bit = std::make_shared<const LabelledImage>(LabelledImage{rounded, img->labels, img->classes, nullptr});

    const NormalisedImage n = normalise(img, {true, NormaliseRounding::Uint8});
    ASSERT_TRUE(n.rounded);
    EXPECT_EQ(n.colours->pixels, img->rgb.total());
    const NormalisedImage plain = normalise(as_8bit, {false, NormaliseRounding::Exact});
    for (Space s : {Space::RGB, Space::XYZ, Space::HSI, Space::rg, Space::Opp, Space::Luv}) {
        const ConvertParams p{s, BlackConvention::Grey, 64};
        const CellCounts a = convert_counts(n, p), b = convert_counts(plain, p);
        EXPECT_TRUE(a.normalised);
        EXPECT_TRUE(a.rounded);
        EXPECT_FALSE(b.normalised);
        EXPECT_EQ(a.cells, b.cells) << name(s);
        EXPECT_EQ(a.labels, b.labels) << name(s);
        EXPECT_EQ(a.counts, b.counts) << name(s);
        // And it is not the exact normalisation.
        if (s == Space::XYZ) {
            EXPECT_NE(a.cells, convert_counts(normalise(img, {true, NormaliseRounding::Exact}), p).cells);
        }
    }
    // Without normalisation the rounding changes nothing.
    EXPECT_FALSE(normalise(img, {false, NormaliseRounding::Uint8}).rounded);
}

// The cell of an 8-bit OpenCV output pixel as the convert stage documents it.
std::uint32_t opencv_cell(const cv::Vec3b& v, Space s, int bins) {
    const bool hls = s == Space::HSL, hue = s == Space::HSV || s == Space::HSL;
    const int order[3] = {0, hls ? 2 : 1, hls ? 1 : 2};
    std::uint32_t cell = 0;
    for (int c = 2; c >= 0; --c) {
        const int levels = hue && c == 0 ? 180 : 256;
        cell = cell * bins + static_cast<std::uint32_t>(std::min<int>(v[order[c]], levels - 1) * bins / levels);
    }
    return cell;
}

int opencv_code(Space s) {
    switch (s) {
        case Space::XYZ: return cv::COLOR_RGB2XYZ;
        case Space::Lab: return cv::COLOR_RGB2Lab;
        case Space::Luv: return cv::COLOR_RGB2Luv;
        case Space::HSV: return cv::COLOR_RGB2HSV;
        case Space::HSL: return cv::COLOR_RGB2HLS;
        default: return cv::COLOR_RGB2YCrCb;
    }
}

TEST(Conventions, OpenCvConversionBinsCvtColorsEightBitChannels) {
    const auto img = std::make_shared<const LabelledImage>(random_image(73, 59, 5));
    for (Space s : {Space::XYZ, Space::Lab, Space::Luv, Space::HSV, Space::HSL, Space::YCrCb}) {
        ASSERT_TRUE(opencv_converts(s));
        cv::Mat out;
        cv::cvtColor(img->rgb, out, opencv_code(s));  // the whole image at once, as the study's code
        for (int bins : {16, 128}) {
            const CellCounts c = convert_counts(normalise(img, {}), {s, BlackConvention::Grey, bins, Conversion::OpenCV});
            EXPECT_EQ(c.conversion, Conversion::OpenCV);
            EXPECT_EQ(counts_of(c), counts_of(*img, [&](int y, int x) { return opencv_cell(out.at<cv::Vec3b>(y, x), s, bins); }))
                << name(s) << " at " << bins << " bins";
            // Coarser bins merge exactly, as the CIE cells do.
            if (bins == 128) {
                EXPECT_EQ(counts_of(merge_counts(c, 16)),
                          counts_of(convert_counts(normalise(img, {}), {s, BlackConvention::Grey, 16, Conversion::OpenCV})));
            }
        }
        // The CIE definitions differ from OpenCV's 8-bit channels somewhere.
        EXPECT_NE(convert_counts(normalise(img, {}), {s, BlackConvention::Grey, 128, Conversion::OpenCV}).cells,
                  convert_counts(normalise(img, {}), {s, BlackConvention::Grey, 128, Conversion::Cie}).cells)
            << name(s);
    }
    // C1C2C3 over the authors' [-pi/2, pi/2]: its values, in [0, pi/2], fill the upper half of each channel's bins.
    {
        const int bins = 16;
        const CellCounts c = convert_counts(normalise(img, {}), {Space::C1C2C3, BlackConvention::Grey, bins, Conversion::OpenCV});
        EXPECT_EQ(c.conversion, Conversion::OpenCV);
        EXPECT_EQ(counts_of(c), counts_of(*img, [&](int y, int x) {
                      const cv::Vec3b p = img->rgb.at<cv::Vec3b>(y, x);
                      const Channels v = convert_reference(Space::C1C2C3, p[0], p[1], p[2]);
                      std::uint32_t cell = 0;
                      for (int ch = 2; ch >= 0; --ch)
                          cell = cell * bins + static_cast<std::uint32_t>(std::min(bins - 1.0, std::floor((v[ch] / std::numbers::pi + 0.5) * bins)));
                      return cell;
                  }));
        for (std::uint32_t cell : c.cells)
            for (int ch = 0; ch < 3; ++ch, cell /= bins) EXPECT_GE(static_cast<int>(cell % bins), bins / 2);
    }
    // The other spaces OpenCV lacks convert as before.
    for (Space s : {Space::RGB, Space::UVW, Space::xyY}) {
        EXPECT_FALSE(conversion_changes(s));
        const CellCounts a = convert_counts(normalise(img, {}), {s, BlackConvention::Grey, 32, Conversion::OpenCV});
        const CellCounts b = convert_counts(normalise(img, {}), {s, BlackConvention::Grey, 32, Conversion::Cie});
        EXPECT_EQ(a.cells, b.cells);
        EXPECT_EQ(a.counts, b.counts);
    }
}

TEST(Conventions, OpenCvConversionOfExactlyNormalisedPixelsUsesItsFloatRanges) {
    const auto img = std::make_shared<const LabelledImage>(random_image(41, 37, 9));
    // Float input in [0, 1]: c / (R + G + B); black on the grey axis.
    cv::Mat f(img->rgb.size(), CV_32FC3);
    for (int y = 0; y < f.rows; ++y)
        for (int x = 0; x < f.cols; ++x) {
            const cv::Vec3b p = img->rgb.at<cv::Vec3b>(y, x);
            const PixelInput px = prepare_pixel(p[0], p[1], p[2], {true, BlackConvention::Grey});
            f.at<cv::Vec3f>(y, x) = {static_cast<float>(px.r), static_cast<float>(px.g), static_cast<float>(px.b)};
        }
    struct Case {
        Space s;
        double lo[3], hi[3];
    };
    const Case cases[] = {{Space::XYZ, {0, 0, 0}, {0.950456, 1, 1.088754}}, {Space::Lab, {0, -127, -127}, {100, 127, 127}},
                          {Space::HSV, {0, 0, 0}, {360, 1, 1}}, {Space::YCrCb, {0, 0, 0}, {1, 1, 1}}};
    for (const Case& k : cases) {
        cv::Mat out;
        cv::cvtColor(f, out, opencv_code(k.s));
        const int bins = 32;
        const CellCounts c = convert_counts(normalise(img, {true}), {k.s, BlackConvention::Grey, bins, Conversion::OpenCV});
        EXPECT_TRUE(c.normalised);
        EXPECT_FALSE(c.rounded);
        EXPECT_EQ(counts_of(c), counts_of(*img,
                                          [&](int y, int x) {
                                              const cv::Vec3f v = out.at<cv::Vec3f>(y, x);
                                              std::uint32_t cell = 0;
                                              for (int ch = 2; ch >= 0; --ch) {
                                                  double b = std::floor((v[ch] - k.lo[ch]) * bins / (k.hi[ch] - k.lo[ch]));
                                                  if (k.s == Space::HSV && ch == 0) b = std::fmod(b, bins);
                                                  cell = cell * bins + static_cast<std::uint32_t>(std::clamp(b, 0.0, bins - 1.0));
                                              }
                                              return cell;
                                          }))
            << name(k.s);
    }
}

TEST(Conventions, ConventionsSurviveEncodingAndDefaultsKeepTheOldFormat) {
    const auto img = std::make_shared<const LabelledImage>(random_image(17, 13, 11));
    const CellCounts plain = convert_counts(normalise(img, {true}), {Space::Lab, BlackConvention::Grey, 64});
    const std::vector<std::uint8_t> bytes = encode_cell_counts(plain);
    EXPECT_EQ(bytes[4], 2);  // format 2, as before conventions existed
    const CellCounts study = convert_counts(normalise(img, {true, NormaliseRounding::Uint8}), {Space::Lab, BlackConvention::Grey, 64, Conversion::OpenCV});
    const std::vector<std::uint8_t> study_bytes = encode_cell_counts(study);
    EXPECT_EQ(study_bytes[4], 3);
    const CellCounts back = decode_cell_counts(study_bytes);
    EXPECT_TRUE(back.rounded);
    EXPECT_EQ(back.conversion, Conversion::OpenCV);
    EXPECT_EQ(back.cells, study.cells);
    EXPECT_EQ(encode_cell_counts(back), study_bytes);
    const Templates t = make_templates(study);
    EXPECT_EQ(encode_templates(make_templates(plain))[4], 1);
    const Templates tb = decode_templates(encode_templates(t));
    EXPECT_TRUE(tb.rounded);
    EXPECT_EQ(tb.conversion, Conversion::OpenCV);
    // A corrupted conventions word is refused, not guessed.
    std::vector<std::uint8_t> bad = study_bytes;
    bad[20] = 0x7f;  // the conventions int32 after magic, format, space, normalised, black
    EXPECT_THROW(decode_cell_counts(bad), std::runtime_error);
    // Image and templates under different conventions are not compared.
    EXPECT_THROW(detect(plain, make_templates(convert_counts(normalise(img, {true}), {Space::Lab, BlackConvention::Grey, 64, Conversion::OpenCV})),
                        {16}),
                 std::invalid_argument);
    EXPECT_THROW(detect(plain, t, {16}), std::invalid_argument);
}

TEST(Conventions, BinWidthIsBinsOf256AndAnyMassDetectsEveryTemplateCell) {
    const auto img = std::make_shared<const LabelledImage>(random_image(97, 89, 13));
    const auto ref = std::make_shared<const LabelledImage>(random_image(31, 29, 14));
    const CellCounts counts = convert_counts(normalise(img, {}), {Space::HSV, BlackConvention::Grey, 128});
    const Templates tpl = make_templates(convert_counts(normalise(ref, {}), {Space::HSV, BlackConvention::Grey, 128}));
    for (int width : {2, 16, 32, 64, 128}) {
        const Detections w = detect(counts, tpl, {width, 0.1, Binning::Width});
        const Detections c = detect(counts, tpl, {256 / width, 0.1});
        EXPECT_EQ(w.bins, 256 / width);
        ASSERT_EQ(w.colours.size(), c.colours.size());
        for (std::size_t k = 0; k < w.colours.size(); ++k) EXPECT_EQ(w.colours[k].tp, c.colours[k].tp);
    }
    EXPECT_THROW(detect(counts, tpl, {48, 0.1, Binning::Width}), std::invalid_argument);
    EXPECT_THROW(bins_per_channel({3, 0.1, Binning::Width}), std::invalid_argument);

    // "> 0": every pixel whose cell holds template mass, counted independently.
    const Detections any = detect(counts, tpl, {16, 0.5, Binning::Count, Threshold::Any});
    const Detections tiny = detect(counts, tpl, {16, 1e-9});
    EXPECT_EQ(any.theta, 0.0);
    const CellCounts merged = merge_counts(counts, 16);
    for (std::size_t k = 0; k < any.colours.size(); ++k) {
        const ColourTemplate& t = tpl.colours[k];
        std::set<std::uint32_t> cells;
        for (std::uint32_t cell : t.cells) cells.insert(merge_cell(cell, 128, 16, 3));
        std::uint64_t tp = 0, fp = 0;
        for (std::size_t i = 0; i < merged.cells.size(); ++i)
            if (cells.count(merged.cells[i])) (merged.labels[i] == t.label ? tp : fp) += merged.counts[i];
        EXPECT_EQ(any.colours[k].tp, tp);
        EXPECT_EQ(any.colours[k].fp, fp);
        EXPECT_EQ(any.colours[k].tp, tiny.colours[k].tp);
        EXPECT_GE(any.colours[k].tp + any.colours[k].fp, detect(counts, tpl, {16, 0.5}).colours[k].tp);
    }
}

TEST(Conventions, Map8IsCalcBackProjectOfTheMinMaxScaledHistogramAbove0) {
    const auto img = std::make_shared<const LabelledImage>(random_image(97, 89, 21));
    const auto ref = std::make_shared<const LabelledImage>(random_image(53, 47, 22));
    const CellCounts counts = convert_counts(normalise(img, {}), {Space::RGB, BlackConvention::Grey, 128});
    const Templates tpl = make_templates(convert_counts(normalise(ref, {}), {Space::RGB, BlackConvention::Grey, 128}));
    int filled = 0;
    for (int bins : {2, 16}) {
        const Detections m = detect(counts, tpl, {bins, 0.1, Binning::Count, Threshold::Map8});
        EXPECT_EQ(m.theta, kMap8Theta);
        const CellCounts merged = merge_counts(counts, bins);
        const int cells = bins * bins * bins;
        for (std::size_t k = 0; k < m.colours.size(); ++k) {
            // The study's way: the dense float histogram, cv::normalize to 0-255 min-max, the 8-bit map.
            cv::Mat hist(1, cells, CV_32F, cv::Scalar(0));
            for (std::size_t i = 0; i < tpl.colours[k].cells.size(); ++i)
                hist.at<float>(0, static_cast<int>(merge_cell(tpl.colours[k].cells[i], 128, bins, 3))) += static_cast<float>(tpl.colours[k].counts[i]);
            double lo = 0;
            cv::minMaxLoc(hist, &lo);
            filled += lo > 0;
            cv::normalize(hist, hist, 0, 255, cv::NORM_MINMAX);
            std::uint64_t tp = 0, fp = 0;
            for (std::size_t i = 0; i < merged.cells.size(); ++i)
                if (cv::saturate_cast<std::uint8_t>(hist.at<float>(0, static_cast<int>(merged.cells[i]))) > 0)
                    (merged.labels[i] == tpl.colours[k].label ? tp : fp) += merged.counts[i];
            EXPECT_EQ(m.colours[k].tp, tp) << bins << " bins, colour " << int(m.colours[k].label);
            EXPECT_EQ(m.colours[k].fp, fp) << bins << " bins, colour " << int(m.colours[k].label);
        }
    }
    EXPECT_GT(filled, 0);  // some template filled every cell at 2 bins: its least cell is not detected
}

}  // namespace
}  // namespace chromasweep
