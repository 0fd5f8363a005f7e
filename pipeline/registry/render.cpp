// The render stage: the study's synthetic scene (stages/render/study_scene.hpp).
#include <opencv2/core.hpp>

#include "pipeline/registry/registry.hpp"
#include "pipeline/registry/types.hpp"
#include "stages/distinct.hpp"
#include "stages/render/study_render.hpp"
#include "stages/render/study_scene.hpp"

namespace chromasweep::registry {

void declare_render(Catalogue& c) {
    using P = render::StudyRenderParams;
    using pipeline::nested;
    pipeline::Declaration<P, LabelledImage> d("render", "2",  // 2: 16-ray packets (supersampled silhouettes may differ from 1 by float rounding)
                                              "The study's synthetic scene: 12 objects of one shape, one camera pose, one of 132 lightings "
                                              "(docs/scenes.md)");
    std::vector<std::pair<std::string, render::StudyShape>> shapes;
    for (const auto& [name, s] : render::kStudyShapes) shapes.emplace_back(name, s);
    std::vector<std::pair<std::string, render::StudyMaterial>> materials;
    for (const auto& [name, m] : render::kStudyMaterials) materials.emplace_back(name, m);
    d.choice("shape", nested(&P::scene, &render::StudySceneParams::shape), shapes, pipeline::required, "the objects' shape");
    d.param("camera", nested(&P::scene, &render::StudySceneParams::camera), pipeline::required, {0, render::kStudyCameras - 1},
            "camera pose on the 3 m circle");
    d.param("lighting", nested(&P::scene, &render::StudySceneParams::lighting), pipeline::required, {0, render::kStudyLightings - 1},
            "0-11 directional, 12-131 point (position, rotation, intensity)");
    d.choice("material", nested(&P::scene, &render::StudySceneParams::material), materials, "mixed", "mixed: every other object glossy");
    d.param("width", nested(&P::scene, &render::StudySceneParams::width), 1280, {8, 8192}, "image width");
    d.param("height", nested(&P::scene, &render::StudySceneParams::height), 1024, {8, 8192}, "image height");
    d.param("supersample", nested(&P::options, &render::RenderOptions::supersample), 1, {1, 8}, "n x n colour samples a pixel");
    d.flag("shadows", nested(&P::options, &render::RenderOptions::shadows), true, "cast shadow rays");
    // A shape and camera's renders share their centre rays (stages/render/study_render.hpp).
    d.run_together({"shape", "camera", "width", "height"});
    d.release(render::clear_study_memo);
    // Its distinct colours counted once here, for the codec and for every conversion of it.
    d.run([](const P& p) {
        LabelledImage img = render::render_study(p);
        img.distinct = std::make_shared<const DistinctColours>(distinct_colours(img));
        return img;
    });
    d.results("render_summary")
        .column("pixels", [](const LabelledImage& img) { return img.labels.total(); })
        .column("labelled_pixels", [](const LabelledImage& img) { return cv::countNonZero(img.labels); });
    c.add(d.build());
}

}  // namespace chromasweep::registry
