// Label sets (stages/classes.hpp) as the values carry them, the ignore label,
// and templates pooled from a training set and held out for a fold.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "stages/backproject.hpp"
#include "stages/classes.hpp"
#include "stages/convert.hpp"
#include "stages/distinct.hpp"
#include "stages/templates.hpp"

namespace chromasweep {
namespace {

std::shared_ptr<const ClassSet> objects() {
    return std::make_shared<const ClassSet>(ClassSet{{{1, "forklift", std::array<std::uint8_t, 3>{250, 200, 0}}, {7, "vest", std::nullopt}}});
}

// A 6x4 image: the left half value 1, the right half value 7, one row of ignore.
std::shared_ptr<const LabelledImage> image(std::uint8_t r, std::shared_ptr<const ClassSet> classes) {
    auto img = std::make_shared<LabelledImage>();
    img->rgb = cv::Mat(4, 6, CV_8UC3, cv::Scalar(r, 40, 200));
    img->labels = cv::Mat(4, 6, CV_8UC1, cv::Scalar(1));
    img->labels(cv::Rect(3, 0, 3, 4)).setTo(7);
    img->labels.row(3).setTo(kIgnoreLabel);
    img->rgb.row(3).setTo(cv::Scalar(0, 255, 0));  // a colour only the ignored pixels have
    img->classes = std::move(classes);
    return img;
}

CellCounts counts(const std::shared_ptr<const LabelledImage>& img, Space s = Space::HSV) {
    return convert_counts(NormalisedImage{img, false, nullptr}, {s, BlackConvention::Grey, 32});
}

TEST(Classes, TheWheelsSetStoresNothingSoOldBytesReadTheSame) {
    auto wheel = image(200, nullptr);
    const auto bytes = encode_labelled_image(*wheel);
    auto explicit_wheel = image(200, colour_wheel_classes_ptr());
    EXPECT_EQ(encode_labelled_image(*explicit_wheel), bytes) << "the wheel's set, given or not, is the same bytes";
    EXPECT_EQ(decode_labelled_image(bytes).classes, nullptr);
    const CellCounts c = counts(wheel);
    EXPECT_EQ(encode_cell_counts(c), encode_cell_counts(counts(explicit_wheel)));
}

TEST(Classes, EveryValueThatTravelsCarriesItsSet) {
    const auto img = image(200, objects());
    const LabelledImage back = decode_labelled_image(encode_labelled_image(*img));
    ASSERT_NE(back.classes, nullptr);
    EXPECT_EQ(*back.classes, *objects());
    const CellCounts c = counts(img);
    ASSERT_NE(c.classes, nullptr);
    EXPECT_EQ(*decode_cell_counts(encode_cell_counts(c)).classes, *objects());
    const Templates t = make_templates(c);
    EXPECT_EQ(*decode_templates(encode_templates(t)).classes, *objects());
    const Detections d = detect(c, t, BackprojectParams{32, 0.1});
    ASSERT_NE(d.classes, nullptr);
    EXPECT_EQ(*decode_detections(encode_detections(d)).classes, *objects());
    EXPECT_EQ(classes_or_wheel(d.classes).name_of(7), "vest");
    EXPECT_EQ(classes_or_wheel(nullptr).name_of(3), "g");
    EXPECT_EQ(classes_or_wheel(d.classes).name_of(9), "label9");
}

TEST(Classes, ABadSetIsRefusedSayingWhich) {
    auto error = [](const ClassSet& s) {
        try {
            check_classes(s);
        } catch (const std::invalid_argument& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    EXPECT_NE(error(ClassSet{{{0, "bg", {}}}}).find("values 1..254"), std::string::npos);
    EXPECT_NE(error(ClassSet{{{255, "x", {}}}}).find("values 1..254"), std::string::npos);
    EXPECT_NE(error(ClassSet{{{2, "a", {}}, {1, "b", {}}}}).find("ascending"), std::string::npos);
    EXPECT_NE(error(ClassSet{{{1, "a", {}}, {2, "a", {}}}}).find("also class 1's"), std::string::npos);
    EXPECT_NE(error(ClassSet{{{1, "", {}}}}).find("needs a name"), std::string::npos);
    EXPECT_NE(error(ClassSet{{{1, "a\nb", {}}}}).find("control"), std::string::npos);
    EXPECT_EQ(error(*objects()), "");
    // A stored set that fails the rules is bad data, not a set.
    auto img = image(10, std::make_shared<const ClassSet>(ClassSet{{{1, "a", {}}, {2, "a", {}}}}));
    EXPECT_THROW(decode_labelled_image(encode_labelled_image(*img)), std::runtime_error);
}

TEST(Classes, IgnoredPixelsCountNowhere) {
    const auto img = image(200, objects());
    const DistinctColours dc = distinct_colours(*img);
    EXPECT_EQ(dc.pixels, 18u) << "the 6 ignored pixels are left out";
    for (std::uint32_t k : dc.keys) EXPECT_NE(DistinctColours::label(k), kIgnoreLabel);
    const CellCounts c = counts(img);
    EXPECT_EQ(c.pixels, 18u);
    const Templates t = make_templates(c);
    std::uint64_t in_templates = 0;
    for (const auto& col : t.colours) in_templates += col.pixels;
    EXPECT_EQ(in_templates, 18u);
    const Detections d = detect(c, t, BackprojectParams{32, 0.1});
    for (const auto& col : d.colours) EXPECT_EQ(col.tp + col.fn, col.positives);
    EXPECT_EQ(d.pixels, 18u);
}

TEST(Classes, ImagesAndTemplatesOfDifferentSetsAreNotScoredTogether) {
    const CellCounts mine = counts(image(200, objects())), wheel = counts(image(200, nullptr));
    try {
        detect(wheel, make_templates(mine), BackprojectParams{32, 0.1});
        FAIL() << "accepted";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("are not the templates' (forklift, vest)"), std::string::npos) << e.what();
    }
}

TEST(PooledTemplates, APoolIsTheSumOfItsImagesCellByCell) {
    const CellCounts a = counts(image(200, objects())), b = counts(image(90, objects())), c = counts(image(200, objects()));
    const Templates pool = pool_templates({&a, &b, &c});
    ASSERT_EQ(pool.colours.size(), 2u);
    EXPECT_EQ(pool.colours[0].pixels, 27u);  // 9 pixels of class 1 in each image
    const Templates ta = make_templates(a), tb = make_templates(b);
    // Images a and c are the same: their cell holds twice a's count.
    EXPECT_EQ(pool.find(1)->cells.size(), 2u);
    for (std::size_t i = 0; i < pool.find(1)->cells.size(); ++i) {
        const std::uint32_t cell = pool.find(1)->cells[i];
        std::uint64_t want = 0;
        for (const auto* t : {&ta, &tb, &ta})
            for (std::size_t k = 0; k < t->find(1)->cells.size(); ++k)
                if (t->find(1)->cells[k] == cell) want += t->find(1)->counts[k];
        EXPECT_EQ(pool.find(1)->counts[i], want);
    }
    EXPECT_EQ(*pool.classes, *objects());
}

TEST(PooledTemplates, AFoldsHoldoutIsTheWholeLessTheFoldExactly) {
    const CellCounts a = counts(image(200, objects())), b = counts(image(90, objects())), c = counts(image(30, objects()));
    const Templates all = pool_templates({&a, &b, &c}), fold = pool_templates({&b});
    const Templates held = holdout_templates(all, fold);
    const Templates want = pool_templates({&a, &c});
    ASSERT_EQ(held.colours.size(), want.colours.size());
    for (std::size_t i = 0; i < want.colours.size(); ++i) {
        EXPECT_EQ(held.colours[i].label, want.colours[i].label);
        EXPECT_EQ(held.colours[i].cells, want.colours[i].cells) << "no cell of b's colour is left";
        EXPECT_EQ(held.colours[i].counts, want.colours[i].counts);
        EXPECT_EQ(held.colours[i].pixels, want.colours[i].pixels);
    }
    // A class wholly in the fold has no template left.
    const Templates only_b = holdout_templates(pool_templates({&b}), fold);
    EXPECT_TRUE(only_b.colours.empty());
}

TEST(PooledTemplates, MismatchesAreRefusedNamingWhat) {
    const CellCounts a = counts(image(200, objects())), hsv_wheel = counts(image(200, nullptr)), lab = counts(image(200, objects()), Space::Lab);
    EXPECT_THROW(pool_templates({}), std::invalid_argument);
    try {
        pool_templates({&a, &lab});
        FAIL();
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("image 2 of 2 differs from the first"), std::string::npos) << e.what();
    }
    EXPECT_THROW(pool_templates({&a, &hsv_wheel}), std::invalid_argument);
    const CellCounts other = counts(image(10, objects()));
    try {
        holdout_templates(pool_templates({&a}), pool_templates({&other}));
        FAIL() << "a fold that is not a subset was accepted";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("not a subset"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace chromasweep
