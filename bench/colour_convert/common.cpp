#include "common.hpp"

#include <random>

namespace chromasweep::bench {

const cv::Mat& test_image() {
    static const cv::Mat img = [] {
        cv::Mat m(kHeight, kWidth, CV_8UC3);
        std::mt19937 rng(42);
        std::normal_distribution<float> noise(0.0f, 6.0f);
        // Twelve saturated hues on a shaded grey ground, like the study's scenes.
        const cv::Vec3f hues[12] = {{254, 39, 18}, {253, 83, 8},  {251, 153, 2}, {250, 188, 2},
                                    {254, 254, 51}, {208, 234, 43}, {102, 176, 50}, {3, 145, 206},
                                    {2, 71, 254},  {61, 1, 164},  {134, 1, 175}, {167, 25, 75}};
        for (int y = 0; y < kHeight; ++y)
            for (int x = 0; x < kWidth; ++x) {
                const float shade = 0.25f + 0.75f * static_cast<float>(y) / kHeight;
                const int obj = ((x / 107) + (y / 256) * 3) % 16;
                cv::Vec3f c = obj < 12 ? hues[obj] * shade : cv::Vec3f(140, 140, 135) * shade;
                cv::Vec3b& p = m.at<cv::Vec3b>(y, x);
                for (int k = 0; k < 3; ++k) p[k] = cv::saturate_cast<uchar>(c[k] + noise(rng));
            }
        return m;
    }();
    return img;
}

}  // namespace chromasweep::bench
