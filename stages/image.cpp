#include "stages/image.hpp"

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <algorithm>
#include <memory>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <zstd.h>

#include "stages/detail/bytes.hpp"
#include "stages/distinct.hpp"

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

namespace {

constexpr const char* kWhat = "labelled image";
constexpr std::uint32_t kMagic = 0x494C5343;  // "CSLI"
// Format 2: width, height, a layout byte, then either the pixels' (colour,
// label) pairs (their number, and their keys ascending as varint
// differences, zstd-coded) and each pixel's 16-bit index into them
// (zstd-coded), or, for an image with more pairs, its four planes R, G, B,
// label (zstd-coded). A zstd frame is its size (u64) and the frame.
// Format 1 (two PNGs, no magic) is still read.
constexpr std::uint32_t kFormat = 2;
enum Layout : std::uint8_t { kPalette = 1, kPlanes = 2 };
// zstd's default level: 2.1 ms for a render's 2.6 MB of indices, 3 % smaller
// than level 1 (docs/benchmarks.md, "The whole sweep").
constexpr int kZstdLevel = 3;

void put_zstd(std::vector<std::uint8_t>& out, const void* data, std::size_t size) {
    thread_local std::unique_ptr<ZSTD_CCtx, std::size_t (*)(ZSTD_CCtx*)> cctx(ZSTD_createCCtx(), ZSTD_freeCCtx);
    std::vector<std::uint8_t> frame(ZSTD_compressBound(size));
    const std::size_t n = ZSTD_compressCCtx(cctx.get(), frame.data(), frame.size(), data, size, kZstdLevel);
    if (ZSTD_isError(n)) throw std::runtime_error(std::string("labelled image: zstd: ") + ZSTD_getErrorName(n));
    put_u64(out, n);
    out.insert(out.end(), frame.begin(), frame.begin() + static_cast<std::ptrdiff_t>(n));
}

// The frame at `at`, which must decode to exactly `size` bytes.
void get_zstd(std::span<const std::uint8_t> b, std::size_t& at, void* data, std::size_t size) {
    const std::uint64_t n = get_u64(b, at);
    at += 8;
    if (n > b.size() - at) throw std::runtime_error("labelled image: truncated pixels");
    const unsigned long long content = ZSTD_getFrameContentSize(b.data() + at, n);
    if (content != size) throw std::runtime_error("labelled image: the pixels are not " + std::to_string(size) + " bytes of zstd");
    thread_local std::unique_ptr<ZSTD_DCtx, std::size_t (*)(ZSTD_DCtx*)> dctx(ZSTD_createDCtx(), ZSTD_freeDCtx);
    const std::size_t got = ZSTD_decompressDCtx(dctx.get(), data, size, b.data() + at, n);
    if (ZSTD_isError(got) || got != size) throw std::runtime_error("labelled image: undecodable pixels");
    at += n;
}

void check_pixels(const LabelledImage& img) {
    if (img.rgb.type() != CV_8UC3 || img.labels.type() != CV_8UC1 || img.rgb.size() != img.labels.size())
        throw std::invalid_argument("labelled image: expected CV_8UC3 pixels and CV_8UC1 labels of one size");
}

// Format 1: two PNG planes after their sizes.
LabelledImage decode_png_planes(std::span<const std::uint8_t> bytes);

}  // namespace

std::vector<std::uint8_t> encode_labelled_image(const LabelledImage& img) {
    check_pixels(img);
    std::vector<std::uint8_t> out;
    detail::put_header(out, kMagic, kFormat);
    detail::put_raw(out, static_cast<std::uint32_t>(img.rgb.cols));
    detail::put_raw(out, static_cast<std::uint32_t>(img.rgb.rows));
    if (const auto palette = palette_of(img)) {
        detail::put_raw(out, kPalette);
        detail::put_varint(out, palette->keys.size());
        std::vector<std::uint8_t> deltas;  // the keys ascending, as varint differences
        std::uint32_t prev = 0;
        for (std::uint32_t k : palette->keys) detail::put_varint(deltas, k - prev), prev = k;
        detail::put_varint(out, deltas.size());
        put_zstd(out, deltas.data(), deltas.size());
        put_zstd(out, palette->index.data(), palette->index.size() * sizeof(std::uint16_t));
    } else {
        detail::put_raw(out, kPlanes);
        const std::size_t n = img.rgb.total();
        std::vector<std::uint8_t> planes(4 * n);
        std::size_t i = 0;
        for (int y = 0; y < img.rgb.rows; ++y) {
            const std::uint8_t* px = img.rgb.ptr<std::uint8_t>(y);
            const std::uint8_t* lb = img.labels.ptr<std::uint8_t>(y);
            for (int x = 0; x < img.rgb.cols; ++x, ++i) {
                for (int c = 0; c < 3; ++c) planes[c * n + i] = px[3 * x + c];
                planes[3 * n + i] = lb[x];
            }
        }
        put_zstd(out, planes.data(), planes.size());
    }
    append_class_trailer(out, img.classes);
    return out;
}

