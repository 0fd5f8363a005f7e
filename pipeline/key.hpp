// Job keys: 128-bit content hashes (XXH3) over everything a result depends on.
// Thread-safety: values; KeyHasher is one per thread.
#pragma once

#include <array>
#include <atomic>
#include <stdexcept>
#include <compare>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>

namespace chromasweep::pipeline {

struct Key {
    std::array<std::uint8_t, 16> bytes{};
    std::string hex() const;  // 32 lowercase hex digits
    static Key from_hex(std::string_view hex);  // throws std::invalid_argument
    auto operator<=>(const Key&) const = default;
};

struct KeyHash {
    std::size_t operator()(const Key& k) const noexcept {
        std::size_t h;
        static_assert(sizeof h <= sizeof k.bytes);
        __builtin_memcpy(&h, k.bytes.data(), sizeof h);
        return h;
    }
};

// Feeds fields into an XXH3-128 state. Every field is length-prefixed, so
// ("ab", "c") and ("a", "bc") hash differently.
class KeyHasher {
public:
    KeyHasher();
    ~KeyHasher();
    KeyHasher(const KeyHasher&) = delete;
    KeyHasher& operator=(const KeyHasher&) = delete;
    KeyHasher& add(std::string_view field);
    KeyHasher& add(const Key& key);
    Key finish() const;

private:
    void* state_;
};

// 64-bit checksum of a byte range (artifacts carry one, verified on read).
std::uint64_t checksum64(const void* data, std::size_t size);

// Planning or hashing stopped by a stop request (SIGINT, SIGTERM).
struct Interrupted : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// Content hash of a file. Throws std::runtime_error naming the file if it is
// unreadable or not a regular file (a FIFO or a device would be read
// forever), and Interrupted when *stop is set while it reads.
Key hash_file(const std::filesystem::path& path, const std::atomic<bool>* stop = nullptr);

}  // namespace chromasweep::pipeline
