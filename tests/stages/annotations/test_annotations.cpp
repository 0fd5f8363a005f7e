#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "stages/annotations/annotations.hpp"
#include "temp_dir.hpp"

namespace chromasweep::annotations {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// ------------------------------------------------------------------ helpers

cv::Mat mask_of(std::vector<std::vector<int>> rows) {
    cv::Mat m(static_cast<int>(rows.size()), rows.empty() ? 0 : static_cast<int>(rows[0].size()), CV_8UC1);
    for (int y = 0; y < m.rows; ++y)
        for (int x = 0; x < m.cols; ++x) m.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(rows[y][x]);
    return m;
}

bool same(const cv::Mat& a, const cv::Mat& b) {
    return a.size() == b.size() && a.type() == b.type() && (a.empty() || cv::countNonZero(a != b) == 0);
}

std::string dump_mask(const cv::Mat& m) {
    std::string s;
    for (int y = 0; y < m.rows; ++y) {
        for (int x = 0; x < m.cols; ++x) s += std::to_string(m.at<std::uint8_t>(y, x)) + " ";
        s += "\n";
    }
    return s;
}

#define EXPECT_MASK_EQ(a, b) EXPECT_TRUE(same(a, b)) << "got\n" << dump_mask(a) << "expected\n" << dump_mask(b)

fs::path write_text(const fs::path& p, const std::string& text) {
    std::ofstream(p, std::ios::binary) << text;
    return p;
}
fs::path write_json(const fs::path& p, const json& j) { return write_text(p, j.dump(1)); }

// Runs f, which must throw std::runtime_error whose message starts with
// `file` and contains every one of `parts`.
void expect_error(const fs::path& file, const std::function<void()>& f, std::initializer_list<std::string> parts) {
    try {
        f();
    } catch (const std::runtime_error& e) {
        const std::string m = e.what();
        EXPECT_EQ(m.rfind(file.string(), 0), 0u) << "message does not start with the file: " << m;
        for (const std::string& p : parts) EXPECT_NE(m.find(p), std::string::npos) << "'" << p << "' not in: " << m;
        return;
    }
    ADD_FAILURE() << "no std::runtime_error for " << file;
}

// ------------------------------------------------------------------ RLE: pycocotools' rules by hand

// frPoly of the square with corners (1,1) (3,1) (3,3) (1,3) on a 4x4 image.
// Scaled by 5: (5,5) (15,5) (15,15) (5,15). The top edge is traced
// u = 5..15 at v = 5, the bottom one u = 15..5 at v = 15; the vertical edges
// keep u and add nothing. A change of u between 5c+2 and 5c+3 is column c:
// (7,8) -> column 1, (12,13) -> column 2, on both edges. Row of the top
// edge: (5 + .5) / 5 - .5 = 0.6, rounded up 1; bottom: (15 + .5) / 5 - .5 =
// 2.6 -> 3. Positions x * h + y: 5, 9 (top), 11, 7 (bottom), then h * w =
// 16. Sorted 5 7 9 11 16: runs 5 2 2 2 5, i.e. rows 1..2 of columns 1..2.
TEST(RlePolygon, SquareOnPixelCornersWorkedByHand) {
    const std::vector<double> xy{1, 1, 3, 1, 3, 3, 1, 3};
    const Rle r = rle_from_polygon(xy, 4, 4);
    EXPECT_EQ(r.counts, (std::vector<std::uint32_t>{5, 2, 2, 2, 5}));
    EXPECT_MASK_EQ(rle_decode(r), mask_of({{0, 0, 0, 0}, {0, 1, 1, 0}, {0, 1, 1, 0}, {0, 0, 0, 0}}));
    EXPECT_EQ(rle_area(r), 4u);
    // Edges at y = 0.6 and 2.6 (scaled v = 3 and 13): rows (3.5) / 5 - .5 =
    // 0.2 and 2.2, both rounded up: 1 and 3 again (to nearest would be 0, 2).
    // The pixels whose centres lie inside.
    const std::vector<double> low{1, 0.6, 3, 0.6, 3, 2.6, 1, 2.6};
    EXPECT_EQ(rle_from_polygon(low, 4, 4).counts, (std::vector<std::uint32_t>{5, 2, 2, 2, 5}));
}

// frPoly of the triangle (0,0) (4,0) (0,4) on a 5x5 image. Scaled: (0,0)
// (20,0) (0,20).
// Top edge, u = 0..20 at v = 0: columns 0..3 (u changes 2->3, 7->8, 12->13,
// 17->18), row (0 + .5) / 5 - .5 = -0.4, clamped to 0.
// Hypotenuse (20,0) -> (0,20): dx = dy = 20, traced along x from its end
// with the smaller x, (0,20), slope -1: the point at t is (t, 20 - t),
// emitted t = 20..0. u falls t+1 -> t; the column is the lower u, t, and the
// row the upper point's, v = 19 - t: t = 2 -> column 0, v = 17, 17.5 / 5 -
// .5 = 3 exactly -> row 3; t = 7 -> column 1, row 2; t = 12 -> column 2,
// row 1; t = 17 -> column 3, row 0.
// Left edge: u stays 0, nothing.
// Positions (h = 5): top 0 5 10 15, hypotenuse 3 7 11 15, end 25. Sorted
// 0 3 5 7 10 11 15 15 25: gaps 0 3 2 2 3 1 4 0 10. The zero gap (column 3
// row 0 twice) cancels: it is dropped and the 10 after it joins the 4
// before. Counts 0 3 2 2 3 1 14: column 0 rows 0..2, column 1 rows 0..1,
// column 2 row 0, column 3 nothing.
TEST(RlePolygon, TriangleWorkedByHandCancelsACoincidentBoundary) {
    const std::vector<double> xy{0, 0, 4, 0, 0, 4};
    const Rle r = rle_from_polygon(xy, 5, 5);
    EXPECT_EQ(r.counts, (std::vector<std::uint32_t>{0, 3, 2, 2, 3, 1, 14}));
    EXPECT_MASK_EQ(rle_decode(r),
                   mask_of({{1, 1, 1, 0, 0}, {1, 1, 0, 0, 0}, {1, 0, 0, 0, 0}, {0, 0, 0, 0, 0}, {0, 0, 0, 0, 0}}));
}

// The box writer's claim: the polygon of a box's pixel corners is exactly
// the box's pixels (columns x..x+w-1 each get boundary rows y and y+h), at
// the image's edges too.
TEST(RlePolygon, BoxCornersGiveExactlyTheBox) {
    std::mt19937 rng(7);
    for (int trial = 0; trial < 500; ++trial) {
        const int W = 1 + static_cast<int>(rng() % 40), H = 1 + static_cast<int>(rng() % 40);
        const int x = static_cast<int>(rng() % static_cast<unsigned>(W)), y = static_cast<int>(rng() % static_cast<unsigned>(H));
        const int w = 1 + static_cast<int>(rng() % static_cast<unsigned>(W - x)), h = 1 + static_cast<int>(rng() % static_cast<unsigned>(H - y));
        const std::vector<double> xy{double(x), double(y), double(x + w), double(y), double(x + w), double(y + h), double(x), double(y + h)};
        cv::Mat expected(H, W, CV_8UC1, cv::Scalar(0));
        expected(cv::Rect(x, y, w, h)).setTo(1);
        ASSERT_TRUE(same(rle_decode(rle_from_polygon(xy, H, W)), expected)) << W << "x" << H << " box " << x << "," << y << " " << w << "x" << h;
    }
}

TEST(RlePolygon, RejectsAnOddCoordinateCount) {
    const std::vector<double> xy{0, 0, 1, 1, 2};
    EXPECT_THROW(rle_from_polygon(xy, 4, 4), std::invalid_argument);
}

TEST(Rle, EncodeIsColumnMajorStartingWithZeros) {
    // Columns top to bottom: column 0 is 1 1, column 1 is 0 1: 1 1 0 1.
    const Rle r = rle_encode(mask_of({{1, 0}, {1, 1}}));
    EXPECT_EQ(r.h, 2);
    EXPECT_EQ(r.w, 2);
    EXPECT_EQ(r.counts, (std::vector<std::uint32_t>{0, 2, 1, 1}));
    EXPECT_EQ(rle_encode(mask_of({{0, 0}, {0, 0}})).counts, (std::vector<std::uint32_t>{4}));
}

// maskApi's string code, by hand. Counts 10 20 50 10 10 on 10x10: the third
// on are stored as differences to the count two before: 10 20 50 -10 -40.
// 10: one character, 10 + 48 = ':'.
// 20: low 5 bits 20 have bit 0x10 set, which would read as negative, so a
// second character follows: (20 | 0x20) + 48 = 'd', then 0 -> '0'.
// 50: low bits 18 (0x10 set), rest 1: (18 | 0x20) + 48 = 'b', then 1 -> '1'.
// -10: low bits 22, the rest -1 and bit 0x10 set: done, 22 + 48 = 'F'.
// -40: low bits 24, rest -2: (24 | 0x20) + 48 = 'h'; then low bits 30, rest
// -1, 0x10 set: 30 + 48 = 'N'.
TEST(RleString, KnownStringsWorkedByHand) {
    const Rle r{10, 10, {10, 20, 50, 10, 10}};
    EXPECT_EQ(rle_to_string(r), ":d0b1FhN");
    EXPECT_EQ(rle_from_string(":d0b1FhN", 10, 10), r);
    // The square above: 5 2 2 then 2-2 = 0, 5-2 = 3.
    EXPECT_EQ(rle_to_string(Rle{4, 4, {5, 2, 2, 2, 5}}), "52203");
    // The triangle: 0 3 2, 2-3 = -1 ('O', 31 + 48), 3-2 = 1, 1-2 = -1, 14-3 = 11 (';').
    EXPECT_EQ(rle_to_string(Rle{5, 5, {0, 3, 2, 2, 3, 1, 14}}), "032O1O;");
    EXPECT_EQ(rle_from_string("032O1O;", 5, 5).counts, (std::vector<std::uint32_t>{0, 3, 2, 2, 3, 1, 14}));
    // 100 zeros: 4 | 0x20 -> 'T', then 3 -> '3' (3 * 32 + 4 = 100).
    EXPECT_EQ(rle_to_string(Rle{10, 10, {100}}), "T3");
}

TEST(RleString, RoundTripsRandomMasks) {
    std::mt19937 rng(11);
    for (int trial = 0; trial < 300; ++trial) {
        const int h = 1 + static_cast<int>(rng() % 60), w = 1 + static_cast<int>(rng() % 60);
        cv::Mat m(h, w, CV_8UC1);
        const unsigned density = rng() % 5;  // all zero, sparse, half, dense, all one
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const unsigned r = rng() % 4;
                m.at<std::uint8_t>(y, x) = density == 0 ? 0 : density == 4 ? 1 : (r < density ? 1 : 0);
            }
        const Rle r = rle_encode(m);
        ASSERT_TRUE(same(rle_decode(r), m));
        const std::string s = rle_to_string(r);
        ASSERT_EQ(rle_from_string(s, h, w), r) << s;
        ASSERT_EQ(rle_area(r), static_cast<std::uint64_t>(cv::countNonZero(m)));
    }
    // Long runs: counts needing several characters, large differences both ways.
    const Rle big{1000, 1000, {123456, 1, 876543}};
    EXPECT_EQ(rle_from_string(rle_to_string(big), 1000, 1000), big);
}

