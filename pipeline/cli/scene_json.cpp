#include "pipeline/cli/scene_json.hpp"

#include <fstream>
#include <set>
#include <sstream>

#include "stages/colour/groups.hpp"

namespace chromasweep::cli {
namespace {

using nlohmann::json;

class Reader {
public:
    explicit Reader(std::string file) : file_(std::move(file)) {}
    [[noreturn]] void fail(const std::string& ptr, const std::string& msg) const { throw SceneError(file_ + ": " + ptr + ": " + msg); }

    void keys(const json& j, const std::string& ptr, const std::set<std::string>& allowed) const {
        if (!j.is_object()) fail(ptr, "expected an object");
        for (const auto& [k, _] : j.items())
            if (!allowed.count(k)) {
                std::string known;
                for (const auto& a : allowed) known += (known.empty() ? "" : ", ") + a;
                fail(ptr + "/" + k, "unknown key '" + k + "' (known: " + known + ")");
            }
    }
    double number(const json& j, const std::string& key, const std::string& ptr, double def, double lo, double hi) const {
        if (!j.contains(key)) return def;
        if (!j[key].is_number()) fail(ptr + "/" + key, "expected a number");
        const double v = j[key].get<double>();
        if (!(v >= lo && v <= hi)) fail(ptr + "/" + key, std::to_string(v) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
        return v;
    }
    render::Vec3 vec3(const json& j, const std::string& key, const std::string& ptr, render::Vec3 def) const {
        if (!j.contains(key)) return def;
        const json& v = j[key];
        if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() || !v[2].is_number())
            fail(ptr + "/" + key, "expected [x, y, z]");
        return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
    }
    std::array<std::uint8_t, 3> colour(const json& j, const std::string& key, const std::string& ptr, std::array<std::uint8_t, 3> def) const {
        if (!j.contains(key)) return def;
        const json& v = j[key];
        if (v.is_string()) {
            if (const ColourGroup* g = group_of(v.get<std::string>())) return g->srgb;
            fail(ptr + "/" + key, "unknown colour group '" + v.get<std::string>() + "' (" + group_codes() + ")");
        }
        if (!v.is_array() || v.size() != 3) fail(ptr + "/" + key, "expected [R, G, B] (0-255) or a colour group code");
        std::array<std::uint8_t, 3> out{};
        for (int k = 0; k < 3; ++k) {
            if (!v[k].is_number_integer() || v[k].get<int>() < 0 || v[k].get<int>() > 255)
                fail(ptr + "/" + key + "/" + std::to_string(k), "expected an integer 0-255");
            out[static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(v[k].get<int>());
        }
        return out;
    }

private:
    std::string file_;
};

}  // namespace

render::Scene parse_scene(const json& j, const std::string& file) {
    const Reader r(file);
    r.keys(j, "", {"camera", "lights", "primitives", "ambient", "exposure", "background"});
    render::Scene s;
    if (j.contains("camera")) {
        const json& c = j["camera"];
        r.keys(c, "/camera", {"position", "look_at", "up", "hfov_deg", "width", "height"});
        s.camera.position = r.vec3(c, "position", "/camera", s.camera.position);
        s.camera.look_at = r.vec3(c, "look_at", "/camera", s.camera.look_at);
        s.camera.up = r.vec3(c, "up", "/camera", s.camera.up);
        s.camera.hfov_deg = r.number(c, "hfov_deg", "/camera", 110, 1, 179);
        s.camera.width = static_cast<int>(r.number(c, "width", "/camera", 1280, 1, 16384));
        s.camera.height = static_cast<int>(r.number(c, "height", "/camera", 1024, 1, 16384));
    }
    s.ambient = r.number(j, "ambient", "", s.ambient, 0, 1e6);
    s.exposure = r.number(j, "exposure", "", s.exposure, 0, 1e6);
    s.background = r.colour(j, "background", "", s.background);
    if (j.contains("lights")) {
        if (!j["lights"].is_array()) r.fail("/lights", "expected an array");
        for (std::size_t i = 0; i < j["lights"].size(); ++i) {
            const json& l = j["lights"][i];
            const std::string p = "/lights/" + std::to_string(i);
            r.keys(l, p, {"type", "direction", "position", "intensity"});
            render::Light light;
            const std::string type = l.value("type", "");
            if (type == "directional") {
                light.kind = render::LightKind::Directional;
                light.vector = r.vec3(l, "direction", p, {0, -1, 0});
            } else if (type == "point") {
                light.kind = render::LightKind::Point;
                if (!l.contains("position")) r.fail(p + "/position", "a point light needs a position");
                light.vector = r.vec3(l, "position", p, {0, 10, 0});
            } else {
                r.fail(p + "/type", "expected \"directional\" or \"point\"");
            }
            light.intensity = r.number(l, "intensity", p, 1.0, 0, 1e9);
            s.lights.push_back(light);
        }
    }
    if (!j.contains("primitives") || !j["primitives"].is_array()) r.fail("/primitives", "expected an array of primitives");
    for (std::size_t i = 0; i < j["primitives"].size(); ++i) {
        const json& q = j["primitives"][i];
        const std::string p = "/primitives/" + std::to_string(i);
        r.keys(q, p, {"shape", "position", "radius", "half_extents", "half_height", "half_extent", "height", "yaw_deg", "colour", "material",
                      "specular", "shininess", "label"});
        render::Primitive prim;
        const std::string shape = q.value("shape", "");
        prim.position = r.vec3(q, "position", p, {0, 0, 0});
        if (shape == "sphere") {
            prim.shape = render::Shape::Sphere;
            prim.size = {r.number(q, "radius", p, 0.5, 1e-6, 1e6), 0, 0};
        } else if (shape == "box") {
            prim.shape = render::Shape::Box;
            prim.size = r.vec3(q, "half_extents", p, {0.5, 0.5, 0.5});
        } else if (shape == "cylinder") {
            prim.shape = render::Shape::Cylinder;
            prim.size = {r.number(q, "radius", p, 0.5, 1e-6, 1e6), r.number(q, "half_height", p, 0.5, 1e-6, 1e6), 0};
        } else if (shape == "plane") {
            prim.shape = render::Shape::Plane;
            prim.position = {0, r.number(q, "height", p, 0, -1e6, 1e6), 0};
            prim.size = {r.number(q, "half_extent", p, 100, 1e-3, 1e7), 0, 0};
        } else {
            r.fail(p + "/shape", "expected \"sphere\", \"box\", \"cylinder\" or \"plane\"");
        }
        prim.yaw_deg = r.number(q, "yaw_deg", p, 0, -1e6, 1e6);
        prim.material.srgb = r.colour(q, "colour", p, prim.material.srgb);
        const std::string mat = q.value("material", "matte");
        if (mat != "matte" && mat != "glossy") r.fail(p + "/material", "expected \"matte\" or \"glossy\"");
        prim.material.specular = r.number(q, "specular", p, mat == "glossy" ? 0.5 : 0.0, 0, 100);
        prim.material.shininess = r.number(q, "shininess", p, 40, 1, 1e5);
        prim.label = static_cast<std::uint8_t>(r.number(q, "label", p, 0, 0, 255));
        s.primitives.push_back(prim);
    }
    return s;
}

json scene_to_json(const render::Scene& s) {
    auto vec = [](const render::Vec3& v) { return json::array({v[0], v[1], v[2]}); };
    auto rgb = [](const std::array<std::uint8_t, 3>& c) { return json::array({c[0], c[1], c[2]}); };
    json j;
    j["camera"] = {{"position", vec(s.camera.position)}, {"look_at", vec(s.camera.look_at)}, {"up", vec(s.camera.up)},
                   {"hfov_deg", s.camera.hfov_deg},     {"width", s.camera.width},           {"height", s.camera.height}};
    j["ambient"] = s.ambient;
    j["exposure"] = s.exposure;
    j["background"] = rgb(s.background);
    j["lights"] = json::array();
    for (const render::Light& l : s.lights) {
        if (l.kind == render::LightKind::Directional)
            j["lights"].push_back({{"type", "directional"}, {"direction", vec(l.vector)}, {"intensity", l.intensity}});
        else
            j["lights"].push_back({{"type", "point"}, {"position", vec(l.vector)}, {"intensity", l.intensity}});
    }
    j["primitives"] = json::array();
    for (const render::Primitive& p : s.primitives) {
        json q;
        switch (p.shape) {
            case render::Shape::Sphere:
                q = {{"shape", "sphere"}, {"position", vec(p.position)}, {"radius", p.size[0]}};
                break;
            case render::Shape::Box:
                q = {{"shape", "box"}, {"position", vec(p.position)}, {"half_extents", vec(p.size)}};
                break;
            case render::Shape::Cylinder:
                q = {{"shape", "cylinder"}, {"position", vec(p.position)}, {"radius", p.size[0]}, {"half_height", p.size[1]}};
                break;
            case render::Shape::Plane:
                q = {{"shape", "plane"}, {"height", p.position[1]}, {"half_extent", p.size[0]}};
                break;
        }
        if (p.shape != render::Shape::Plane) q["yaw_deg"] = p.yaw_deg;
        q["colour"] = rgb(p.material.srgb);
        q["material"] = p.material.specular > 0 ? "glossy" : "matte";
        q["specular"] = p.material.specular;
        q["shininess"] = p.material.shininess;
        q["label"] = p.label;
        j["primitives"].push_back(q);
    }
    return j;
}

render::Scene load_scene(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw SceneError(path + ": cannot read the scene file");
    std::stringstream ss;
    ss << in.rdbuf();
    json j;
    try {
        j = json::parse(ss.str());
    } catch (const json::parse_error& e) {
        throw SceneError(path + ": not valid JSON: " + e.what());
    }
    return parse_scene(j, path);
}

void save_scene(const render::Scene& s, const std::string& path) {
    std::ofstream f(path);
    f << scene_to_json(s).dump(2) << '\n';
    if (!f.flush()) throw std::runtime_error("cannot write '" + path + "'");
}

}  // namespace chromasweep::cli
