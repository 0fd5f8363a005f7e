#include "stages/image.hpp"

#include <cstdlib>
#include <cstring>
#include <fstream>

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

std::optional<cv::Size> image_header_size(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    unsigned char h[26] = {};
    in.read(reinterpret_cast<char*>(h), sizeof h);
    const std::streamsize got = in.gcount();
    auto be32 = [](const unsigned char* p) { return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3]; };
    auto as_size = [](std::uint64_t w, std::uint64_t h2) -> std::optional<cv::Size> {
        if (w == 0 || h2 == 0 || w > (1u << 30) || h2 > (1u << 30)) return std::nullopt;
        return cv::Size(static_cast<int>(w), static_cast<int>(h2));
    };
    static const unsigned char png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (got >= 24 && std::memcmp(h, png, 8) == 0 && std::memcmp(h + 12, "IHDR", 4) == 0) return as_size(be32(h + 16), be32(h + 20));
    if (got >= 26 && h[0] == 'B' && h[1] == 'M') {
        std::int32_t w, hh;
        std::memcpy(&w, h + 18, 4);
        std::memcpy(&hh, h + 22, 4);
        return as_size(static_cast<std::uint64_t>(std::abs(static_cast<std::int64_t>(w))), static_cast<std::uint64_t>(std::abs(static_cast<std::int64_t>(hh))));
    }
    if (got >= 4 && h[0] == 0xFF && h[1] == 0xD8) {
        // JPEG: walk the segments to the first start-of-frame.
        in.clear();
        in.seekg(2);
        for (int segments = 0; segments < 1000 && in; ++segments) {
            int c = in.get();
            while (c == 0xFF) c = in.get();  // fill bytes
            if (c < 0) return std::nullopt;
            const int marker = c;
            if (marker == 0xD8 || (marker >= 0xD0 && marker <= 0xD7) || marker == 0x01) continue;  // no length
            unsigned char len[2];
            if (!in.read(reinterpret_cast<char*>(len), 2)) return std::nullopt;
            const int length = (len[0] << 8) | len[1];
            if (length < 2) return std::nullopt;
            const bool frame = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
            if (frame) {
                unsigned char f[5];
                if (!in.read(reinterpret_cast<char*>(f), 5)) return std::nullopt;
                return as_size((std::uint64_t{f[3]} << 8) | f[4], (std::uint64_t{f[1]} << 8) | f[2]);
            }
            in.seekg(length - 2, std::ios::cur);
        }
    }
    return std::nullopt;
}

}  // namespace chromasweep
