#include "stages/image.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstring>
#include <stdexcept>

namespace chromasweep {
namespace {

void put_u64(std::vector<std::uint8_t>& out, std::uint64_t v) {
    for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

std::uint64_t get_u64(std::span<const std::uint8_t> b, std::size_t at) {
    if (at + 8 > b.size()) throw std::runtime_error("labelled image: truncated data");
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= std::uint64_t{b[at + i]} << (8 * i);
    return v;
}

}  // namespace

std::vector<std::uint8_t> encode_labelled_image(const LabelledImage& img) {
    if (img.rgb.type() != CV_8UC3 || img.labels.type() != CV_8UC1 || img.rgb.size() != img.labels.size())
        throw std::invalid_argument("labelled image: expected CV_8UC3 pixels and CV_8UC1 labels of one size");
    cv::Mat bgr;
    cv::cvtColor(img.rgb, bgr, cv::COLOR_RGB2BGR);
    const std::vector<int> fast = {cv::IMWRITE_PNG_COMPRESSION, 1};
    std::vector<std::uint8_t> a, b;
    cv::imencode(".png", bgr, a, fast);
    cv::imencode(".png", img.labels, b, fast);
    std::vector<std::uint8_t> out;
    out.reserve(a.size() + b.size() + 16);
    put_u64(out, a.size());
    out.insert(out.end(), a.begin(), a.end());
    put_u64(out, b.size());
    out.insert(out.end(), b.begin(), b.end());
    return out;
}

LabelledImage decode_labelled_image(std::span<const std::uint8_t> bytes) {
    const std::uint64_t na = get_u64(bytes, 0);
    if (8 + na > bytes.size()) throw std::runtime_error("labelled image: truncated pixels");
    const std::uint64_t nb = get_u64(bytes, 8 + na);
    if (16 + na + nb != bytes.size()) throw std::runtime_error("labelled image: truncated labels");
    const cv::Mat a(1, static_cast<int>(na), CV_8UC1, const_cast<std::uint8_t*>(bytes.data() + 8));
    const cv::Mat b(1, static_cast<int>(nb), CV_8UC1, const_cast<std::uint8_t*>(bytes.data() + 16 + na));
    LabelledImage img;
    const cv::Mat bgr = cv::imdecode(a, cv::IMREAD_COLOR);
    img.labels = cv::imdecode(b, cv::IMREAD_GRAYSCALE);
    if (bgr.empty() || img.labels.empty() || bgr.size() != img.labels.size())
        throw std::runtime_error("labelled image: undecodable or mismatched planes");
    cv::cvtColor(bgr, img.rgb, cv::COLOR_BGR2RGB);
    return img;
}

}  // namespace chromasweep
