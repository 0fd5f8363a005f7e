#include <gtest/gtest.h>

#include <cmath>

#include "stages/clipping.hpp"

namespace chromasweep {
namespace {

// Four pixels: two of an object, one background, one of another object.
LabelledImage four_pixels() {
    LabelledImage img;
    img.rgb = cv::Mat(2, 2, CV_8UC3);
    img.rgb.at<cv::Vec3b>(0, 0) = {255, 10, 10};  // object 1, clipped in R
    img.rgb.at<cv::Vec3b>(0, 1) = {200, 200, 200};  // object 1
    img.rgb.at<cv::Vec3b>(1, 0) = {255, 255, 255};  // background: never counted
    img.rgb.at<cv::Vec3b>(1, 1) = {0, 0, 250};      // object 2
    img.labels = (cv::Mat_<std::uint8_t>(2, 2) << 1, 1, 0, 2);
    return img;
}

TEST(Clipping, CountsObjectPixelsWithAChannelAtTheLevel) {
    const Clipping top = clipping(four_pixels(), {255});
    EXPECT_EQ(top.objects, 3u);
    EXPECT_EQ(top.clipped, 1u);
    EXPECT_DOUBLE_EQ(top.share(), 1.0 / 3.0);
    EXPECT_EQ(clipping(four_pixels(), {251}).clipped, 1u);
    EXPECT_EQ(clipping(four_pixels(), {250}).clipped, 2u);
    EXPECT_EQ(clipping(four_pixels(), {201}).clipped, 2u);
    EXPECT_EQ(clipping(four_pixels(), {200}).clipped, 3u);
    EXPECT_EQ(clipping(four_pixels(), {1}).clipped, 3u);
}

TEST(Clipping, NoObjectsNoShare) {
    LabelledImage img = four_pixels();
    img.labels.setTo(0);
    const Clipping c = clipping(img, {});
    EXPECT_EQ(c.objects, 0u);
    EXPECT_TRUE(std::isnan(c.share()));
}

TEST(Clipping, RejectsImagesOfTheWrongKind) {
    LabelledImage img = four_pixels();
    img.labels = cv::Mat(3, 2, CV_8UC1, cv::Scalar(1));
    EXPECT_THROW(clipping(img, {}), std::invalid_argument);
    img = four_pixels();
    img.rgb.convertTo(img.rgb, CV_16UC3);
    EXPECT_THROW(clipping(img, {}), std::invalid_argument);
}

TEST(Clipping, RoundTripsAndRejectsBadBytes) {
    const Clipping c{7, 3};
    const auto bytes = encode_clipping(c);
    const Clipping back = decode_clipping(bytes);
    EXPECT_EQ(back.objects, 7u);
    EXPECT_EQ(back.clipped, 3u);
    auto shorter = bytes;
    shorter.pop_back();
    EXPECT_THROW(decode_clipping(shorter), std::runtime_error);
    auto longer = bytes;
    longer.push_back(0);
    EXPECT_THROW(decode_clipping(longer), std::runtime_error);
    EXPECT_THROW(decode_clipping(encode_clipping({3, 7})), std::runtime_error) << "more clipped than there are";
}

}  // namespace
}  // namespace chromasweep
