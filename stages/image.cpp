#include "stages/image.hpp"

#include <cstdlib>
#include <cstring>
#include <filesystem>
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
    append_class_trailer(out, img.classes);
    return out;
}

namespace {

// Each plane must be the PNG encode_labelled_image wrote, of a sane size: no
// other decoder OpenCV has (some assert on bad input) ever sees the bytes.
void expect_png(std::span<const std::uint8_t> plane, const char* which) {
    static const std::uint8_t signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (plane.size() < 24 || std::memcmp(plane.data(), signature, 8) != 0 || std::memcmp(plane.data() + 12, "IHDR", 4) != 0)
        throw std::runtime_error(std::string("labelled image: the ") + which + " are not a PNG");
    auto be32 = [&](std::size_t at) {
        return (std::uint64_t{plane[at]} << 24) | (std::uint64_t{plane[at + 1]} << 16) | (std::uint64_t{plane[at + 2]} << 8) | plane[at + 3];
    };
    if (be32(16) == 0 || be32(20) == 0 || be32(16) * be32(20) > (std::uint64_t{1} << 30))
        throw std::runtime_error(std::string("labelled image: the ") + which + " claim " + std::to_string(be32(16)) + " x " + std::to_string(be32(20)) + " pixels");
}

}  // namespace

LabelledImage decode_labelled_image(std::span<const std::uint8_t> bytes) {
    if (bytes.size() < 16) throw std::runtime_error("labelled image: truncated data");
    const std::uint64_t na = get_u64(bytes, 0);
    if (na > bytes.size() - 16) throw std::runtime_error("labelled image: truncated pixels");
    const std::uint64_t nb = get_u64(bytes, 8 + na);
    if (nb > bytes.size() - 16 - na) throw std::runtime_error("labelled image: truncated labels");
    expect_png(bytes.subspan(8, na), "pixels");
    expect_png(bytes.subspan(16 + na, nb), "labels");
    const cv::Mat a(1, static_cast<int>(na), CV_8UC1, const_cast<std::uint8_t*>(bytes.data() + 8));
    const cv::Mat b(1, static_cast<int>(nb), CV_8UC1, const_cast<std::uint8_t*>(bytes.data() + 16 + na));
    LabelledImage img;
    std::size_t at = 16 + na + nb;
    img.classes = read_class_trailer(bytes, at, "labelled image");
    const cv::Mat bgr = cv::imdecode(a, cv::IMREAD_COLOR);
    img.labels = cv::imdecode(b, cv::IMREAD_GRAYSCALE);
    if (bgr.empty() || img.labels.empty() || bgr.size() != img.labels.size())
        throw std::runtime_error("labelled image: undecodable or mismatched planes");
    cv::cvtColor(bgr, img.rgb, cv::COLOR_BGR2RGB);
    return img;
}

std::string image_format_of(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    unsigned char h[12] = {};
    in.read(reinterpret_cast<char*>(h), sizeof h);
    const std::streamsize n = in.gcount();
    if (n >= 8 && std::memcmp(h, "\x89PNG\r\n\x1a\n", 8) == 0) return "png";
    if (n >= 3 && h[0] == 0xFF && h[1] == 0xD8 && h[2] == 0xFF) return "jpeg";
    if (n >= 4 && (std::memcmp(h, "II*\0", 4) == 0 || std::memcmp(h, "MM\0*", 4) == 0)) return "tiff";
    if (n >= 2 && h[0] == 'B' && h[1] == 'M') return "bmp";
    if (n >= 12 && std::memcmp(h, "RIFF", 4) == 0 && std::memcmp(h + 8, "WEBP", 4) == 0) return "webp";
    if (n >= 2 && h[0] == 'P' && h[1] >= '1' && h[1] <= '6') return "pnm";
    return "";
}

cv::Mat read_image(const std::string& path, int flags) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) throw std::runtime_error(path + ": no such image file");
    if (image_format_of(path).empty())
        throw std::runtime_error(path + ": not a PNG, JPEG, TIFF, BMP, WebP or PNM image (the formats images are read in)");
    cv::Mat m = cv::imread(path, flags);
    if (m.empty()) throw std::runtime_error(path + ": not an image OpenCV can read");
    return m;
}

cv::Mat read_rgb_image(const std::string& path) {
    cv::Mat rgb;
    cv::cvtColor(read_image(path, cv::IMREAD_COLOR), rgb, cv::COLOR_BGR2RGB);
    return rgb;
}

namespace {

std::uint32_t be32(const unsigned char* p) { return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3]; }

}  // namespace

std::optional<PngInfo> png_info(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    unsigned char h[26] = {};
    in.read(reinterpret_cast<char*>(h), sizeof h);
    static const unsigned char png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (in.gcount() < 26 || std::memcmp(h, png, 8) != 0 || std::memcmp(h + 12, "IHDR", 4) != 0) return std::nullopt;
    return PngInfo{be32(h + 16), be32(h + 20), h[24], h[25]};
}

std::optional<cv::Size> image_header_size(const std::string& path) {
    auto as_size = [](std::uint64_t w, std::uint64_t h2) -> std::optional<cv::Size> {
        if (w == 0 || h2 == 0 || w > (1u << 30) || h2 > (1u << 30)) return std::nullopt;
        return cv::Size(static_cast<int>(w), static_cast<int>(h2));
    };
    if (const auto p = png_info(path)) return as_size(p->width, p->height);
    std::ifstream in(path, std::ios::binary);
    unsigned char h[26] = {};
    in.read(reinterpret_cast<char*>(h), sizeof h);
    const std::streamsize got = in.gcount();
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
