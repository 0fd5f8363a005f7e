#include "pipeline/cli/stage_table.hpp"

#include <array>
#include <filesystem>
#include <stdexcept>

#include "stages/colour/space.hpp"
#include "db/analysis_views.hpp"
#include "stages/backproject.hpp"
#include "stages/cluster.hpp"
#include "stages/colour/groups.hpp"
#include "stages/convert.hpp"
#include "stages/distinct.hpp"
#include "stages/photo.hpp"
#include "stages/search/search.hpp"
#include "stages/image.hpp"
#include "stages/render/renderer.hpp"
#include "stages/render/study_scene.hpp"
#include "stages/swatches.hpp"
#include "stages/templates.hpp"

namespace chromasweep::cli {

using pipeline::Json;
using pipeline::ParamSpec;
using pipeline::ParamType;
using pipeline::StageDef;
using pipeline::Value;

namespace {

// A stored type from its codec pair: T encode(T) -> bytes, bytes -> T.
template <class T, std::vector<std::uint8_t> (*Encode)(const T&), T (*Decode)(std::span<const std::uint8_t>)>
pipeline::DataType stored_type(const char* name) {
    return {name, [](const void* p) { return Encode(*static_cast<const T*>(p)); },
            [](std::span<const std::uint8_t> b) -> std::shared_ptr<const void> { return std::make_shared<const T>(Decode(b)); }};
}

}  // namespace

const pipeline::DataType& labelled_image_type() {
    static const pipeline::DataType t = stored_type<LabelledImage, encode_labelled_image, decode_labelled_image>("LabelledImage");
    return t;
}

const pipeline::DataType& normalised_image_type() {
    static const pipeline::DataType t{
        "NormalisedImage",
        [](const void*) -> std::vector<std::uint8_t> { throw std::logic_error("a NormalisedImage is a view and is never stored"); },
        [](std::span<const std::uint8_t>) -> std::shared_ptr<const void> {
            throw std::logic_error("a NormalisedImage is a view and is never stored");
        }};
    return t;
}

const pipeline::DataType& cell_counts_type() {
    static const pipeline::DataType t = stored_type<CellCounts, encode_cell_counts, decode_cell_counts>("CellCounts");
    return t;
}

const pipeline::DataType& templates_type() {
    static const pipeline::DataType t = stored_type<Templates, encode_templates, decode_templates>("Templates");
    return t;
}

const pipeline::DataType& discriminability_type() {
    static const pipeline::DataType t = stored_type<Discriminability, encode_discriminability, decode_discriminability>("Discriminability");
    return t;
}

const pipeline::DataType& trial_type() {
    static const pipeline::DataType t = stored_type<search::TrialRecord, search::encode_trial, search::decode_trial>("SearchTrial");
    return t;
}

const pipeline::DataType& detections_type() {
    static const pipeline::DataType t = stored_type<Detections, encode_detections, decode_detections>("Detections");
    return t;
}

namespace {

std::string group_code(std::uint8_t label) {
    return label >= 1 && label <= kGroupCount ? std::string(kGroups[label - 1u].code) : "label" + std::to_string(label);
}

std::vector<std::string> space_names() {
    std::vector<std::string> out;
    for (const SpaceInfo& s : all_spaces()) out.emplace_back(s.name);
    return out;
}

StageDef swatches_stage() {
    StageDef d;
    d.name = "swatches";
    d.version = "1";
    d.doc = "A synthetic labelled image of the twelve wheel colours, shaded and noisy";
    d.params = {
        {"width", ParamType::Int, 160, 8, 8192, {}, false, "image width in pixels"},
        {"height", ParamType::Int, 120, 6, 8192, {}, false, "image height in pixels"},
        {"seed", ParamType::Int, 1, 0, 9.0e15, {}, false, "noise seed"},
        {"shade_low", ParamType::Double, 0.35, 0.0, 1.0, {}, false, "darkest shading factor down each patch"},
        {"noise", ParamType::Double, 4.0, 0.0, 64.0, {}, false, "noise standard deviation, 8-bit units"},
    };
    d.output = &labelled_image_type();
    d.parse = [](const Json& j) -> std::any {
        return SwatchesParams{j.at("width").get<int>(), j.at("height").get<int>(), j.at("seed").get<std::uint64_t>(),
                              j.at("shade_low").get<double>(), j.at("noise").get<double>()};
    };
    d.run = [](const std::any& p, std::span<const Value>, const pipeline::JobContext&) {
        return pipeline::make_value(make_swatches(std::any_cast<const SwatchesParams&>(p)), labelled_image_type());
    };
    return d;
}

StageDef normalise_stage() {
    StageDef d;
    d.name = "normalise";
    d.version = "1";
    d.doc = "Original or pixel-wise normalised (R,G,B)/(R+G+B); a view, applied exactly inside convert";
    d.params = {{"mode", ParamType::Choice, "none", 0, 0, {"none", "pixelwise"}, false, "none | pixelwise"}};
    d.inputs = {&labelled_image_type()};
    d.output = &normalised_image_type();
    d.persist = false;
    d.parse = [](const Json& j) -> std::any { return j.at("mode").get<std::string>() == "pixelwise"; };
    d.run = [](const std::any& p, std::span<const Value> in, const pipeline::JobContext&) {
        auto image = std::static_pointer_cast<const LabelledImage>(in[0].data);
        // Sorted once for all the conversions of this image, original and
        // normalised (the view stays in memory while its consumers run).
        auto colours = shared_distinct_colours(image);
        NormalisedImage n{std::move(image), std::any_cast<bool>(p), std::move(colours)};
        return pipeline::make_value(std::move(n), normalised_image_type());
    };
    return d;
}

StageDef convert_stage() {
    StageDef d;
    d.name = "convert";
    d.version = "2";  // 2: compact cell-table encoding
    d.doc = "Joint counts of (colour cell, label) in one space at the finest bin count";
    d.params = {
        {"space", ParamType::Choice, Json(), 0, 0, space_names(), true, "colour space (case-insensitive)"},
        {"black", ParamType::Choice, "grey", 0, 0, {"grey", "zero"}, false, "black convention: grey-axis limit or zero"},
        {"bins", ParamType::Int, 128, 1, 256, {}, false, "finest bins per channel; coarser counts that divide it merge exactly"},
    };
    d.inputs = {&normalised_image_type()};
    d.output = &cell_counts_type();
    d.parse = [](const Json& j) -> std::any {
        ConvertParams p;
        p.space = *find_space(j.at("space").get<std::string>());
        p.black = j.at("black").get<std::string>() == "zero" ? BlackConvention::Zero : BlackConvention::Grey;
        p.bins = j.at("bins").get<int>();
        return p;
    };
    d.run = [](const std::any& p, std::span<const Value> in, const pipeline::JobContext&) {
        return pipeline::make_value(convert_counts(in[0].as<NormalisedImage>(), std::any_cast<const ConvertParams&>(p)),
                                    cell_counts_type());
    };
    d.results = pipeline::ResultTable{
        "convert_summary",
        {{"space", "TEXT"}, {"normalised", "INTEGER"}, {"bins", "INTEGER"}, {"pixels", "INTEGER"}, {"distinct_colours", "INTEGER"},
         {"cells", "INTEGER"}, {"singular_pixels", "INTEGER"}},
        [](const Value& v) {
            const auto& c = v.as<CellCounts>();
            std::int64_t distinct_cells = 0;
            for (std::size_t i = 0; i < c.cells.size(); ++i) distinct_cells += (i == 0 || c.cells[i] != c.cells[i - 1]) ? 1 : 0;
            return std::vector<std::vector<pipeline::Cell>>{
                {std::string(name(c.space)), std::int64_t{c.normalised}, std::int64_t{c.bins}, static_cast<std::int64_t>(c.pixels),
                 static_cast<std::int64_t>(c.distinct_colours), distinct_cells, static_cast<std::int64_t>(c.singular_pixels)}};
        },
        {}};
    return d;
}

StageDef template_stage() {
    StageDef d;
    d.name = "template";
    d.version = "1";
    d.doc = "One backprojection template per colour group: its pixels' cells in a reference image's counts";
    d.inputs = {&cell_counts_type()};
    d.output = &templates_type();
    d.parse = [](const Json&) -> std::any { return {}; };
    d.run = [](const std::any&, std::span<const Value> in, const pipeline::JobContext&) {
        return pipeline::make_value(make_templates(in[0].as<CellCounts>()), templates_type());
    };
    d.results = pipeline::ResultTable{
        "templates",
        {{"space", "TEXT"}, {"normalised", "INTEGER"}, {"colour", "TEXT"}, {"label", "INTEGER"}, {"pixels", "INTEGER"}, {"cells", "INTEGER"}},
        [](const Value& v) {
            const auto& t = v.as<Templates>();
            std::vector<std::vector<pipeline::Cell>> rows;
            for (const auto& c : t.colours)
                rows.push_back({std::string(name(t.space)), std::int64_t{t.normalised}, group_code(c.label), std::int64_t{c.label},
                                static_cast<std::int64_t>(c.pixels), static_cast<std::int64_t>(c.cells.size())});
            return rows;
        },
        {}};
    return d;
}

StageDef backproject_stage() {
    StageDef d;
    d.name = "backproject";
    d.version = "1";
    d.doc = "Histogram backprojection of every template over an image: TP, FP, FN at theta and average precision, per colour";
    d.params = {
        {"bins", ParamType::Int, Json(), 1, 256, {}, false, "bins per channel; must divide the conversion's finest bins (16, 32, 64, 128)"},
        {"theta", ParamType::Double, 0.1, 1e-9, 1.0, {}, false, "detected where the map, h / max h, is at least theta"},
    };
    d.inputs = {&cell_counts_type(), &templates_type()};
    d.output = &detections_type();
    d.parse = [](const Json& j) -> std::any { return BackprojectParams{j.at("bins").get<int>(), j.at("theta").get<double>()}; };
    d.run = [](const std::any& p, std::span<const Value> in, const pipeline::JobContext&) {
        return pipeline::make_value(detect(in[0].as<CellCounts>(), in[1].as<Templates>(), std::any_cast<const BackprojectParams&>(p)),
                                    detections_type());
    };
    d.results = pipeline::ResultTable{
        "backproject_counts",
        {{"space", "TEXT"},
         {"normalised", "INTEGER"},
         {"bins", "INTEGER"},
         {"theta", "REAL"},
         {"colour", "TEXT"},
         {"label", "INTEGER"},
         {"pixels", "INTEGER"},
         {"positives", "INTEGER"},
         {"tp", "INTEGER"},
         {"fp", "INTEGER"},
         {"fn", "INTEGER"},
         {"ap", "REAL"}},
        [](const Value& v) {
            const auto& det = v.as<Detections>();
            std::vector<std::vector<pipeline::Cell>> rows;
            for (const auto& c : det.colours)
                rows.push_back({std::string(name(det.space)), std::int64_t{det.normalised}, std::int64_t{det.bins}, det.theta,
                                group_code(c.label), std::int64_t{c.label}, static_cast<std::int64_t>(det.pixels), static_cast<std::int64_t>(c.positives),
                                static_cast<std::int64_t>(c.tp), static_cast<std::int64_t>(c.fp), static_cast<std::int64_t>(c.fn), c.ap});
            return rows;
        },
        db::detectability_views()};
    return d;
}

StageDef cluster_stage() {
    StageDef d;
    d.name = "cluster";
    d.version = "2";  // 2: the cells' distances in single precision (scores move by < 1e-9)
    d.doc = "EM clustering of an image's colours (one cluster per group present): silhouettes of the clustering and the ground truth, ARI, NMI";
    d.params = {
        {"clusters", ParamType::Int, 0, 0, 255, {}, false, "mixture components; 0: one per colour group present"},
        {"background", ParamType::Bool, false, 0, 0, {}, false, "cluster background pixels too (as one more group)"},
        {"max_iter", ParamType::Int, 100, 1, 100000, {}, false, "EM iterations at most"},
        {"tol", ParamType::Double, 1e-3, 0.0, 1e9, {}, false, "stop when the mean log-likelihood changes by less"},
        {"reg_covar", ParamType::Double, 1e-6, 0.0, 1.0, {}, false, "added to each covariance's diagonal (features in [0, 1])"},
        {"seed", ParamType::Int, 0, 0, 9.0e15, {}, false, "k-means++ seeding"},
        {"restarts", ParamType::Int, 1, 1, 1000, {}, false, "fits from seeds seed, seed + 1, ...; the most likely is kept"},
    };
    d.inputs = {&cell_counts_type()};
    d.output = &discriminability_type();
    d.parse = [](const Json& j) -> std::any {
        ClusterParams p;
        p.clusters = j.at("clusters").get<int>();
        p.background = j.at("background").get<bool>();
        p.max_iter = j.at("max_iter").get<int>();
        p.tol = j.at("tol").get<double>();
        p.reg_covar = j.at("reg_covar").get<double>();
        p.seed = j.at("seed").get<std::uint64_t>();
        p.restarts = j.at("restarts").get<int>();
        return p;
    };
    d.run = [](const std::any& a, std::span<const Value> in, const pipeline::JobContext&) {
        const auto& p = std::any_cast<const ClusterParams&>(a);
        return pipeline::make_value(discriminability(cell_features(in[0].as<CellCounts>(), p.background), p), discriminability_type());
    };
    d.results = pipeline::ResultTable{
        "cluster_scores",
        {{"space", "TEXT"},
         {"normalised", "INTEGER"},
         {"bins", "INTEGER"},
         {"pixels", "INTEGER"},
         {"points", "INTEGER"},
         {"groups", "INTEGER"},
         {"clusters", "INTEGER"},
         {"silhouette_em", "REAL"},
         {"silhouette_gt", "REAL"},
         {"ari", "REAL"},
         {"nmi", "REAL"},
         {"log_likelihood", "REAL"},
         {"iterations", "INTEGER"},
         {"converged", "INTEGER"},
         {"seed", "INTEGER"}},
        [](const Value& v) {
            const auto& r = v.as<Discriminability>();
            return std::vector<std::vector<pipeline::Cell>>{{std::string(name(r.space)), std::int64_t{r.normalised}, std::int64_t{r.bins},
                                                             static_cast<std::int64_t>(r.pixels), static_cast<std::int64_t>(r.points),
                                                             std::int64_t{r.groups}, std::int64_t{r.clusters}, r.silhouette_em, r.silhouette_gt,
                                                             r.ari, r.nmi, r.log_likelihood, std::int64_t{r.iterations},
                                                             std::int64_t{r.converged}, static_cast<std::int64_t>(r.seed)}};
        },
        db::discriminability_views()};
    return d;
}

StageDef photo_stage() {
    StageDef d;
    d.name = "photo";
    d.version = "1";
    d.doc = "A real photograph and its label mask: <dataset>/images/<name>.* and <dataset>/labels/<name>.png (docs/datasets.md)";
    d.params = {{"image", ParamType::Path, Json(), 0, 0, {}, false, "the photo; its mask is ../labels/<name>.png beside images/"}};
    d.output = &labelled_image_type();
    d.parse = [](const Json& j) -> std::any { return std::filesystem::path(j.at("image").get<std::string>()); };
    d.key_files = [](const Json& j) { return std::vector<std::string>{label_path_for(j.at("image").get<std::string>()).string()}; };
    d.run = [](const std::any& p, std::span<const Value>, const pipeline::JobContext&) {
        const auto& image = std::any_cast<const std::filesystem::path&>(p);
        return pipeline::make_value(read_photo(image, label_path_for(image)), labelled_image_type());
    };
    d.results = pipeline::ResultTable{
        "photo_summary",
        {{"width", "INTEGER"}, {"height", "INTEGER"}, {"labelled_pixels", "INTEGER"}, {"groups", "INTEGER"}},
        [](const Value& v) {
            const auto& img = v.as<LabelledImage>();
            std::array<bool, 256> seen{};
            for (int y = 0; y < img.labels.rows; ++y)
                for (int x = 0; x < img.labels.cols; ++x) seen[img.labels.at<std::uint8_t>(y, x)] = true;
            std::int64_t groups = 0;
            for (int l = 1; l < 256; ++l) groups += seen[static_cast<std::size_t>(l)];
            return std::vector<std::vector<pipeline::Cell>>{{std::int64_t{img.rgb.cols}, std::int64_t{img.rgb.rows},
                                                             static_cast<std::int64_t>(cv::countNonZero(img.labels)), groups}};
        },
        {}};
    return d;
}

StageDef chart_patches_stage() {
    StageDef d;
    d.name = "chart_patches";
    d.version = "1";
    d.doc = "A colour-chart photo labelled by patch rectangles the user gives (for templates from their own chart)";
    d.params = {
        {"image", ParamType::Path, Json(), 0, 0, {}, false, "the chart photo"},
        {"patches", ParamType::String, Json(), 0, 0, {}, false, "'code x y w h; ...': a colour group code and a rectangle a patch"},
    };
    d.output = &labelled_image_type();
    d.parse = [](const Json& j) -> std::any {
        try {
            return std::make_pair(std::filesystem::path(j.at("image").get<std::string>()), parse_chart_patches(j.at("patches").get<std::string>()));
        } catch (const std::invalid_argument& e) {
            throw pipeline::ParamError("patches", e.what());
        }
    };
    d.run = [](const std::any& a, std::span<const Value>, const pipeline::JobContext&) {
        const auto& [image, patches] = std::any_cast<const std::pair<std::filesystem::path, std::vector<ChartPatch>>&>(a);
        return pipeline::make_value(read_chart_patches(image, patches), labelled_image_type());
    };
    return d;
}

StageDef chart_reference_stage() {
    StageDef d;
    d.name = "chart_reference";
    d.version = "1";
    d.doc = "The ColorChecker Classic's 18 chromatic patches at their published sRGB values, each labelled with its colour group";
    d.params = {{"size", ParamType::Int, 32, 1, 1024, {}, false, "pixels a side of each patch"}};
    d.output = &labelled_image_type();
    d.parse = [](const Json& j) -> std::any { return j.at("size").get<int>(); };
    d.run = [](const std::any& a, std::span<const Value>, const pipeline::JobContext&) {
        return pipeline::make_value(colorchecker_image(std::any_cast<int>(a)), labelled_image_type());
    };
    return d;
}

struct SearchStageParams {
    search::OfficeParams office;
    int start = 0;
    search::SearchParams search;
};

StageDef search_stage() {
    StageDef d;
    d.name = "search";
    d.version = "2";
    d.doc = "One trial of the colour-guided visual search: a robot in a seeded office looks for one target (docs/search.md)";
    std::vector<std::string> targets, spaces = space_names();
    for (const auto& t : search::target_infos()) targets.emplace_back(t.name);
    spaces.emplace_back("none");
    d.params = {
        {"seed", ParamType::Int, 1, 0, 9.0e15, {}, false, "the office"},
        {"configuration", ParamType::Int, 0, 0, 1000000, {}, false, "target placement: target t in slot t + configuration mod 6"},
        {"start", ParamType::Int, 0, 0, 3, {}, false, "start pose"},
        {"target", ParamType::Choice, Json(), 0, 0, targets, false, "what to find"},
        {"space", ParamType::Choice, Json(), 0, 0, spaces, true, "colour space guiding and recognising; none: the no-colour baseline"},
        {"normalised", ParamType::Bool, false, 0, 0, {}, false, "pixel-wise normalised images (the primed spaces)"},
        {"bins", ParamType::Int, 64, 1, 256, {}, false, "template bins a channel"},
        {"width", ParamType::Int, 320, 8, 4096, {}, false, "robot camera width"},
        {"height", ParamType::Int, 256, 8, 4096, {}, false, "robot camera height"},
        {"bias", ParamType::Double, 0.005, 0.0, 1.0, {}, false,
         "colour cue: probability a ZED pixel (1280 x 1024) of full backprojection beyond recognition range adds to its voxel"},
        {"cue_range", ParamType::Double, 12.0, 3.0, 100.0, {}, false, "colour cue: surfaces seen up to this far (m) count"},
        {"time_cap", ParamType::Double, 1200.0, 1.0, 1e6, {}, false, "give up after this many seconds"},
    };
    d.output = &trial_type();
    d.parse = [](const Json& j) -> std::any {
        SearchStageParams p;
        p.office.seed = j.at("seed").get<std::uint64_t>();
        p.office.configuration = j.at("configuration").get<int>();
        p.start = j.at("start").get<int>();
        const std::string target = j.at("target").get<std::string>();
        for (std::size_t t = 0; t < search::kTargets; ++t)
            if (target == search::target_infos()[t].name) p.search.target = static_cast<int>(t);
        const std::string space = j.at("space").get<std::string>();
        if (space != "none") p.search.space = *find_space(space);
        p.search.normalised = j.at("normalised").get<bool>();
        if (space == "none" && p.search.normalised) throw pipeline::ParamError("normalised", "the no-colour baseline has no normalisation");
        p.search.bins = j.at("bins").get<int>();
        p.search.width = j.at("width").get<int>();
        p.search.height = j.at("height").get<int>();
        p.search.time_cap = j.at("time_cap").get<double>();
        p.search.bias = j.at("bias").get<double>();
        p.search.cue_range = j.at("cue_range").get<double>();
        return p;
    };
    d.run = [](const std::any& a, std::span<const Value>, const pipeline::JobContext&) {
        const auto& p = std::any_cast<const SearchStageParams&>(a);
        const search::Office office = search::make_office(p.office);
        const search::SearchResult r = search::run_search(office, p.start, p.search);
        return pipeline::make_value(search::record_of(r, p.search.target, p.office.configuration, p.start, p.search), trial_type());
    };
    d.results = pipeline::ResultTable{
        "search_trials",
        {{"target", "TEXT"},
         {"space", "TEXT"},
         {"normalised", "INTEGER"},
         {"configuration", "INTEGER"},
         {"start", "INTEGER"},
         {"found", "INTEGER"},
         {"time", "REAL"},
         {"path_length", "REAL"},
         {"looks", "INTEGER"},
         {"first_in_view", "INTEGER"},
         {"cue", "REAL"},
         {"cue_on_target", "REAL"}},
        [](const Value& v) {
            const auto& t = v.as<search::TrialRecord>();
            return std::vector<std::vector<pipeline::Cell>>{{std::string(search::target_infos()[static_cast<std::size_t>(t.target)].name),
                                                             t.space ? std::string(name(*t.space)) : std::string("none"), std::int64_t{t.normalised},
                                                             std::int64_t{t.configuration}, std::int64_t{t.start}, std::int64_t{t.found}, t.time,
                                                             t.path_length, std::int64_t{t.looks}, std::int64_t{t.first_in_view}, t.cue,
                                                             t.cue_on_target}};
        },
        db::search_views()};
    return d;
}

struct RenderParams {
    render::StudySceneParams scene;
    render::RenderOptions options;
};

StageDef render_stage() {
    StageDef d;
    d.name = "render";
    d.version = "2";  // 2: 16-ray packets (supersampled silhouettes may differ from 1 by float rounding)
    d.doc = "The study's synthetic scene: 12 objects of one shape, one camera pose, one of 132 lightings (docs/scenes.md)";
    d.params = {
        {"shape", ParamType::Choice, Json(), 0, 0, {"sphere", "cylinder", "cube"}, false, "the objects' shape"},
        {"camera", ParamType::Int, Json(), 0, 11, {}, false, "camera pose on the 3 m circle"},
        {"lighting", ParamType::Int, Json(), 0, 131, {}, false, "0-11 directional, 12-131 point (position, rotation, intensity)"},
        {"material", ParamType::Choice, "mixed", 0, 0, {"mixed", "matte", "glossy"}, false, "mixed: every other object glossy"},
        {"width", ParamType::Int, 1280, 8, 8192, {}, false, "image width"},
        {"height", ParamType::Int, 1024, 8, 8192, {}, false, "image height"},
        {"supersample", ParamType::Int, 1, 1, 8, {}, false, "n x n colour samples a pixel"},
        {"shadows", ParamType::Bool, true, 0, 0, {}, false, "cast shadow rays"},
    };
    d.output = &labelled_image_type();
    d.parse = [](const Json& j) -> std::any {
        RenderParams p;
        // Both names were validated against the choices above.
        p.scene.shape = *render::study_shape_from_name(j.at("shape").get<std::string>());
        p.scene.material = *render::study_material_from_name(j.at("material").get<std::string>());
        p.scene.camera = j.at("camera").get<int>();
        p.scene.lighting = j.at("lighting").get<int>();
        p.scene.width = j.at("width").get<int>();
        p.scene.height = j.at("height").get<int>();
        p.options.supersample = j.at("supersample").get<int>();
        p.options.shadows = j.at("shadows").get<bool>();
        return p;
    };
    d.run = [](const std::any& a, std::span<const Value>, const pipeline::JobContext&) {
        const auto& p = std::any_cast<const RenderParams&>(a);
        return pipeline::make_value(render::render_scene(render::study_scene(p.scene), p.options).image, labelled_image_type());
    };
    d.results = pipeline::ResultTable{
        "render_summary", {{"pixels", "INTEGER"}, {"labelled_pixels", "INTEGER"}}, [](const Value& v) {
            const auto& img = v.as<LabelledImage>();
            return std::vector<std::vector<pipeline::Cell>>{
                {static_cast<std::int64_t>(img.labels.total()), static_cast<std::int64_t>(cv::countNonZero(img.labels))}};
        },
        {}};
    return d;
}

}  // namespace

void register_stages(pipeline::StageRegistry& registry) {
    registry.add(render_stage());
    registry.add(swatches_stage());
    registry.add(photo_stage());
    registry.add(chart_patches_stage());
    registry.add(chart_reference_stage());
    registry.add(normalise_stage());
    registry.add(convert_stage());
    registry.add(template_stage());
    registry.add(backproject_stage());
    registry.add(cluster_stage());
    registry.add(search_stage());
}

}  // namespace chromasweep::cli