TEST(RleString, RejectsMalformedStrings) {
    EXPECT_THROW(rle_from_string("T", 10, 10), std::invalid_argument);         // ends inside a count
    EXPECT_THROW(rle_from_string("T3 ", 10, 10), std::invalid_argument);       // ' ' is outside '0'..'o'
    EXPECT_THROW(rle_from_string("T2", 10, 10), std::invalid_argument);        // sums to 68
    EXPECT_THROW(rle_from_string("O", 1, 1), std::invalid_argument);           // -1
    EXPECT_THROW(rle_decode(Rle{2, 2, {1, 1}}), std::invalid_argument);        // sums to 2, not 4
}

TEST(Rle, UnionIsThePixelwiseOr) {
    std::mt19937 rng(5);
    for (int trial = 0; trial < 100; ++trial) {
        const int h = 1 + static_cast<int>(rng() % 30), w = 1 + static_cast<int>(rng() % 30);
        std::vector<Rle> parts;
        cv::Mat expected(h, w, CV_8UC1, cv::Scalar(0));
        for (unsigned k = 0, n = 1 + rng() % 4; k < n; ++k) {
            cv::Mat m(h, w, CV_8UC1);
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x) m.at<std::uint8_t>(y, x) = rng() % 3 == 0 ? 1 : 0;
            expected |= m;
            parts.push_back(rle_encode(m));
        }
        const Rle u = rle_union(parts);
        ASSERT_TRUE(same(rle_decode(u), expected));
        ASSERT_EQ(u, rle_encode(expected));  // canonical runs
        ASSERT_EQ(rle_area(u), static_cast<std::uint64_t>(cv::countNonZero(expected)));
    }
    EXPECT_THROW(rle_union({Rle{2, 2, {4}}, Rle{2, 3, {6}}}), std::invalid_argument);
    EXPECT_THROW(rle_union({}), std::invalid_argument);
}

