#include "stages/distinct.hpp"

#include "stages/detail/radix_sort.hpp"

#include <map>
#include <mutex>
#include <stdexcept>
#include <string>

namespace chromasweep {
namespace {

// Pixel (colour, label) pairs counted in an open-addressing table: a render
// has 10^2-10^4 distinct pairs among 1.3 M pixels, so the table stays in
// cache where a sort of the pixels would move 5 MB three times.
class PairTable {
public:
    explicit PairTable(std::size_t max_pairs) : max_pairs_(max_pairs) { resize(12); }

    // Counts one pixel; false when the table would hold more than max_pairs.
    bool add(std::uint32_t key) {
        if (have_last_ && key == last_key_) {
            ++counts_[last_slot_];
            return true;
        }
        std::size_t h = slot(key);
        const bool added = counts_[h] == 0;
        if (added && ++size_ > max_pairs_) return false;
        keys_[h] = key;
        ++counts_[h];
        if (added && 2 * size_ > keys_.size()) {
            resize(bits_ + 1);
            h = slot(key);
        }
        have_last_ = true, last_key_ = key, last_slot_ = h;
        return true;
    }
    // Where key is (or would go).
    std::size_t slot(std::uint32_t key) const {
        std::size_t h = (key * 0x9E3779B1u) >> (32 - bits_);
        while (counts_[h] != 0 && keys_[h] != key) h = (h + 1) & (keys_.size() - 1);
        return h;
    }
    // Whether a slot holds a pair.
    bool holds(std::size_t slot) const { return counts_[slot] != 0; }
    // Each slot's rank among sorted_keys (the table's keys, sorted).
    std::vector<std::uint16_t> ranks(const std::vector<std::uint32_t>& sorted_keys) const {
        std::vector<std::uint16_t> r(keys_.size(), 0);
        for (std::size_t i = 0; i < sorted_keys.size(); ++i) r[slot(sorted_keys[i])] = static_cast<std::uint16_t>(i);
        return r;
    }
    // The pairs, sorted by key, into keys and counts.
    void sorted(std::vector<std::uint32_t>& keys, std::vector<std::uint32_t>& counts) const {
        std::vector<std::uint64_t> packed;  // key << 32 | count
        packed.reserve(size_);
        for (std::size_t i = 0; i < keys_.size(); ++i)
            if (counts_[i] != 0) packed.push_back(std::uint64_t{keys_[i]} << 32 | counts_[i]);
        detail::radix_sort_bits(packed, 32, 32);
        for (std::uint64_t e : packed) keys.push_back(static_cast<std::uint32_t>(e >> 32)), counts.push_back(static_cast<std::uint32_t>(e));
    }

private:
    void resize(int bits) {
        std::vector<std::uint32_t> keys = std::move(keys_), counts = std::move(counts_);
        bits_ = bits;
        keys_.assign(std::size_t{1} << bits, 0);
        counts_.assign(std::size_t{1} << bits, 0);
        for (std::size_t i = 0; i < keys.size(); ++i)
            if (counts[i] != 0) {
                const std::size_t h = slot(keys[i]);
                keys_[h] = keys[i], counts_[h] = counts[i];
            }
        have_last_ = false;
    }

