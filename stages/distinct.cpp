#include "stages/distinct.hpp"

#include "stages/detail/radix_sort.hpp"

#include <map>
#include <mutex>
#include <stdexcept>

namespace chromasweep {
namespace {

}  // namespace

DistinctColours distinct_colours(const LabelledImage& img) {
    if (img.rgb.type() != CV_8UC3 || img.labels.type() != CV_8UC1 || img.rgb.size() != img.labels.size())
        throw std::invalid_argument("expected 8-bit RGB pixels and 8-bit labels of the same size");
    std::vector<std::uint32_t> keys;
    keys.reserve(img.rgb.total());
    for (int y = 0; y < img.rgb.rows; ++y) {
        const std::uint8_t* px = img.rgb.ptr<std::uint8_t>(y);
        const std::uint8_t* lb = img.labels.ptr<std::uint8_t>(y);
        for (int x = 0; x < img.rgb.cols; ++x)  // an ignored pixel counts nowhere
            if (lb[x] != kIgnoreLabel)
                keys.push_back(std::uint32_t{px[3 * x]} << 24 | std::uint32_t{px[3 * x + 1]} << 16 | std::uint32_t{px[3 * x + 2]} << 8 | lb[x]);
    }
    DistinctColours out;
    out.pixels = keys.size();
    detail::radix_sort_bits(keys, 0, 32);
    for (std::size_t i = 0; i < keys.size();) {
        std::size_t j = i + 1;
        while (j < keys.size() && keys[j] == keys[i]) ++j;
        if (out.keys.empty() || (out.keys.back() >> 8) != (keys[i] >> 8)) ++out.colours;
        out.keys.push_back(keys[i]);
        out.counts.push_back(static_cast<std::uint32_t>(j - i));
        i = j;
    }
    return out;
}

namespace {

struct Memo {
    std::weak_ptr<const LabelledImage> image;
    std::once_flag once;
    std::shared_ptr<const DistinctColours> table;
};

}  // namespace

std::shared_ptr<const DistinctColours> shared_distinct_colours(const std::shared_ptr<const LabelledImage>& img) {
    static std::mutex m;
    // Keyed by the owning control block (owner_less), so a new image at a
    // freed one's address is never confused with it.
    static std::map<std::weak_ptr<const LabelledImage>, std::shared_ptr<Memo>, std::owner_less<std::weak_ptr<const LabelledImage>>> memo;
    std::shared_ptr<Memo> entry;
    {
        std::lock_guard<std::mutex> g(m);
        for (auto it = memo.begin(); it != memo.end();) it = it->first.expired() ? memo.erase(it) : std::next(it);
        auto& e = memo[img];
        if (!e) e = std::make_shared<Memo>(), e->image = img;
        entry = e;
    }
    std::call_once(entry->once, [&] { entry->table = std::make_shared<const DistinctColours>(distinct_colours(*img)); });
    return entry->table;
}

std::uint8_t normalised_uint8(int c, int sum) {
    if (sum <= 0) return 0;
    const int num = 255 * c;
    int q = num / sum;
    const int twice_rest = 2 * (num - q * sum);
    if (twice_rest > sum || (twice_rest == sum && (q & 1))) ++q;  // nearest, halves to even
    return static_cast<std::uint8_t>(q);
}

DistinctColours rounded_normalised(const DistinctColours& in) {
    std::vector<std::uint64_t> packed;  // key << 32 | count
    packed.reserve(in.keys.size());
    for (std::size_t i = 0; i < in.keys.size(); ++i) {
        const std::uint32_t k = in.keys[i];
        const int r = DistinctColours::r(k), g = DistinctColours::g(k), b = DistinctColours::b(k), sum = r + g + b;
        const std::uint32_t key = std::uint32_t{normalised_uint8(r, sum)} << 24 | std::uint32_t{normalised_uint8(g, sum)} << 16 |
                                  std::uint32_t{normalised_uint8(b, sum)} << 8 | DistinctColours::label(k);
        packed.push_back(std::uint64_t{key} << 32 | in.counts[i]);
    }
    detail::radix_sort_bits(packed, 32, 32);
    DistinctColours out;
    out.pixels = in.pixels;
    for (std::size_t i = 0; i < packed.size();) {
        const std::uint32_t key = static_cast<std::uint32_t>(packed[i] >> 32);
        std::uint64_t n = 0;
        for (; i < packed.size() && (packed[i] >> 32) == key; ++i) n += packed[i] & 0xffffffffu;
        if (out.keys.empty() || (out.keys.back() >> 8) != (key >> 8)) ++out.colours;
        out.keys.push_back(key);
        out.counts.push_back(static_cast<std::uint32_t>(n));
    }
    return out;
}

NormalisedImage normalise(std::shared_ptr<const LabelledImage> image, const NormaliseParams& p) {
    auto colours = shared_distinct_colours(image);
    if (p.pixelwise && p.rounding == NormaliseRounding::Uint8)
        return NormalisedImage{std::move(image), true, std::make_shared<const DistinctColours>(rounded_normalised(*colours)), true};
    return NormalisedImage{std::move(image), p.pixelwise, std::move(colours)};
}

}  // namespace chromasweep