// ------------------------------------------------------------------ COCO

json coco_base() {
    return {{"images", {{{"id", 1}, {"file_name", "train/a.jpg"}, {"width", 6}, {"height", 5}}}},
            {"categories", {{{"id", 1}, {"name", "forklift"}}, {{"id", 2}, {"name", "vest"}}}},
            {"annotations",
             {{{"id", 10}, {"image_id", 1}, {"category_id", 1}, {"iscrowd", 0}, {"segmentation", {{1, 1, 4, 1, 4, 3, 1, 3}}}}}}};
}

TEST(Coco, PolygonAndBothRleFormsOfOneMaskAgree) {
    testing::TempDir dir("annotations");
    const std::vector<double> xy{0.5, 0.2, 5.7, 1.3, 3.1, 4.8, 2.2, 2.9, 0.1, 4.4};  // concave, float
    const Rle rle = rle_from_polygon(xy, 5, 6);
    json j = coco_base();
    j["images"] = {{{"id", 1}, {"file_name", "p.jpg"}, {"width", 6}, {"height", 5}},
                   {{"id", 2}, {"file_name", "c.jpg"}, {"width", 6}, {"height", 5}},
                   {{"id", 3}, {"file_name", "u.jpg"}, {"width", 6}, {"height", 5}}};
    j["annotations"] = {{{"id", 1}, {"image_id", 1}, {"category_id", 2}, {"segmentation", {xy}}},
                        {{"id", 2}, {"image_id", 2}, {"category_id", 2}, {"iscrowd", 1},
                         {"segmentation", {{"size", {5, 6}}, {"counts", rle_to_string(rle)}}}},
                        {{"id", 3}, {"image_id", 3}, {"category_id", 2}, {"iscrowd", 1},
                         {"segmentation", {{"size", {5, 6}}, {"counts", rle.counts}}}}};
    const auto coco = read_coco(write_json(dir.path() / "coco.json", j));
    cv::Mat expected = rle_decode(rle) * 2;
    ASSERT_GT(cv::countNonZero(expected), 5);
    for (const CocoImage& im : coco->images) EXPECT_MASK_EQ(coco_mask(*coco, im, {6, 5}), expected);
}

TEST(Coco, LaterAnnotationsPaintOverEarlierAndCategoryValuesAreRanks) {
    testing::TempDir dir("annotations");
    json j = coco_base();
    j["categories"] = {{{"id", 7}, {"name", "vest"}}, {{"id", 3}, {"name", "forklift"}}, {{"id", 12}, {"name", "bin"}}};
    j["annotations"] = {{{"id", 5}, {"image_id", 1}, {"category_id", 12}, {"segmentation", {{0, 0, 4, 0, 4, 4, 0, 4}}}},
                        {{"id", 2}, {"image_id", 1}, {"category_id", 7}, {"segmentation", {{2, 2, 6, 2, 6, 5, 2, 5}}}}};
    const auto coco = read_coco(write_json(dir.path() / "coco.json", j));
    const ClassSet classes = coco_classes(*coco);
    ASSERT_EQ(classes.classes.size(), 3u);
    EXPECT_EQ(classes.classes[0].name, "forklift");  // id 3 -> 1
    EXPECT_EQ(classes.classes[1].name, "vest");      // id 7 -> 2
    EXPECT_EQ(classes.classes[2].name, "bin");       // id 12 -> 3
    EXPECT_FALSE(classes.classes[0].colour.has_value());
    // File order, not id order: annotation 5 (bin, 3) first, 2 (vest, 2) over it.
    const cv::Mat m = coco_mask(*coco, coco->images[0], {6, 5});
    EXPECT_MASK_EQ(m, mask_of({{3, 3, 3, 3, 0, 0}, {3, 3, 3, 3, 0, 0}, {3, 3, 2, 2, 2, 2}, {3, 3, 2, 2, 2, 2}, {0, 0, 2, 2, 2, 2}}));
    std::swap(j["annotations"][0], j["annotations"][1]);
    const auto swapped = read_coco(write_json(dir.path() / "swapped.json", j));
    EXPECT_EQ(coco_mask(*swapped, swapped->images[0], {6, 5}).at<std::uint8_t>(2, 2), 3);
}

TEST(Coco, PolygonsOfOneAnnotationUnite) {
    testing::TempDir dir("annotations");
    json j = coco_base();
    j["annotations"][0]["segmentation"] = {{0, 0, 2, 0, 2, 2, 0, 2}, {1, 1, 3, 1, 3, 3, 1, 3}, {5, 4, 6, 4, 6, 5, 5, 5}};
    const auto coco = read_coco(write_json(dir.path() / "coco.json", j));
    EXPECT_MASK_EQ(coco_mask(*coco, coco->images[0], {6, 5}),
                   mask_of({{1, 1, 0, 0, 0, 0}, {1, 1, 1, 0, 0, 0}, {0, 1, 1, 0, 0, 0}, {0, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 1}}));
}

TEST(Coco, FindsImageRecordsByTrailingPathComponents) {
    testing::TempDir dir("annotations");
    json j = coco_base();
    j["images"] = {{{"id", 1}, {"file_name", "a/img.jpg"}, {"width", 6}, {"height", 5}},
                   {{"id", 2}, {"file_name", "b/img.jpg"}, {"width", 6}, {"height", 5}},
                   {{"id", 3}, {"file_name", "c.jpg"}, {"width", 6}, {"height", 5}},
                   {{"id", 4}, {"file_name", "x\\y\\d.png"}, {"width", 6}, {"height", 5}}};
    const fs::path file = write_json(dir.path() / "coco.json", j);
    const auto coco = read_coco(file);
    auto id_of = [&](const fs::path& p) { const CocoImage* im = coco_find_image(*coco, p); return im ? im->id : std::string("none"); };
    EXPECT_EQ(id_of("/data/a/img.jpg"), "1");
    EXPECT_EQ(id_of("/data/b/img.jpg"), "2");
    EXPECT_EQ(id_of("/data/img.jpg"), "none");  // its folder is neither a nor b
    EXPECT_EQ(id_of("/photos/c.jpg"), "3");
    EXPECT_EQ(id_of("c.jpg"), "3");
    EXPECT_EQ(id_of("/q/x/y/d.png"), "4");
    EXPECT_EQ(id_of("/q/z/y/d.png"), "none");
    EXPECT_EQ(id_of("/q/missing.jpg"), "none");
    expect_error(file, [&] { coco_find_image(*coco, "img.jpg"); }, {"matches two image records", "a/img.jpg", "b/img.jpg"});
}

