#include "pipeline/key.hpp"

#include <xxhash.h>

#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <vector>

namespace chromasweep::pipeline {

std::string Key::hex() const {
    static constexpr char kDigits[] = "0123456789abcdef";
    std::string out(32, '0');
    for (std::size_t i = 0; i < 16; ++i) {
        out[2 * i] = kDigits[bytes[i] >> 4];
        out[2 * i + 1] = kDigits[bytes[i] & 15];
    }
    return out;
}

Key Key::from_hex(std::string_view hex) {
    if (hex.size() != 32) throw std::invalid_argument("a job key has 32 hex digits: '" + std::string(hex) + "'");
    auto nibble = [&](char c) -> int {
        if (c >= '0' && c <= '9') return c - '0';
        if (c >= 'a' && c <= 'f') return c - 'a' + 10;
        if (c >= 'A' && c <= 'F') return c - 'A' + 10;
        throw std::invalid_argument("not a hex digit in job key '" + std::string(hex) + "'");
    };
    Key k;
    for (std::size_t i = 0; i < 16; ++i)
        k.bytes[i] = static_cast<std::uint8_t>(nibble(hex[2 * i]) << 4 | nibble(hex[2 * i + 1]));
    return k;
}

KeyHasher::KeyHasher() : state_(XXH3_createState()) {
    if (!state_) throw std::bad_alloc();
    XXH3_128bits_reset(static_cast<XXH3_state_t*>(state_));
}

KeyHasher::~KeyHasher() { XXH3_freeState(static_cast<XXH3_state_t*>(state_)); }

KeyHasher& KeyHasher::add(std::string_view field) {
    const std::uint64_t n = field.size();
    auto* st = static_cast<XXH3_state_t*>(state_);
    XXH3_128bits_update(st, &n, sizeof n);
    XXH3_128bits_update(st, field.data(), field.size());
    return *this;
}

KeyHasher& KeyHasher::add(const Key& key) {
    return add(std::string_view(reinterpret_cast<const char*>(key.bytes.data()), key.bytes.size()));
}

Key KeyHasher::finish() const {
    XXH128_canonical_t c;
    XXH128_canonicalFromHash(&c, XXH3_128bits_digest(static_cast<XXH3_state_t*>(state_)));
    Key k;
    std::memcpy(k.bytes.data(), c.digest, 16);
    return k;
}

std::uint64_t checksum64(const void* data, std::size_t size) { return XXH3_64bits(data, size); }

Key hash_file(const std::filesystem::path& path, const std::atomic<bool>* stop) {
    std::error_code ec;
    const auto st = std::filesystem::status(path, ec);
    if (std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
        throw std::runtime_error("source file '" + path.string() + "' is " + (std::filesystem::is_directory(st) ? "a directory" : "not a regular file") +
                                 " (a device or a FIFO is never done being read)");
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
    if (!f) throw std::runtime_error("cannot read source file '" + path.string() + "'");
    KeyHasher h;
    std::vector<char> buf(1 << 16);
    std::size_t n;
    // Stream in chunks; the length prefix is per chunk, which is still a
    // deterministic function of the content.
    while ((n = std::fread(buf.data(), 1, buf.size(), f.get())) > 0) {
        if (stop && stop->load()) throw Interrupted("stopped while reading '" + path.string() + "'");
        h.add(std::string_view(buf.data(), n));
    }
    if (std::ferror(f.get())) throw std::runtime_error("error reading source file '" + path.string() + "'");
    return h.finish();
}

}  // namespace chromasweep::pipeline
