// Text helpers with no domain in them, for stages and the engine alike.
#pragma once

#include <algorithm>
#include <cctype>
#include <string_view>

namespace chromasweep::detail {

// Equal ignoring ASCII case.
inline bool iequal(std::string_view a, std::string_view b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
               return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
           });
}

}  // namespace chromasweep::detail