TEST(Coco, ImageTextDependsOnlyOnWhatDecidesTheMask) {
    testing::TempDir dir("annotations");
    const json a = coco_base();
    json b = coco_base();
    b["images"].push_back({{"id", 2}, {"file_name", "other.jpg"}, {"width", 9}, {"height", 9}});
    b["annotations"].push_back({{"id", 11}, {"image_id", 2}, {"category_id", 2}, {"segmentation", {{0, 0, 9, 0, 9, 9}}}});
    b["annotations"][0]["area"] = 6;  // not part of the mask
    b["annotations"][0]["iscrowd"] = 1;
    std::string spelled = b.dump(4);  // other whitespace; keys come out in another order below
    const auto text_of = [&](const std::string& name, const std::string& content) {
        const auto coco = read_coco(write_text(dir.path() / name, content));
        return coco_image_text(*coco, *coco_find_image(*coco, "a.jpg"));
    };
    const std::string base = text_of("a.json", a.dump());
    EXPECT_EQ(text_of("b.json", spelled), base);
    // Key order and number spelling (4 as 4.0).
    EXPECT_EQ(text_of("c.json",
                      R"({"annotations": [{"segmentation": [[1.0, 1, 4.0, 1, 4, 3, 1, 3]], "category_id": 1, "image_id": 1, "id": 10}],
                          "categories": [{"name": "vest", "id": 2}, {"name": "forklift", "id": 1}],
                          "images": [{"height": 5, "width": 6, "file_name": "train/a.jpg", "id": 1}]})"),
              base);
    json moved = a;
    moved["annotations"][0]["segmentation"][0][0] = 1.5;
    EXPECT_NE(text_of("d.json", moved.dump()), base);
    json renamed = a;
    renamed["categories"][1]["name"] = "helmet";
    EXPECT_NE(text_of("e.json", renamed.dump()), base);
    json reordered = a;
    reordered["annotations"].push_back({{"id", 3}, {"image_id", 1}, {"category_id", 2}, {"segmentation", {{0, 0, 2, 0, 2, 2}}}});
    const std::string one_order = text_of("f.json", reordered.dump());
    std::swap(reordered["annotations"][0], reordered["annotations"][1]);
    EXPECT_NE(text_of("g.json", reordered.dump()), one_order);  // paint order decides overlaps
}

// Every COCO error names the file, the annotation (or record) and the problem.
TEST(Coco, ErrorsNameTheFileTheAnnotationAndTheProblem) {
    testing::TempDir dir("annotations");
    int n = 0;
    const auto file_with = [&](const std::function<void(json&)>& change) {
        json j = coco_base();
        change(j);
        return write_json(dir.path() / ("bad" + std::to_string(++n) + ".json"), j);
    };
    const auto mask_error = [&](const std::function<void(json&)>& change, std::initializer_list<std::string> parts, cv::Size size = {6, 5}) {
        const fs::path f = file_with(change);
        expect_error(f, [&] {
            const auto coco = read_coco(f);
            coco_mask(*coco, coco->images.at(0), size);
        }, parts);
    };
    mask_error([](json& j) { j["annotations"] = json::array(); }, {"image 1 'train/a.jpg'", "has no annotations"});
    mask_error([](json&) {}, {"image 1", "6x5", "7x5"}, {7, 5});
    mask_error([](json& j) { j["annotations"][0]["segmentation"] = {{1, 1, 6.5, 1, 4, 3}}; }, {"annotation 10", "vertex 1", "outside"});
    mask_error([](json& j) { j["annotations"][0]["segmentation"] = {{1, 1, 4, 1, 4, -0.1}}; }, {"annotation 10", "vertex 2", "outside"});
    mask_error([](json& j) { j["annotations"][0]["segmentation"] = {{1, 1, 4, 1}}; }, {"annotation 10", "2 points", "at least 3"});
    mask_error([](json& j) { j["annotations"][0]["segmentation"] = {{1, 1, 4, 1, 4, 3, 1}}; }, {"annotation 10", "odd number"});
    mask_error([](json& j) { j["annotations"][0]["segmentation"] = json::array(); }, {"annotation 10", "no polygons"});
    mask_error([](json& j) { j["annotations"][0]["segmentation"] = {{"size", {5, 6}}, {"counts", {3, 4}}}; }, {"annotation 10", "sum to 7"});
    mask_error([](json& j) { j["annotations"][0]["segmentation"] = {{"size", {5, 6}}, {"counts", "T3"}}; }, {"annotation 10", "sum to 100"});
    mask_error([](json& j) { j["annotations"][0]["segmentation"] = {{"size", {5, 6}}, {"counts", "T"}}; }, {"annotation 10", "ends inside"});
    mask_error([](json& j) { j["annotations"][0]["segmentation"] = {{"size", {6, 5}}, {"counts", {30}}}; }, {"annotation 10", "RLE size", "[6, 5]"});

    const auto read_error = [&](const std::function<void(json&)>& change, std::initializer_list<std::string> parts) {
        const fs::path f = file_with(change);
        expect_error(f, [&] { read_coco(f); }, parts);
    };
    read_error([](json& j) { j["annotations"][0]["category_id"] = 9; }, {"annotation 10", "category_id 9", "not among the categories"});
    read_error([](json& j) { j["annotations"][0]["category_id"] = "vest"; }, {"annotation 10", "'category_id'", "not an integer"});
    read_error([](json& j) { j["annotations"][0].erase("segmentation"); }, {"annotation 10", "no 'segmentation'"});
    read_error([](json& j) { j["annotations"][0]["segmentation"] = "poly"; }, {"annotation 10", "neither a list of polygons nor an RLE"});
    read_error([](json& j) { j["annotations"][0]["segmentation"] = {{"counts", {30}}}; }, {"annotation 10", "no 'size'"});
    read_error([](json& j) { j["annotations"][0]["segmentation"] = {{1, "x", 4, 1, 4, 3}}; }, {"annotation 10", "polygon 0 coordinate 1"});
    read_error([](json& j) { j["annotations"][0]["image_id"] = 4; }, {"annotation 10", "image_id 4", "not among the images"});
    read_error([](json& j) { j["annotations"][0].erase("id"); }, {"annotations[0]", "no 'id'"});
    read_error([](json& j) { j["annotations"].push_back(j["annotations"][0]); }, {"annotation 10", "duplicate annotation id"});
    read_error([](json& j) { j["images"][0]["width"] = "6"; }, {"images[0] (id 1)", "'width'"});
    read_error([](json& j) { j["images"][0].erase("file_name"); }, {"images[0] (id 1)", "no 'file_name'"});
    read_error([](json& j) { j.erase("annotations"); }, {"no 'annotations'"});
    read_error([](json& j) { j["categories"][1]["id"] = 1; }, {"categories[1]", "category id 1", "also"});
    expect_error(write_text(dir.path() / "broken.json", "{\"images\": ["), [&] { read_coco(dir.path() / "broken.json"); }, {"not valid JSON"});
    expect_error(dir.path() / "absent.json", [&] { read_coco(dir.path() / "absent.json"); }, {"no such file"});

    const auto classes_error = [&](const std::function<void(json&)>& change, std::initializer_list<std::string> parts) {
        const fs::path f = file_with(change);
        expect_error(f, [&] { coco_classes(*read_coco(f)); }, parts);
    };
    classes_error([](json& j) { j["categories"][1]["name"] = "forklift"; }, {"category id 2", "both named 'forklift'"});
    classes_error([](json& j) { j["categories"][1]["name"] = ""; }, {"category id 2", "empty name"});
    classes_error([](json& j) {
        for (int i = 3; i <= 255; ++i) j["categories"].push_back({{"id", i}, {"name", "c" + std::to_string(i)}});
    }, {"255 categories", "254"});
}

