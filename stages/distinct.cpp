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
        for (int x = 0; x < img.rgb.cols; ++x)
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

NormalisedImage normalise(std::shared_ptr<const LabelledImage> image, const NormaliseParams& p) {
    auto colours = shared_distinct_colours(image);
    return NormalisedImage{std::move(image), p.pixelwise, std::move(colours)};
}

}  // namespace chromasweep