    std::size_t max_pairs_, size_ = 0;
    int bits_ = 0;
    std::vector<std::uint32_t> keys_, counts_;  // a count of 0: an empty slot
    bool have_last_ = false;
    std::uint32_t last_key_ = 0;
    std::size_t last_slot_ = 0;
};

void check_image(const LabelledImage& img) {
    if (img.rgb.type() != CV_8UC3 || img.labels.type() != CV_8UC1 || img.rgb.size() != img.labels.size())
        throw std::invalid_argument("expected 8-bit RGB pixels and 8-bit labels of the same size");
}

std::uint32_t pixel_key(const std::uint8_t* px, std::uint8_t label) {
    return std::uint32_t{px[0]} << 24 | std::uint32_t{px[1]} << 16 | std::uint32_t{px[2]} << 8 | label;
}

// Counts every pixel's pair; false if there are more than max_pairs.
bool count_pairs(const LabelledImage& img, PairTable& table) {
    for (int y = 0; y < img.rgb.rows; ++y) {
        const std::uint8_t* px = img.rgb.ptr<std::uint8_t>(y);
        const std::uint8_t* lb = img.labels.ptr<std::uint8_t>(y);
        for (int x = 0; x < img.rgb.cols; ++x)
            if (!table.add(pixel_key(px + 3 * x, lb[x]))) return false;
    }
    return true;
}

// The same table by sorting the pixels, for an image with more pairs than
// the hash table is quick for (a photograph's millions).
DistinctColours distinct_by_sorting(const LabelledImage& img) {
    std::vector<std::uint32_t> keys;
    keys.reserve(img.rgb.total());
    for (int y = 0; y < img.rgb.rows; ++y) {
        const std::uint8_t* px = img.rgb.ptr<std::uint8_t>(y);
        const std::uint8_t* lb = img.labels.ptr<std::uint8_t>(y);
        for (int x = 0; x < img.rgb.cols; ++x)  // an ignored pixel counts nowhere
            if (lb[x] != kIgnoreLabel) keys.push_back(pixel_key(px + 3 * x, lb[x]));
    }
    detail::radix_sort_bits(keys, 0, 32);
    std::vector<std::uint32_t> pairs, counts;
    for (std::size_t i = 0; i < keys.size();) {
        std::size_t j = i + 1;
        while (j < keys.size() && keys[j] == keys[i]) ++j;
        pairs.push_back(keys[i]);
        counts.push_back(static_cast<std::uint32_t>(j - i));
        i = j;
    }
    return distinct_from_pairs(pairs, counts);
}

// Beyond this many pairs the table leaves the caches and sorting is as fast.
constexpr std::size_t kHashedPairs = std::size_t{1} << 20;
constexpr std::size_t kPalettePairs = std::size_t{1} << 16;

}  // namespace

DistinctColours distinct_from_pairs(const std::vector<std::uint32_t>& keys, const std::vector<std::uint32_t>& counts) {
    DistinctColours out;
    out.keys.reserve(keys.size());
    out.counts.reserve(keys.size());
    for (std::size_t i = 0; i < keys.size(); ++i) {
        if (DistinctColours::label(keys[i]) == kIgnoreLabel) continue;  // an ignored pixel counts nowhere
        if (out.keys.empty() || (out.keys.back() >> 8) != (keys[i] >> 8)) ++out.colours;
        out.keys.push_back(keys[i]);
        out.counts.push_back(counts[i]);
        out.pixels += counts[i];
    }
    return out;
}

DistinctColours distinct_colours(const LabelledImage& img) {
    check_image(img);
    PairTable table(kHashedPairs);
    if (!count_pairs(img, table)) return distinct_by_sorting(img);
    std::vector<std::uint32_t> keys, counts;
    table.sorted(keys, counts);
    return distinct_from_pairs(keys, counts);
}

std::optional<Palette> palette_of(const LabelledImage& img) {
    check_image(img);
    PairTable table(kPalettePairs);
    Palette out;
    const DistinctColours* known = img.distinct.get();
    if (known && known->pixels == img.rgb.total()) {
        // The image's own pairs, counted already (a render's): every pixel is
        // in them (none ignored, none dropped), so they are the palette's
        // keys and counts as counting would make them; the table only finds
        // a pixel's rank, each pair added once.
        if (known->keys.size() > kPalettePairs) return std::nullopt;
        out.keys = known->keys, out.counts = known->counts;
        for (std::uint32_t k : out.keys) table.add(k);
    } else {
        if (!count_pairs(img, table)) return std::nullopt;
        table.sorted(out.keys, out.counts);
    }
    const std::vector<std::uint16_t> rank = table.ranks(out.keys);
    out.index.resize(img.rgb.total());
    std::uint16_t* at = out.index.data();
    for (int y = 0; y < img.rgb.rows; ++y) {
        const std::uint8_t* px = img.rgb.ptr<std::uint8_t>(y);
        const std::uint8_t* lb = img.labels.ptr<std::uint8_t>(y);
        std::uint32_t last_key = ~pixel_key(px, lb[0]);  // differs from the row's first
        std::uint16_t last = 0;
        for (int x = 0; x < img.rgb.cols; ++x) {
            const std::uint32_t key = pixel_key(px + 3 * x, lb[x]);
            if (key != last_key) {
                const std::size_t h = table.slot(key);
                // Pairs that do not describe these pixels (an image changed
                // after its pairs were counted) would index a wrong colour.
                if (!table.holds(h))
                    throw std::logic_error("palette_of: pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                                           ") has a colour and label that the image's distinct pairs do not hold");
                last_key = key, last = rank[h];
            }
            *at++ = last;
        }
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
    if (img->distinct) return img->distinct;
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