// ------------------------------------------------------------------ Pascal VOC

// A PNG written byte by byte here (stored deflate blocks, no library), so the
// reader is checked against an encoder that shares no code with it.
struct PngSpec {
    int width = 0, height = 0, bit_depth = 8, colour_type = 3;
    std::vector<std::array<std::uint8_t, 3>> palette;
    std::vector<std::vector<std::uint8_t>> rows;  // raw scanlines (packed as the depth says), without the filter byte
};

std::uint32_t crc32(const std::string& bytes) {
    std::uint32_t c = 0xffffffffu;
    for (unsigned char b : bytes) {
        c ^= b;
        for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return c ^ 0xffffffffu;
}

void put32(std::string& s, std::uint32_t v) {
    for (int shift = 24; shift >= 0; shift -= 8) s.push_back(static_cast<char>((v >> shift) & 0xff));
}

std::string chunk(const std::string& type, const std::string& data) {
    std::string out;
    put32(out, static_cast<std::uint32_t>(data.size()));
    const std::string body = type + data;
    out += body;
    put32(out, crc32(body));
    return out;
}

std::string png_bytes(const PngSpec& spec) {
    std::string ihdr;
    put32(ihdr, static_cast<std::uint32_t>(spec.width));
    put32(ihdr, static_cast<std::uint32_t>(spec.height));
    ihdr += {static_cast<char>(spec.bit_depth), static_cast<char>(spec.colour_type), 0, 0, 0};
    std::string raw;
    for (const auto& row : spec.rows) {
        raw.push_back(0);  // filter: none
        raw.append(row.begin(), row.end());
    }
    std::string z = {0x78, 0x01};
    for (std::size_t at = 0; at < raw.size() || at == 0;) {
        const std::size_t n = std::min<std::size_t>(65535, raw.size() - at);
        const bool last = at + n == raw.size();
        z.push_back(last ? 1 : 0);
        z.push_back(static_cast<char>(n & 0xff));
        z.push_back(static_cast<char>(n >> 8));
        z.push_back(static_cast<char>(~n & 0xff));
        z.push_back(static_cast<char>((~n >> 8) & 0xff));
        z.append(raw, at, n);
        at += n;
        if (last) break;
    }
    std::uint32_t a = 1, b = 0;
    for (unsigned char c : raw) {
        a = (a + c) % 65521;
        b = (b + a) % 65521;
    }
    put32(z, (b << 16) | a);
    std::string out = "\x89PNG\r\n\x1a\n";
    out += chunk("IHDR", ihdr);
    if (!spec.palette.empty()) {
        std::string plte;
        for (const auto& c : spec.palette) plte += {static_cast<char>(c[0]), static_cast<char>(c[1]), static_cast<char>(c[2])};
        out += chunk("PLTE", plte);
    }
    out += chunk("IDAT", z);
    out += chunk("IEND", "");
    return out;
}

TEST(Voc, PaletteIndicesAreTheLabelsNotTheColours) {
    testing::TempDir dir("annotations");
    PngSpec spec{4, 2, 8, 3, {}, {}};
    for (int i = 0; i < 256; ++i) spec.palette.push_back({static_cast<std::uint8_t>(255 - i), static_cast<std::uint8_t>(i * 7), 3});
    spec.rows = {{0, 1, 2, 255}, {17, 17, 254, 0}};
    const fs::path f = write_text(dir.path() / "m.png", png_bytes(spec));
    EXPECT_MASK_EQ(read_voc_mask(f, {4, 2}), mask_of({{0, 1, 2, 255}, {17, 17, 254, 0}}));
    // OpenCV expands the palette: what a colour reader would wrongly take.
    const cv::Mat bgr = cv::imread(f.string(), cv::IMREAD_COLOR);
    ASSERT_EQ(bgr.type(), CV_8UC3);
    EXPECT_EQ(bgr.at<cv::Vec3b>(0, 1), cv::Vec3b(3, 7, 254));
}

TEST(Voc, LowDepthPalettesAndGreyscaleAreUnpacked) {
    testing::TempDir dir("annotations");
    PngSpec two{5, 1, 2, 3, {{0, 0, 0}, {9, 9, 9}, {8, 8, 8}, {7, 7, 7}}, {{0b00011011, 0b01000000}}};  // 0 1 2 3 1
    EXPECT_MASK_EQ(read_voc_mask(write_text(dir.path() / "two.png", png_bytes(two)), {5, 1}), mask_of({{0, 1, 2, 3, 1}}));
    PngSpec grey{3, 2, 8, 0, {}, {{0, 3, 255}, {254, 1, 0}}};
    EXPECT_MASK_EQ(read_voc_mask(write_text(dir.path() / "grey.png", png_bytes(grey)), {3, 2}), mask_of({{0, 3, 255}, {254, 1, 0}}));
    PngSpec grey4{3, 1, 4, 0, {}, {{0x1f, 0x20}}};  // 1 15 2: values, not rescaled to 0..255
    EXPECT_MASK_EQ(read_voc_mask(write_text(dir.path() / "grey4.png", png_bytes(grey4)), {3, 1}), mask_of({{1, 15, 2}}));
}

TEST(Voc, WrittenMasksReadBackWithClassColoursAndTheVocMap) {
    testing::TempDir dir("annotations");
    EXPECT_EQ(voc_colour(0), (std::array<std::uint8_t, 3>{0, 0, 0}));
    EXPECT_EQ(voc_colour(1), (std::array<std::uint8_t, 3>{128, 0, 0}));
    EXPECT_EQ(voc_colour(2), (std::array<std::uint8_t, 3>{0, 128, 0}));
    EXPECT_EQ(voc_colour(15), (std::array<std::uint8_t, 3>{192, 128, 128}));  // VOC's person
    EXPECT_EQ(voc_colour(255), (std::array<std::uint8_t, 3>{224, 224, 192}));
    ClassSet classes;
    classes.classes = {{1, "forklift", std::array<std::uint8_t, 3>{255, 204, 0}}, {2, "vest", std::nullopt}};
    const cv::Mat labels = mask_of({{0, 1, 2}, {255, 1, 7}});
    const fs::path f = dir.path() / "w.png";
    write_voc_mask(f, labels, classes);
    EXPECT_MASK_EQ(read_voc_mask(f, {3, 2}), labels);
    const cv::Mat bgr = cv::imread(f.string(), cv::IMREAD_COLOR);
    EXPECT_EQ(bgr.at<cv::Vec3b>(0, 1), cv::Vec3b(0, 204, 255));      // the class's colour
    EXPECT_EQ(bgr.at<cv::Vec3b>(0, 2), cv::Vec3b(0, 128, 0));        // no colour: VOC's
    EXPECT_EQ(bgr.at<cv::Vec3b>(1, 0), cv::Vec3b(192, 224, 224));    // ignore
    EXPECT_EQ(bgr.at<cv::Vec3b>(1, 2), cv::Vec3b(128, 128, 128));    // 7: VOC's (128, 128, 128)
}

TEST(Voc, RejectsWhatIsNotAnIndexMask) {
    testing::TempDir dir("annotations");
    const auto png = [&](const std::string& name, const PngSpec& spec) { return write_text(dir.path() / name, png_bytes(spec)); };
    const PngSpec ok{2, 1, 8, 3, {{0, 0, 0}, {1, 1, 1}}, {{0, 1}}};
    expect_error(dir.path() / "x.png", [&] { read_voc_mask(write_text(dir.path() / "x.png", "GIF89a..."), {2, 1}); }, {"not a PNG"});
    const fs::path rgb = png("rgb.png", PngSpec{1, 1, 8, 2, {}, {{1, 2, 3}}});
    expect_error(rgb, [&] { read_voc_mask(rgb, {1, 1}); }, {"RGB"});
    const fs::path rgba = png("rgba.png", PngSpec{1, 1, 8, 6, {}, {{1, 2, 3, 4}}});
    expect_error(rgba, [&] { read_voc_mask(rgba, {1, 1}); }, {"RGBA"});
    const fs::path deep = png("deep.png", PngSpec{1, 1, 16, 0, {}, {{0, 1}}});
    expect_error(deep, [&] { read_voc_mask(deep, {1, 1}); }, {"16"});
    const fs::path sized = png("sized.png", ok);
    expect_error(sized, [&] { read_voc_mask(sized, {3, 1}); }, {"2x1", "3x1"});
    const std::string bytes = png_bytes(ok);
    const fs::path cut = write_text(dir.path() / "cut.png", bytes.substr(0, bytes.size() - 20));
    expect_error(cut, [&] { read_voc_mask(cut, {2, 1}); }, {"cannot read", "truncated"});
    std::string corrupt = bytes;
    corrupt[corrupt.size() - 20] ^= 0x55;  // inside IDAT's data: its CRC no longer matches
    const fs::path bad = write_text(dir.path() / "crc.png", corrupt);
    expect_error(bad, [&] { read_voc_mask(bad, {2, 1}); }, {"cannot read"});
    expect_error(dir.path() / "none.png", [&] { read_voc_mask(dir.path() / "none.png", {2, 1}); }, {"cannot open"});
}

// ------------------------------------------------------------------ LabelMe (Pillow's rules by hand)

cv::Mat pillow(ShapeType t, std::vector<cv::Point2d> pts, cv::Size size) { return pillow_shape_mask(t, pts, size); }

// ImageDraw.polygon of (0,0) (4,0) (0,4): the top edge is horizontal, drawn
// as it is (row 0, x 0..4); the hypotenuse has dx = -1, crossing x = 4 - y;
// the left edge x = 0. Rows 0..4 fill from 0 to the hypotenuse inclusive:
// Pillow's fill includes the boundary; row 4 is the lone vertex (0,4).
TEST(PillowShapes, TriangleWorkedByHand) {
    EXPECT_MASK_EQ(pillow(ShapeType::polygon, {{0, 0}, {4, 0}, {0, 4}}, {6, 6}),
                   mask_of({{1, 1, 1, 1, 1, 0}, {1, 1, 1, 1, 0, 0}, {1, 1, 1, 0, 0, 0}, {1, 1, 0, 0, 0, 0}, {1, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 0}}));
}

// Pillow's bindings truncate vertices: 0.9 .. 3.9 is the square 0..3 x 0..2
// (rounding would give 1..4 x 1..3).
TEST(PillowShapes, VerticesAreTruncatedNotRounded) {
    EXPECT_MASK_EQ(pillow(ShapeType::polygon, {{0.9, 0.9}, {3.9, 0.9}, {3.9, 2.9}, {0.9, 2.9}}, {6, 4}),
                   mask_of({{1, 1, 1, 1, 0, 0}, {1, 1, 1, 1, 0, 0}, {1, 1, 1, 1, 0, 0}, {0, 0, 0, 0, 0, 0}}));
}

// (0,0) (3,1) (3,1): two coincident edges of slope dx = 3, both starting at
// row 0 at x = 0 and ending at row 1 at x = 3. Row 0: the second edge's
// crossing 0 is whole and joins the first's, so "connect discontiguous
// corners" replaces crossing 0 (the first edge's index) with the smaller
// next-row crossing, 3: the row fills 0..3. Row 1 (the last): the same with
// the previous row, max(0, 0) + 1 = 1: fills 1..3.
TEST(PillowShapes, DiscontiguousCornersConnectAsPillowDoes) {
    EXPECT_MASK_EQ(pillow(ShapeType::polygon, {{0, 0}, {3, 1}, {3, 1}}, {4, 3}), mask_of({{1, 1, 1, 1}, {0, 1, 1, 1}, {0, 0, 0, 0}}));
}

// Circle centre (2,2) through (4,2): d = 2, the ellipse box [0, 0, 4, 4],
// a = b = 4. The quarter walk in doubled coordinates, minimising
// |16 y^2 + 16 x^2 - 256|: (4,0) -> (4,2) (deviation 64 against 128 and 192)
// -> (2,4) (64 against 256 and 128) -> (0,4) (0). Rows: y = 0 spans x -4..4
// (pixels 0..4 of row 2), y = 2 the same (rows 1 and 3), y = 4 spans -2..2
// (pixels 1..3 of rows 0 and 4).
TEST(PillowShapes, CircleWorkedByHand) {
    EXPECT_MASK_EQ(pillow(ShapeType::circle, {{2, 2}, {4, 2}}, {6, 5}),
                   mask_of({{0, 1, 1, 1, 0, 0}, {1, 1, 1, 1, 1, 0}, {1, 1, 1, 1, 1, 0}, {1, 1, 1, 1, 1, 0}, {0, 1, 1, 1, 0, 0}}));
}

// Corners truncated and taken in either order; both rows and columns included.
TEST(PillowShapes, RectangleCornersInEitherOrder) {
    const cv::Mat expected = mask_of({{0, 0, 0, 0, 0}, {0, 0, 0, 0, 0}, {0, 1, 1, 1, 0}, {0, 1, 1, 1, 0}, {0, 1, 1, 1, 0}});
    EXPECT_MASK_EQ(pillow(ShapeType::rectangle, {{3.7, 2.2}, {1.1, 4.9}}, {5, 5}), expected);
    EXPECT_MASK_EQ(pillow(ShapeType::rectangle, {{1, 2}, {3, 4}}, {5, 5}), expected);
}

json labelme_base() {
    return {{"version", "5.2.1"},
            {"shapes",
             {{{"label", "vest"}, {"points", {{0, 0}, {3, 0}, {3, 2}, {0, 2}}}, {"shape_type", "polygon"}},
              {{"label", "forklift"}, {"points", {{2, 1}, {4, 3}}}, {"shape_type", "rectangle"}},
              {{"label", "vest"}, {"points", {{4.5, 0.5}, {5, 0.5}}}, {"shape_type", "circle"}}}},
            {"imagePath", "a.jpg"},
            {"imageData", nullptr},
            {"imageWidth", 6},
            {"imageHeight", 4}};
}

ClassSet two_classes() {
    ClassSet c;
    c.classes = {{1, "forklift", std::nullopt}, {2, "vest", std::nullopt}};
    return c;
}

TEST(Labelme, ShapesPaintInOrderLaterOverEarlier) {
    testing::TempDir dir("annotations");
    const fs::path f = write_json(dir.path() / "a.json", labelme_base());
    // Circle (4.5, 0.5) through (5, 0.5): d = 0.5, box (4.0, 0.0, 5.0, 1.0) -> [4, 0, 5, 1], a = b = 1.
    EXPECT_MASK_EQ(labelme_mask(f, two_classes(), {6, 4}), mask_of({{2, 2, 2, 2, 2, 2}, {2, 2, 1, 1, 2, 2}, {2, 2, 1, 1, 1, 0}, {0, 0, 1, 1, 1, 0}}));
    EXPECT_EQ(labelme_labels(f), (std::vector<std::string>{"vest", "forklift"}));
    json j = labelme_base();
    j["shapes"][1]["shape_type"] = nullptr;  // labelme's default: a polygon (of 2 points: an error)
    j["shapes"].erase(1);
    j["shapes"][0].erase("shape_type");
    const fs::path g = write_json(dir.path() / "b.json", j);
    EXPECT_EQ(labelme_mask(g, two_classes(), {6, 4}).at<std::uint8_t>(2, 3), 2);
}

TEST(Labelme, ErrorsNameTheFileTheShapeAndTheProblem) {
    testing::TempDir dir("annotations");
    int n = 0;
    const auto check = [&](const std::function<void(json&)>& change, std::initializer_list<std::string> parts, cv::Size size = {6, 4}) {
        json j = labelme_base();
        change(j);
        const fs::path f = write_json(dir.path() / ("bad" + std::to_string(++n) + ".json"), j);
        expect_error(f, [&] { labelme_mask(f, two_classes(), size); }, parts);
    };
    check([](json& j) { j["shapes"][1]["label"] = "cat"; }, {"shape 1 'cat'", "not a class", "forklift, vest"});
    check([](json& j) { j["shapes"][2]["shape_type"] = "line"; }, {"shape 2 'vest'", "'line'", "no area"});
    check([](json& j) { j["shapes"][2]["shape_type"] = "linestrip"; }, {"shape 2", "'linestrip'", "no area"});
    check([](json& j) { j["shapes"][2] = {{"label", "vest"}, {"points", {{1, 1}}}, {"shape_type", "point"}}; }, {"shape 2", "'point'", "no area"});
    check([](json& j) { j["shapes"][2]["shape_type"] = "mask"; }, {"shape 2", "'mask'", "not supported"});
    check([](json&) {}, {"6x4", "7x4"}, {7, 4});
    check([](json& j) { j.erase("imageHeight"); }, {"imageHeight"});
    check([](json& j) { j["shapes"][0]["points"][2] = {6.01, 2}; }, {"shape 0 'vest'", "point 2", "outside"});
    check([](json& j) { j["shapes"][1]["points"][0] = {2, -1}; }, {"shape 1 'forklift'", "point 0", "outside"});
    check([](json& j) { j["shapes"][0]["points"] = {{0, 0}, {3, 0}}; }, {"shape 0", "more than 2 points"});
    check([](json& j) { j["shapes"][1]["points"].push_back({1, 1}); }, {"shape 1", "exactly 2 points"});
    check([](json& j) { j["shapes"][1]["points"][1] = {1, "y"}; }, {"shape 1", "point 1", "not [x, y]"});
    check([](json& j) { j.erase("shapes"); }, {"no 'shapes'"});
    expect_error(dir.path() / "none.json", [&] { labelme_mask(dir.path() / "none.json", two_classes(), {6, 4}); }, {"no such file"});
}

// ------------------------------------------------------------------ class files

TEST(ClassesFile, ReadsAndWritesTheSameSet) {
    testing::TempDir dir("annotations");
    const fs::path f = write_text(dir.path() / "classes.json", R"({"classes": [
        {"value": 1, "name": "forklift", "colour": "#FFcc00"},
        {"value": 4, "name": "vest \"hi-vis\""},
        {"value": 200, "name": "bin", "colour": [0, 128, 255]}]})");
    const ClassSet set = read_classes_file(f);
    ASSERT_EQ(set.classes.size(), 3u);
    EXPECT_EQ(set.classes[0], (ClassInfo{1, "forklift", std::array<std::uint8_t, 3>{255, 204, 0}}));
    EXPECT_EQ(set.classes[1], (ClassInfo{4, "vest \"hi-vis\"", std::nullopt}));
    EXPECT_EQ(set.classes[2], (ClassInfo{200, "bin", std::array<std::uint8_t, 3>{0, 128, 255}}));
    const std::string text = classes_file_text(set);
    EXPECT_EQ(text,
              "{\n  \"classes\": [\n"
              "    {\"value\": 1, \"name\": \"forklift\", \"colour\": \"#ffcc00\"},\n"
              "    {\"value\": 4, \"name\": \"vest \\\"hi-vis\\\"\"},\n"
              "    {\"value\": 200, \"name\": \"bin\", \"colour\": \"#0080ff\"}\n"
              "  ]\n}\n");
    EXPECT_EQ(read_classes_file(write_text(dir.path() / "again.json", text)), set);
}

