// The labelled-image codec (palette and planes layouts, the earlier two-PNG
// format) and the distinct colours it carries, against the obvious ways.
#include <gtest/gtest.h>

#include <cstring>
#include <map>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "stages/classes.hpp"
#include "stages/distinct.hpp"
#include "stages/image.hpp"
#include "stages/swatches.hpp"

#include <zstd.h>

namespace chromasweep {
namespace {

std::uint32_t key_at(const LabelledImage& img, int y, int x) {
    const auto p = img.rgb.at<cv::Vec3b>(y, x);
    return std::uint32_t{p[0]} << 24 | std::uint32_t{p[1]} << 16 | std::uint32_t{p[2]} << 8 | img.labels.at<std::uint8_t>(y, x);
}

// Distinct colours the obvious way: a map of every counted pixel.
DistinctColours by_map(const LabelledImage& img) {
    std::map<std::uint32_t, std::uint32_t> m;
    for (int y = 0; y < img.rgb.rows; ++y)
        for (int x = 0; x < img.rgb.cols; ++x)
            if (img.labels.at<std::uint8_t>(y, x) != kIgnoreLabel) ++m[key_at(img, y, x)];
    DistinctColours d;
    for (const auto& [k, n] : m) {
        if (d.keys.empty() || (d.keys.back() >> 8) != (k >> 8)) ++d.colours;
        d.keys.push_back(k), d.counts.push_back(n), d.pixels += n;
    }
    return d;
}

void expect_same(const DistinctColours& a, const DistinctColours& b) {
    EXPECT_EQ(a.keys, b.keys);
    EXPECT_EQ(a.counts, b.counts);
    EXPECT_EQ(a.pixels, b.pixels);
    EXPECT_EQ(a.colours, b.colours);
}

// `levels` values a channel, labels 0..3 and some ignored pixels.
LabelledImage random_image(int rows, int cols, int levels, std::uint32_t seed) {
    LabelledImage img{cv::Mat(rows, cols, CV_8UC3), cv::Mat(rows, cols, CV_8UC1), nullptr, nullptr};
    std::uint64_t s = seed;
    auto next = [&s] {  // SplitMix64's high half
        std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return static_cast<std::uint32_t>((z ^ (z >> 31)) >> 32);
    };
    for (int y = 0; y < rows; ++y)
        for (int x = 0; x < cols; ++x) {
            auto& p = img.rgb.at<cv::Vec3b>(y, x);
            for (int c = 0; c < 3; ++c) p[c] = static_cast<std::uint8_t>((next() >> 8) % levels * (255 / std::max(1, levels - 1)));
            const std::uint32_t l = (next() >> 12) % 20;
            img.labels.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(l == 19 ? kIgnoreLabel : l % 4);
        }
    return img;
}

void expect_pixels_equal(const LabelledImage& a, const LabelledImage& b) {
    ASSERT_EQ(a.rgb.size(), b.rgb.size());
    EXPECT_EQ(cv::norm(a.rgb, b.rgb, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(a.labels, b.labels, cv::NORM_INF), 0.0);
}

TEST(DistinctColours, HashedEqualsAMapOfThePixels) {
    expect_same(distinct_colours(make_swatches({50, 40, 2, 0.4, 5.0})), by_map(make_swatches({50, 40, 2, 0.4, 5.0})));
    for (int levels : {2, 7, 40, 256}) {
        const LabelledImage img = random_image(61, 83, levels, 7u + static_cast<std::uint32_t>(levels));
        expect_same(distinct_colours(img), by_map(img));
    }
}

TEST(DistinctColours, MorePairsThanTheTableHoldsAreSortedInstead) {
    // 1.2 M pixels of random colours: beyond the 2^20 pairs the table takes.
    const LabelledImage img = random_image(1100, 1100, 256, 3);
    expect_same(distinct_colours(img), by_map(img));
}

TEST(Palette, IndexesEveryPixelIgnoredOnesToo) {
    const LabelledImage img = random_image(37, 53, 5, 11);
    const auto p = palette_of(img);
    ASSERT_TRUE(p);
    ASSERT_EQ(p->index.size(), img.rgb.total());
    EXPECT_TRUE(std::is_sorted(p->keys.begin(), p->keys.end()));
    std::map<std::uint32_t, std::uint32_t> seen;
    for (int y = 0; y < img.rgb.rows; ++y)
        for (int x = 0; x < img.rgb.cols; ++x) {
            const std::uint32_t k = key_at(img, y, x);
            ASSERT_EQ(p->keys[p->index[static_cast<std::size_t>(y * img.rgb.cols + x)]], k);
            ++seen[k];
        }
    ASSERT_EQ(seen.size(), p->keys.size());
    std::size_t i = 0;
    for (const auto& [k, n] : seen) EXPECT_EQ(p->counts[i++], n);
    expect_same(distinct_from_pairs(p->keys, p->counts), by_map(img));
    // More pairs than 16 bits index: none.
    EXPECT_FALSE(palette_of(random_image(500, 500, 256, 5)));
}

// A palette made from the pairs an image carries (a render's, counted once
// for the image) is the one counting its pixels makes, to every index, and
// encodes to the same bytes; an image whose pairs leave pixels out (ignored
// ones) is counted instead; with too many pairs there is none either way.
TEST(Palette, FromTheImagesOwnPairsIsTheOneCountingMakes) {
    auto none_ignored = [](LabelledImage img) {
        img.labels.setTo(1, img.labels == kIgnoreLabel);
        return img;
    };
    for (int levels : {2, 5, 40}) {
        LabelledImage img = none_ignored(random_image(61, 83, levels, 30u + static_cast<std::uint32_t>(levels)));
        const auto counted = palette_of(img);
        const auto bytes = encode_labelled_image(img);
        img.distinct = std::make_shared<const DistinctColours>(distinct_colours(img));
        const auto given = palette_of(img);
        ASSERT_TRUE(counted && given) << levels;
        EXPECT_EQ(given->keys, counted->keys);
        EXPECT_EQ(given->counts, counted->counts);
        EXPECT_EQ(given->index, counted->index);
        EXPECT_EQ(encode_labelled_image(img), bytes);
    }
    LabelledImage ignored = random_image(37, 53, 5, 11);
    const auto counted = palette_of(ignored);
    ignored.distinct = std::make_shared<const DistinctColours>(distinct_colours(ignored));
    ASSERT_LT(ignored.distinct->pixels, ignored.rgb.total());
    const auto given = palette_of(ignored);
    ASSERT_TRUE(counted && given);
    EXPECT_EQ(given->keys, counted->keys);
    EXPECT_EQ(given->index, counted->index);
    LabelledImage many = none_ignored(random_image(500, 500, 256, 5));
    many.distinct = std::make_shared<const DistinctColours>(distinct_colours(many));
    EXPECT_FALSE(palette_of(many));
    // Pairs that are not the pixels' (a pixel changed after they were
    // counted) are refused, not indexed as some other colour.
    LabelledImage stale = none_ignored(random_image(40, 30, 3, 8));
    stale.distinct = std::make_shared<const DistinctColours>(distinct_colours(stale));
    stale.rgb.at<cv::Vec3b>(7, 9) = cv::Vec3b(1, 2, 3);
    EXPECT_THROW((void)palette_of(stale), std::logic_error);
}

TEST(LabelledImageCodec, PaletteRoundTripsWithItsDistinctColours) {
    const LabelledImage a = random_image(48, 64, 6, 21);
    const auto bytes = encode_labelled_image(a);
    EXPECT_EQ(bytes, encode_labelled_image(a));  // the same bytes every time
    const LabelledImage b = decode_labelled_image(bytes);
    expect_pixels_equal(a, b);
    ASSERT_TRUE(b.distinct);
    expect_same(*b.distinct, by_map(a));
    EXPECT_FALSE(b.classes);
}

TEST(LabelledImageCodec, ManyColoursGoAsPlanesWithTheirClassSet) {
    LabelledImage a = random_image(500, 500, 256, 9);
    a.classes = std::make_shared<const ClassSet>(ClassSet{{{1, "cat", std::nullopt}, {2, "dog", std::nullopt}, {3, "owl", std::nullopt}}});
    const LabelledImage b = decode_labelled_image(encode_labelled_image(a));
    expect_pixels_equal(a, b);
    EXPECT_FALSE(b.distinct);  // computed on demand
    ASSERT_TRUE(b.classes);
    EXPECT_EQ(*b.classes, *a.classes);
}

TEST(LabelledImageCodec, ReadsTheEarlierTwoPngFormat) {
    const LabelledImage a = random_image(20, 30, 4, 2);
    cv::Mat bgr;
    cv::cvtColor(a.rgb, bgr, cv::COLOR_RGB2BGR);
    std::vector<std::uint8_t> p1, p2, bytes;
    cv::imencode(".png", bgr, p1);
    cv::imencode(".png", a.labels, p2);
    auto put = [&bytes](const std::vector<std::uint8_t>& plane) {
        for (int i = 0; i < 8; ++i) bytes.push_back(static_cast<std::uint8_t>(plane.size() >> (8 * i)));
        bytes.insert(bytes.end(), plane.begin(), plane.end());
    };
    put(p1);
    put(p2);
    const LabelledImage b = decode_labelled_image(bytes);
    expect_pixels_equal(a, b);
    EXPECT_FALSE(b.distinct);
}

TEST(LabelledImageCodec, RejectsEveryTruncationAndForgery) {
    const LabelledImage a = random_image(16, 24, 3, 4);
    const auto bytes = encode_labelled_image(a);
    for (std::size_t n = 0; n < bytes.size(); ++n) {
        const std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n));
        EXPECT_THROW(decode_labelled_image(cut), std::runtime_error) << n << " bytes";
    }
    // The layout byte follows magic, format, width and height.
    auto forged = bytes;
    forged[16] = 7;
    EXPECT_THROW(decode_labelled_image(forged), std::runtime_error);
    // Claimed dimensions beyond 2^30 pixels.
    forged = bytes;
    std::uint32_t huge = 1u << 20;
    std::memcpy(forged.data() + 8, &huge, 4);
    std::memcpy(forged.data() + 12, &huge, 4);
    EXPECT_THROW(decode_labelled_image(forged), std::runtime_error);
    // Palettes written here, to the format's description: each malformed one is refused.
    auto record = [](std::vector<std::uint64_t> deltas, std::vector<std::uint16_t> index) {
        std::vector<std::uint8_t> out;
        auto u32 = [&out](std::uint32_t v) { for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i))); };
        auto varint = [&out](std::uint64_t v) {
            for (; v >= 0x80; v >>= 7) out.push_back(static_cast<std::uint8_t>(v | 0x80));
            out.push_back(static_cast<std::uint8_t>(v));
        };
        u32(0x494C5343), u32(2), u32(static_cast<std::uint32_t>(index.size())), u32(1);
        out.push_back(1);
        auto zstd = [&out](const void* data, std::size_t size) {
            std::vector<std::uint8_t> frame(ZSTD_compressBound(size));
            frame.resize(ZSTD_compress(frame.data(), frame.size(), data, size, 3));
            for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(frame.size() >> (8 * i)));
            out.insert(out.end(), frame.begin(), frame.end());
        };
        varint(deltas.size());
        const std::size_t at = out.size();
        for (auto d : deltas) varint(d);
        const std::vector<std::uint8_t> coded(out.begin() + static_cast<std::ptrdiff_t>(at), out.end());
        out.resize(at);
        varint(coded.size());
        zstd(coded.data(), coded.size());
        zstd(index.data(), 2 * index.size());
        return out;
    };
    const LabelledImage ok = decode_labelled_image(record({0x10203001, 0x100}, {0, 1, 1, 0}));
    EXPECT_EQ(ok.rgb.at<cv::Vec3b>(0, 1), cv::Vec3b(0x10, 0x20, 0x31));
    EXPECT_EQ(ok.labels.at<std::uint8_t>(0, 0), 1);
    ASSERT_TRUE(ok.distinct);
    EXPECT_EQ(ok.distinct->counts, (std::vector<std::uint32_t>{2, 2}));
    EXPECT_THROW(decode_labelled_image(record({0x10203001, 0x100}, {0, 2, 1, 0})), std::runtime_error);  // index outside the palette
    EXPECT_THROW(decode_labelled_image(record({0x10203001, 0}, {0, 1, 1, 0})), std::runtime_error);      // a key repeated
    EXPECT_THROW(decode_labelled_image(record({0xfffffff0, 0x100}, {0, 1, 1, 0})), std::runtime_error);  // beyond 32 bits
    EXPECT_THROW(decode_labelled_image(record({0x10203001, 0x100}, {0, 0, 0, 0})), std::runtime_error);  // a colour no pixel has
    EXPECT_THROW(decode_labelled_image(record({}, {})), std::runtime_error);                              // no pixels
}

}  // namespace
}  // namespace chromasweep
