#include <gtest/gtest.h>

#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "stages/photo.hpp"
#include "temp_dir.hpp"

namespace chromasweep {
namespace {

// A dataset folder with one 8x6 photo and the given mask.
std::filesystem::path write_photo(const std::filesystem::path& root, const cv::Mat& mask) {
    std::filesystem::create_directories(root / "images");
    std::filesystem::create_directories(root / "labels");
    cv::Mat bgr(6, 8, CV_8UC3, cv::Scalar(30, 20, 10));  // B, G, R
    cv::imwrite((root / "images" / "p.png").string(), bgr);
    if (!mask.empty()) cv::imwrite((root / "labels" / "p.png").string(), mask);
    return root / "images" / "p.png";
}

std::string error_of(const std::filesystem::path& image) {
    try {
        read_photo(image, label_path_for(image));
    } catch (const std::runtime_error& e) {
        return e.what();
    }
    return "";
}

TEST(Photo, ReadsTheImageAsRgbWithItsMask) {
    testing::TempDir dir("chromasweep_photo");
    cv::Mat mask = cv::Mat::zeros(6, 8, CV_8UC1);
    mask.at<std::uint8_t>(2, 3) = 12;
    const auto image = write_photo(dir.path(), mask);
    EXPECT_EQ(label_path_for(image), dir.path() / "labels" / "p.png");
    const LabelledImage img = read_photo(image, label_path_for(image));
    EXPECT_EQ(img.rgb.type(), CV_8UC3);
    EXPECT_EQ(img.rgb.at<cv::Vec3b>(0, 0), cv::Vec3b(10, 20, 30));  // R, G, B
    EXPECT_EQ(img.labels.at<std::uint8_t>(2, 3), 12);
    EXPECT_EQ(cv::countNonZero(img.labels), 1);
}

TEST(Photo, BadFilesAreErrorsNamingTheFile) {
    testing::TempDir dir("chromasweep_photo_bad");
    cv::Mat big = cv::Mat::zeros(7, 8, CV_8UC1);
    EXPECT_NE(error_of(write_photo(dir.path() / "size", big)).find("labels/p.png: the mask is 8x7, the image 8x6"), std::string::npos)
        << error_of(write_photo(dir.path() / "size", big));
    cv::Mat high = cv::Mat::zeros(6, 8, CV_8UC1);
    high.at<std::uint8_t>(5, 7) = 13;
    EXPECT_NE(error_of(write_photo(dir.path() / "high", high)).find("label 13 at (7, 5)"), std::string::npos);
    EXPECT_NE(error_of(write_photo(dir.path() / "missing", cv::Mat())).find("missing label mask for p.png"), std::string::npos);
    cv::Mat rgb_mask(6, 8, CV_8UC3, cv::Scalar(1, 1, 1));
    EXPECT_NE(error_of(write_photo(dir.path() / "channels", rgb_mask)).find("8-bit single channel"), std::string::npos);
    const auto image = write_photo(dir.path() / "garbage", cv::Mat::zeros(6, 8, CV_8UC1));
    std::ofstream(image, std::ios::trunc) << "not a png";
    EXPECT_NE(error_of(image).find("images/p.png: not a PNG, JPEG, TIFF, BMP, WebP or PNM image"), std::string::npos) << error_of(image);
    EXPECT_NE(error_of(dir.path() / "images" / "none.png").find("no such image file"), std::string::npos);
}

TEST(ChartPatches, ParseAndLabelTheRectangles) {
    const auto patches = parse_chart_patches("r 1 1 2 2; bg 4 0 3 1;");
    ASSERT_EQ(patches.size(), 2u);
    EXPECT_EQ(patches[0].label, 7);
    EXPECT_EQ(patches[1].label, 1);
    EXPECT_EQ(patches[1].w, 3);
    testing::TempDir dir("chromasweep_chart");
    const auto image = write_photo(dir.path(), cv::Mat::zeros(6, 8, CV_8UC1));
    const LabelledImage img = read_chart_patches(image, patches);
    EXPECT_EQ(cv::countNonZero(img.labels == 7), 4);
    EXPECT_EQ(cv::countNonZero(img.labels == 1), 3);
    EXPECT_EQ(cv::countNonZero(img.labels), 7);
    EXPECT_THROW(parse_chart_patches("red 1 1 2 2"), std::invalid_argument);
    EXPECT_THROW(parse_chart_patches("r 1 1 2"), std::invalid_argument);
    EXPECT_THROW(parse_chart_patches("r 1 1 0 2"), std::invalid_argument);
    EXPECT_THROW(parse_chart_patches(" ; "), std::invalid_argument);
    try {
        read_chart_patches(image, parse_chart_patches("g 7 5 2 2"));
        FAIL() << "accepted a patch outside the image";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("patch 1 (7 5 2 2) is outside the 8x6 image"), std::string::npos) << e.what();
    }
    EXPECT_THROW(read_chart_patches(image, parse_chart_patches("g 0 0 3 3; r 2 2 2 2")), std::runtime_error);  // overlap
}

TEST(ChartReference, EighteenPatchesAtTheirValuesAndGroups) {
    const LabelledImage img = colorchecker_image(4);
    EXPECT_EQ(img.rgb.cols, 24);
    EXPECT_EQ(img.rgb.rows, 12);
    EXPECT_EQ(cv::countNonZero(img.labels), 18 * 16);
    const auto& ref = colorchecker_reference();
    ASSERT_EQ(ref.size(), 18u);
    // The red patch (15th) is group r (7), at its published value.
    EXPECT_STREQ(ref[14].name, "red");
    EXPECT_EQ(img.labels.at<std::uint8_t>(2 * 4 + 1, 2 * 4 + 1), 7);
    EXPECT_EQ(img.rgb.at<cv::Vec3b>(2 * 4 + 1, 2 * 4 + 1), cv::Vec3b(175, 54, 60));
    EXPECT_THROW(colorchecker_image(0), std::invalid_argument);
}

TEST(ImageHeaders, GiveTheSizeOfPngJpegAndBmpWithoutDecoding) {
    const testing::TempDir dir("headers");
    const cv::Mat img(37, 53, CV_8UC3, cv::Scalar(1, 2, 3));
    for (const char* ext : {".png", ".jpg", ".bmp"}) {
        const std::string path = (dir.path() / (std::string("i") + ext)).string();
        ASSERT_TRUE(cv::imwrite(path, img)) << ext;
        const auto size = image_header_size(path);
        ASSERT_TRUE(size) << ext;
        EXPECT_EQ(size->width, 53) << ext;
        EXPECT_EQ(size->height, 37) << ext;
    }
    std::ofstream(dir.path() / "t.txt") << "no image";
    EXPECT_FALSE(image_header_size((dir.path() / "t.txt").string()));
    EXPECT_FALSE(image_header_size((dir.path() / "none.png").string()));
}

// A 20000 x 20000 photo (only its header: its pixels would take 1.2 GB and
// seconds to decode) and a mask of another size: refused from the headers,
// before a pixel is decoded (decoding the truncated photo would fail otherwise).
TEST(Photo, ASizeMismatchIsFoundFromTheHeadersBeforeDecoding) {
    const testing::TempDir dir("photo_headers");
    const auto image = write_photo(dir.path(), cv::Mat(6, 8, CV_8UC1, cv::Scalar(1)));
    const unsigned char header[] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13, 'I', 'H', 'D', 'R',
                                    0, 0, 0x4e, 0x20, 0, 0, 0x4e, 0x20, 8, 2, 0, 0, 0};
    std::ofstream(image, std::ios::binary).write(reinterpret_cast<const char*>(header), sizeof header);
    EXPECT_EQ(image_header_size(image.string())->width, 20000);
    EXPECT_NE(error_of(image).find("the mask is 8x6, the image 20000x20000"), std::string::npos) << error_of(image);
}

}  // namespace
}  // namespace chromasweep