LabelledImage decode_labelled_image(std::span<const std::uint8_t> bytes) {
    std::uint32_t magic = 0;
    if (bytes.size() >= sizeof magic) std::memcpy(&magic, bytes.data(), sizeof magic);
    if (magic != kMagic) return decode_png_planes(bytes);  // format 1
    std::size_t at = 0;
    detail::expect_header(bytes, at, kWhat, kMagic, kFormat);
    const auto width = detail::get_raw<std::uint32_t>(bytes, at, kWhat), height = detail::get_raw<std::uint32_t>(bytes, at, kWhat);
    if (width == 0 || height == 0 || std::uint64_t{width} * height > (std::uint64_t{1} << 30))
        throw std::runtime_error("labelled image: claims " + std::to_string(width) + " x " + std::to_string(height) + " pixels");
    const std::size_t n = std::size_t{width} * height;
    LabelledImage img;
    img.rgb.create(static_cast<int>(height), static_cast<int>(width), CV_8UC3);
    img.labels.create(static_cast<int>(height), static_cast<int>(width), CV_8UC1);
    std::uint8_t* px = img.rgb.ptr<std::uint8_t>();
    std::uint8_t* lb = img.labels.ptr<std::uint8_t>();
    const auto layout = detail::get_raw<std::uint8_t>(bytes, at, kWhat);
    if (layout == kPalette) {
        const std::uint64_t pairs = detail::get_varint(bytes, at, kWhat);
        if (pairs == 0 || pairs > 65536) throw std::runtime_error("labelled image: " + std::to_string(pairs) + " colours in a palette of at most 65536");
        const std::uint64_t delta_bytes = detail::get_varint(bytes, at, kWhat);
        if (delta_bytes < pairs || delta_bytes > 5 * pairs) throw std::runtime_error("labelled image: a palette of " + std::to_string(pairs) + " colours in " + std::to_string(delta_bytes) + " bytes");
        std::vector<std::uint8_t> deltas(delta_bytes);
        get_zstd(bytes, at, deltas.data(), deltas.size());
        std::vector<std::uint32_t> keys(pairs), counts(pairs, 0);
        std::uint64_t key = 0;
        std::size_t d_at = 0;
        for (std::uint64_t i = 0; i < pairs; ++i) {
            const std::uint64_t delta = detail::get_varint(deltas, d_at, kWhat);
            key += delta;
            if ((i > 0 && delta == 0) || key > 0xffffffffu) throw std::runtime_error("labelled image: the palette is not in ascending order");
            keys[i] = static_cast<std::uint32_t>(key);
        }
        if (d_at != deltas.size()) throw std::runtime_error("labelled image: bytes after the palette");
        std::vector<std::uint16_t> index(n);
        get_zstd(bytes, at, index.data(), n * sizeof(std::uint16_t));
        std::uint16_t highest = 0;
        for (std::size_t i = 0; i < n; ++i) highest = std::max(highest, index[i]);
        if (highest >= pairs) throw std::runtime_error("labelled image: a pixel's colour " + std::to_string(highest) + " is not in the palette of " + std::to_string(pairs));
        for (std::size_t i = 0; i < n; ++i) {
            const std::uint32_t k = keys[index[i]];
            ++counts[index[i]];
            px[3 * i] = DistinctColours::r(k), px[3 * i + 1] = DistinctColours::g(k), px[3 * i + 2] = DistinctColours::b(k);
            lb[i] = DistinctColours::label(k);
        }
        if (std::find(counts.begin(), counts.end(), 0u) != counts.end()) throw std::runtime_error("labelled image: a palette colour no pixel has");
        img.distinct = std::make_shared<const DistinctColours>(distinct_from_pairs(keys, counts));
    } else if (layout == kPlanes) {
        std::vector<std::uint8_t> planes(4 * n);
        get_zstd(bytes, at, planes.data(), planes.size());
        for (std::size_t i = 0; i < n; ++i) {
            for (int c = 0; c < 3; ++c) px[3 * i + c] = planes[c * n + i];
            lb[i] = planes[3 * n + i];
        }
    } else {
        throw std::runtime_error("labelled image: unknown layout " + std::to_string(layout));
    }
    img.classes = read_class_trailer(bytes, at, "labelled image");
    return img;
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

namespace {

LabelledImage decode_png_planes(std::span<const std::uint8_t> bytes) {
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

}  // namespace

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
