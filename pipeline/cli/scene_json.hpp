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

// The inverse of parse_scene: parse_scene(scene_to_json(s)) == s (tested),
// so a study scene can be saved, edited and rendered by hand, or handed to
// another renderer (scripts/scene_to_pov.py).
nlohmann::json scene_to_json(const render::Scene& s);

// Writes scene_to_json(s) to a file; throws std::runtime_error naming it
// when it cannot be written.
void save_scene(const render::Scene& s, const std::string& path);

}  // namespace chromasweep::cli
