// Scenes as JSON (docs/scenes.md): parsed into stages/render/scene.hpp with
// every error naming the file and JSON pointer.
#pragma once

#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "stages/render/scene.hpp"

namespace chromasweep::cli {

struct SceneError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

render::Scene parse_scene(const nlohmann::json& j, const std::string& file);
render::Scene load_scene(const std::string& path);

}  // namespace chromasweep::cli