TEST(ClassesFile, ErrorsNameTheFileAndTheJsonPointer) {
    testing::TempDir dir("annotations");
    int n = 0;
    const auto check = [&](const std::string& text, std::initializer_list<std::string> parts) {
        const fs::path f = write_text(dir.path() / ("c" + std::to_string(++n) + ".json"), text);
        expect_error(f, [&] { read_classes_file(f); }, parts);
    };
    check(R"({"classes": [{"value": 0, "name": "a"}]})", {"/classes/0/value", "1..254"});
    check(R"({"classes": [{"value": 1, "name": "a"}, {"value": 3, "name": "b"}, {"value": 2, "name": "c"}]})", {"/classes/2/value", "ascending"});
    check(R"({"classes": [{"value": 1, "name": "a"}, {"value": 2, "name": "b"}, {"value": 3, "name": "a"}]})", {"/classes/2/name"});
    check(R"({"classes": [{"value": 1, "name": ""}]})", {"/classes/0/name", "needs a name"});
    check(R"({"classes": [{"value": 1.5, "name": "a"}]})", {"/classes/0/value", "integer"});
    check(R"({"classes": [{"value": 1, "name": "a", "colour": "#12345"}]})", {"/classes/0/colour"});
    check(R"({"classes": [{"value": 1, "name": "a", "colour": [1, 2, 256]}]})", {"/classes/0/colour"});
    check(R"({"classes": [{"value": 1, "name": "a", "color": "#123456"}]})", {"/classes/0/color", "unknown key"});
    check(R"({"classes": [{"value": 1, "name": 7}]})", {"/classes/0/name", "string"});
    check(R"({"classes": [{"name": "a"}]})", {"/classes/0/value", "missing"});
    check(R"({"classes": []})", {"/classes", "no classes"});
    check(R"({"class": []})", {"/class", "unknown key"});
    check(R"({"classes": {}})", {"/classes", "list"});
}

// ------------------------------------------------------------------ writers: every format, the same mask

std::vector<BoxObject> random_boxes(std::mt19937& rng, cv::Size size, const ClassSet& classes) {
    std::vector<BoxObject> out;
    for (unsigned k = 0, n = rng() % 7; k < n; ++k) {
        const int x = static_cast<int>(rng() % static_cast<unsigned>(size.width)), y = static_cast<int>(rng() % static_cast<unsigned>(size.height));
        const int w = 1 + static_cast<int>(rng() % static_cast<unsigned>(size.width - x));
        const int h = 1 + static_cast<int>(rng() % static_cast<unsigned>(size.height - y));
        out.push_back({classes.classes[rng() % classes.classes.size()].value, cv::Rect(x, y, w, h)});
    }
    return out;
}

TEST(Writers, EveryFormatReadsBackAsPaintBoxes) {
    testing::TempDir dir("annotations");
    ClassSet classes;
    classes.classes = {{1, "forklift", std::array<std::uint8_t, 3>{255, 204, 0}}, {2, "vest", std::nullopt}, {3, "bin", std::nullopt}};
    std::mt19937 rng(2024);
    std::vector<std::pair<std::string, cv::Size>> images;
    std::vector<std::vector<BoxObject>> objects;
    for (int i = 0; i < 60; ++i) {
        const cv::Size size(1 + static_cast<int>(rng() % 50), 1 + static_cast<int>(rng() % 40));
        images.emplace_back("set/img" + std::to_string(i) + ".png", size);
        std::vector<BoxObject> boxes = random_boxes(rng, size, classes);
        if (boxes.empty()) boxes.push_back({2, cv::Rect(0, 0, size.width, size.height)});  // COCO needs an annotation per image
        objects.push_back(std::move(boxes));
    }
    const json coco_doc = coco_json(images, objects, classes);
    // All three encodings are there.
    int polygons = 0, strings = 0, lists = 0;
    for (const json& a : coco_doc["annotations"]) {
        const json& s = a["segmentation"];
        (s.is_array() ? polygons : s["counts"].is_string() ? strings : lists)++;
    }
    EXPECT_GT(polygons, 20);
    EXPECT_GT(strings, 20);
    EXPECT_GT(lists, 20);
    const auto coco = read_coco(write_json(dir.path() / "coco.json", coco_doc));
    EXPECT_EQ(coco_classes(*coco), (ClassSet{{{1, "forklift", std::nullopt}, {2, "vest", std::nullopt}, {3, "bin", std::nullopt}}}));
    for (std::size_t i = 0; i < images.size(); ++i) {
        const cv::Size size = images[i].second;
        const cv::Mat expected = paint_boxes(size, objects[i]);
        const CocoImage* record = coco_find_image(*coco, dir.path() / images[i].first);
        ASSERT_NE(record, nullptr);
        ASSERT_TRUE(same(coco_mask(*coco, *record, size), expected)) << "COCO, image " << i;
        const fs::path lm = write_json(dir.path() / ("img" + std::to_string(i) + ".json"), labelme_json(images[i].first, size, objects[i], classes));
        ASSERT_TRUE(same(labelme_mask(lm, classes, size), expected)) << "LabelMe, image " << i;
        const fs::path voc = dir.path() / ("img" + std::to_string(i) + ".png");
        write_voc_mask(voc, expected, classes);
        ASSERT_TRUE(same(read_voc_mask(voc, size), expected)) << "VOC, image " << i;
    }
}

TEST(Writers, PaintBoxesPaintsInOrderAndRejectsBoxesOutside) {
    const cv::Mat m = paint_boxes({4, 3}, {{1, cv::Rect(0, 0, 3, 2)}, {2, cv::Rect(2, 1, 2, 2)}});
    EXPECT_MASK_EQ(m, mask_of({{1, 1, 1, 0}, {1, 1, 2, 2}, {0, 0, 2, 2}}));
    EXPECT_THROW(paint_boxes({4, 3}, {{1, cv::Rect(3, 0, 2, 1)}}), std::invalid_argument);
    EXPECT_THROW(paint_boxes({4, 3}, {{1, cv::Rect(0, 0, 0, 1)}}), std::invalid_argument);
    ClassSet gap;
    gap.classes = {{1, "a", std::nullopt}, {3, "b", std::nullopt}};
    EXPECT_THROW(coco_json({{"a.png", {4, 3}}}, {{}}, gap), std::invalid_argument);
    EXPECT_THROW(labelme_json("a.png", {4, 3}, {{2, cv::Rect(0, 0, 1, 1)}}, gap), std::invalid_argument);
}

}  // namespace
}  // namespace chromasweep::annotations
