// Pieces several stage declarations share.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "stages/colour/space.hpp"

namespace chromasweep::registry {

// The 21 spaces as the words of a choice parameter, in the study's order.
inline std::vector<std::pair<std::string, Space>> space_choices() {
    std::vector<std::pair<std::string, Space>> out;
    for (const SpaceInfo& s : all_spaces()) out.emplace_back(std::string(s.name), s.space);
    return out;
}

}  // namespace chromasweep::registry
