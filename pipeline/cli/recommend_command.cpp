#include "pipeline/cli/recommend_command.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "pipeline/key.hpp"
#include "pipeline/report/common.hpp"
#include "pipeline/report/confidence.hpp"
#include "pipeline/report/html_report.hpp"
#include "pipeline/scaleout/run_folder.hpp"
#include "stages/annotations/annotated_photo.hpp"
#include "stages/annotations/annotations.hpp"
#include "stages/colour/space.hpp"

namespace chromasweep::cli {
namespace {

namespace fs = std::filesystem;
using annotations::Format;
using OJson = nlohmann::ordered_json;

// A problem with the user's files or options: exit 2, nothing run or written.
struct BadInput : std::runtime_error {
    using std::runtime_error::runtime_error;
};

const char* format_name(Format f) {
    switch (f) {
        case Format::Png:
            return "png";
        case Format::Voc:
            return "voc";
        case Format::Labelme:
            return "labelme";
        case Format::Coco:
            return "coco";
    }
    return "?";
}

// The images of a dataset folder: DIR/images, VOC's DIR/JPEGImages, else DIR itself; sorted.
struct Listing {
    fs::path root, images_dir;
    std::vector<fs::path> images;
};

Listing list_images(const fs::path& root_in) {
    std::error_code ec;
    if (!fs::is_directory(root_in, ec))
        throw BadInput(root_in.string() + ": no such dataset folder");
    Listing l;
    l.root = fs::weakly_canonical(fs::absolute(root_in));
    l.images_dir = fs::is_directory(l.root / "images", ec)       ? l.root / "images"
                   : fs::is_directory(l.root / "JPEGImages", ec) ? l.root / "JPEGImages"
                                                                 : l.root;
    l.images = annotations::list_photos(l.images_dir);
    if (l.images.empty())
        throw BadInput(l.images_dir.string() +
                       ": no photos here (PNG, JPEG, TIFF, BMP or WebP files, in DATASET/images/, "
                       "DATASET/JPEGImages/ or DATASET/)");
    return l;
}

// A COCO file's first bytes hold one of its top-level keys (whichever comes
// first; the others may follow a long array), and no LabelMe "shapes".
bool looks_like_coco(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::string head(65536, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<std::size_t>(in.gcount()));
    const bool coco_key = head.find("\"images\"") != std::string::npos ||
                          head.find("\"annotations\"") != std::string::npos ||
                          head.find("\"categories\"") != std::string::npos;
    return coco_key && head.find("\"shapes\"") == std::string::npos;
}

// PNG colour type 3: a palette image (a VOC mask), else an index mask.
bool is_palette_png(const fs::path& p) {
    const auto png = png_info(p.string());
    return png && png->colour_type == 3;
}

struct Dataset {
    Listing listing;
    Format format = Format::Png;
    fs::path annotations, classes;
    std::string how;  // how the format was found, for the output
};

Dataset find_dataset(const RecommendArgs& a) {
    Dataset d;
    d.listing = list_images(a.dataset);
    const fs::path& root = d.listing.root;
    std::error_code ec;
    auto given = [&](const std::string& p) { return fs::weakly_canonical(fs::absolute(p)); };
    if (!a.annotations.empty()) {
        d.annotations = given(a.annotations);
        if (!fs::is_regular_file(d.annotations, ec))
            throw BadInput(d.annotations.string() + ": no such COCO file (--annotations)");
    }
    if (!a.format.empty()) {
        static const std::map<std::string, Format> kFormats = {{"png", Format::Png},
                                                               {"voc", Format::Voc},
                                                               {"labelme", Format::Labelme},
                                                               {"coco", Format::Coco}};
        const auto it = kFormats.find(a.format);
        if (it == kFormats.end())
            throw BadInput("--format " + a.format + ": one of png, voc, labelme, coco");
        d.format = it->second;
        d.how = "--format " + a.format;
    } else if (!d.annotations.empty()) {
        d.format = Format::Coco;
        d.how = "a COCO file was given";
    } else {
        const fs::path& first = d.listing.images.front();
        const std::string stem = first.stem().string();
        std::vector<fs::path> coco_files;
        for (const auto& e :
             fs::directory_iterator(root, ec))  // annotations.json is taken for COCO by its name:
                                                // its own errors will say what is wrong
            if (e.is_regular_file(ec) && e.path().extension() == ".json" &&
                e.path().filename() != "classes.json" &&
                (e.path().filename() == "annotations.json" || looks_like_coco(e.path())))
                coco_files.push_back(e.path());
        if (fs::is_directory(root / "annotations", ec))
            for (const auto& e : fs::directory_iterator(root / "annotations", ec))
                if (e.is_regular_file(ec) && e.path().extension() == ".json" &&
                    looks_like_coco(e.path()))
                    coco_files.push_back(e.path());
        if (coco_files.size() > 1) {
            std::string names;
            for (const auto& f : coco_files) names += (names.empty() ? "" : ", ") + f.string();
            throw BadInput(root.string() + ": several COCO files (" + names +
                           "): name one with --annotations");
        }
        if (coco_files.size() == 1) {
            d.format = Format::Coco;
            d.annotations = coco_files.front();
            d.how = "found the COCO file " + d.annotations.filename().string();
        } else if (fs::exists(first.parent_path() / (stem + ".json"), ec) ||
                   fs::exists(root / "labels" / (stem + ".json"), ec)) {
            d.format = Format::Labelme;
            d.how = "found LabelMe files (" + stem + ".json)";
        } else if (fs::exists(root / "SegmentationClass" / (stem + ".png"), ec)) {
            d.format = Format::Voc;
            d.how = "found SegmentationClass/";
        } else if (fs::exists(root / "labels" / (stem + ".png"), ec)) {
            // Every mask's kind, not the first's: a palette PNG among index masks would
            // otherwise name every class by VOC's list.
            const fs::path* palette = nullptr;
            const fs::path* index = nullptr;
            std::vector<fs::path> masks;
            for (const auto& image : d.listing.images)
                masks.push_back(root / "labels" / (image.stem().string() + ".png"));
            for (const auto& m : masks) {
                if (!fs::exists(m, ec)) continue;  // the checks name a missing mask
                (is_palette_png(m) ? palette : index) = &m;
                if (palette && index) break;
            }
            if (palette && index)
                throw BadInput(root.string() + "/labels: a mix of palette PNGs (" +
                               palette->filename().string() + ", Pascal VOC) and index masks (" +
                               index->filename().string() +
                               "): make them one kind, or say which with --format");
            d.format = palette ? Format::Voc : Format::Png;
            d.how = d.format == Format::Voc ? "labels/ holds palette PNGs (Pascal VOC)"
                                            : "labels/ holds index PNGs";
        } else {
            throw BadInput(first.string() +
                           ": no annotations found for it (looked for a COCO file in " +
                           root.string() + ", " + stem + ".json beside it or in labels/, " +
                           "labels/" + stem + ".png, SegmentationClass/" + stem +
                           ".png); say where with --format and --annotations");
        }
    }
    if (d.format == Format::Coco && d.annotations.empty()) {
        if (fs::is_regular_file(root / "annotations.json", ec))
            d.annotations = root / "annotations.json";
        else
            throw BadInput(root.string() +
                           ": --format coco needs the COCO file: --annotations FILE (or "
                           "DATASET/annotations.json)");
    }
    if (d.format != Format::Coco && !d.annotations.empty())
        throw BadInput("--annotations is the COCO file of --format coco, not of " +
                       std::string(format_name(d.format)));
    if (!a.classes.empty()) {
        d.classes = given(a.classes);
        if (!fs::is_regular_file(d.classes, ec))
            throw BadInput(d.classes.string() + ": no such classes file (--classes)");
    } else if (fs::exists(root / "classes.json", ec)) {
        if (!fs::is_regular_file(root / "classes.json", ec))
            throw BadInput((root / "classes.json").string() +
                           ": not a file (a classes file is JSON)");
        d.classes = root / "classes.json";
    }
    return d;
}

// A name as a message shows it: control characters as \xNN.
std::string printable(const std::string& s) {
    std::string out;
    for (unsigned char ch : s) {
        if (ch < 0x20 || ch == 0x7f) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\x%02x", ch);
            out += buf;
        } else {
            out += static_cast<char>(ch);
        }
    }
    return out;
}

// LabelMe without a classes file: one made from the labels the files use,
// kept beside the database (written only once the run goes ahead); a rerun
// keeps every value it gave and adds new labels after them, so adding photos
// moves no class.
ClassSet labelme_classes(const Dataset& d, const std::vector<fs::path>& images,
                         const fs::path& kept) {
    annotations::PhotoSource s;
    s.format = Format::Labelme;
    ClassSet set;
    std::error_code ec;
    if (fs::exists(kept, ec)) set = annotations::read_classes_file(kept);
    std::map<std::string, fs::path> labels;  // label -> the first file that uses it
    for (const auto& image : images) {
        s.image = image;
        const fs::path json = annotations::annotation_path(s);
        if (!fs::exists(json, ec))
            throw BadInput(json.string() + ": no LabelMe file for " + image.filename().string());
        for (const std::string& l : annotations::labelme_labels(json)) labels.emplace(l, json);
    }
    for (const auto& [l, file] :
         labels)  // new labels in name order, after the values already given
        if (!set.find(l)) {
            const int next = set.classes.empty() ? 1 : set.classes.back().value + 1;
            if (next > 254)
                throw BadInput(d.listing.root.string() + ": more than 254 LabelMe labels");
            set.classes.push_back({static_cast<std::uint8_t>(next), l, std::nullopt});
            try {
                check_classes(set);
            } catch (const std::invalid_argument& e) {
                throw BadInput(file.string() + ": label '" + printable(l) +
                               "' cannot name a class: " + printable(e.what()));
            }
        }
    if (set.classes.empty())
        throw BadInput(d.listing.images_dir.string() + ": the LabelMe files label no shapes");
    return set;
}

// "a.png\n# comment\nb.png": names of the dataset's photos.
std::vector<fs::path> read_list(const fs::path& list, const Listing& l) {
    std::ifstream in(list);
    if (!in) throw BadInput(list.string() + ": cannot read the training list");
    std::vector<fs::path> out;
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
        line.erase(0, line.find_first_not_of(" \t\r"));
        line.erase(line.find_last_not_of(" \t\r") + 1);
        if (line.empty() || line[0] == '#') continue;
        const fs::path p = l.images_dir / fs::path(line).filename();
        if (std::find(l.images.begin(), l.images.end(), p) == l.images.end())
            throw BadInput(list.string() + ": line " + std::to_string(n) + ": '" + line +
                           "' is not a photo of " + l.images_dir.string());
        if (const auto seen = std::find(out.begin(), out.end(), p); seen != out.end())
            throw BadInput(list.string() + ": line " + std::to_string(n) + ": '" + line +
                           "' is listed twice");
        out.push_back(p);
    }
    if (out.empty()) throw BadInput(list.string() + ": the training list names no photo");
    return out;
}

std::vector<std::string> split_list(const std::string& text) {
    std::vector<std::string> out;
    std::stringstream ss(text);
    for (std::string item; std::getline(ss, item, ',');) {
        item.erase(0, item.find_first_not_of(" "));
        item.erase(item.find_last_not_of(" ") + 1);
        if (!item.empty()) out.push_back(item);
    }
    return out;
}

std::vector<std::string> space_list(const std::string& text, const pipeline::StageRegistry& reg) {
    std::vector<std::string> out;
    if (text == "study" || text == "all") {
        for (const SpaceInfo& s : text == "study" ? study_spaces() : all_spaces()) out.emplace_back(s.name);
        return out;
    }
    const pipeline::ParamSpec* spec = reg.find("convert")->param("space");
    for (const std::string& s : split_list(text)) {
        std::string error;
        const pipeline::Json v = pipeline::validate_param_value(*spec, s, ".", error);
        if (!error.empty()) throw BadInput("--spaces " + s + ": " + error);
        if (std::find(out.begin(), out.end(), v.get<std::string>()) == out.end())
            out.push_back(v.get<std::string>());
    }
    if (out.empty()) throw BadInput("--spaces: study, all, or a list such as Lab,HSV,rg");
    return out;
}

std::vector<int> bins_list(const std::string& text) {
    std::vector<int> out;
    for (const std::string& s : split_list(text)) {
        int b = 0;
        try {
            std::size_t used = 0;
            b = std::stoi(s, &used);
            if (used != s.size()) b = 0;
        } catch (const std::exception&) {
        }
        if (b < 1 || 128 % b != 0)
            throw BadInput("--bins " + s +
                           ": a bin count divides the conversions' 128 (1, 2, 4, ..., 128)");
        if (std::find(out.begin(), out.end(), b) == out.end()) out.push_back(b);
    }
    if (out.empty()) throw BadInput("--bins: a list such as 16,32,64,128");
    return out;
}

std::string experiment_name(const fs::path& root) {
    std::string name = "recommend-";
    for (char ch : root.filename().string())
        name +=
            (std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.')
                ? ch
                : '_';
    return name;
}

std::string joined(const std::vector<std::string>& v, const char* sep = ", ") {
    std::string out;
    for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
    return out;
}

// The photo node's fixed parameters.
OJson photo_params(const Dataset& d) {
    OJson p = OJson::object();
    if (d.format != Format::Png) p["format"] = format_name(d.format);
    if (d.format == Format::Coco) p["annotations"] = d.annotations.string();
    if (!d.classes.empty()) p["classes"] = d.classes.string();
    return p;
}

// normalise and convert nodes reading `from`, named prefix + normalise/convert.
void add_conversions(OJson& nodes, const std::string& prefix, const std::string& from,
                     const std::vector<std::string>& spaces) {
    nodes[prefix + "normalise"] = {
        {"stage", "normalise"}, {"inputs", {from}}, {"sweep", {{"mode", {"none", "pixelwise"}}}}};
    nodes[prefix + "convert"] = {
        {"stage", "convert"}, {"inputs", {prefix + "normalise"}}, {"sweep", {{"space", spaces}}}};
}

std::string interval(const report::RankedConfig& r, int digits = 3) {
    return report::fixed(r.value, digits) + " [" + report::fixed(r.lo, digits) + ", " +
           report::fixed(r.hi, digits) + "]";
}

// "XYZ' 0.612 [0.55, 0.66], rg' 0.60 [...]" for the tied group, best first.
std::string tied_with_intervals(const std::vector<const report::RankedConfig*>& rows,
                                std::size_t at_most = 6) {
    std::vector<const report::RankedConfig*> tied;
    for (const auto* r : rows)
        if (r->tied) tied.push_back(r);
    std::sort(tied.begin(), tied.end(), [](const auto* a, const auto* b) {
        return a->value != b->value
                   ? (a->lower_is_better ? a->value < b->value : a->value > b->value)
                   : a->label < b->label;
    });
    std::string out;
    for (std::size_t i = 0; i < tied.size() && i < at_most; ++i)
        out += (i ? ", " : "") + tied[i]->label + " " + interval(*tied[i]);
    if (tied.size() > at_most) out += ", and " + std::to_string(tied.size() - at_most) + " more";
    return out + " (" + std::to_string(tied.size()) + " of " + std::to_string(rows.size()) +
           " tied)";
}

const report::RankedConfig* best_of(const std::vector<const report::RankedConfig*>& rows) {
    const report::RankedConfig* best = nullptr;
    for (const auto* r : rows)
        if (r->rank == 1 && (!best || r->label < best->label)) best = r;
    return best;
}

// What normalisation does for one ranking: the best original and the best
// normalised configuration, and whether they are told apart.
std::string normalisation_effect(const std::vector<const report::RankedConfig*>& combined) {
    const report::RankedConfig *orig = nullptr, *norm = nullptr;
    for (const auto* r : combined) {
        auto& slot = r->normalised ? norm : orig;
        if (!slot || r->value > slot->value || (r->value == slot->value && r->label < slot->label))
            slot = r;
    }
    if (!orig || !norm) return "";
    if (orig->tied && norm->tied)
        return "normalisation makes no real difference (best original " + orig->label +
               " and normalised " + norm->label + " tied)";
    if (norm->tied)
        return "normalisation helps (" + norm->label + " " + report::fixed(norm->value) +
               " vs the best original, " + orig->label + " " + report::fixed(orig->value) +
               ", not tied)";
    return "normalisation hurts (" + orig->label + " " + report::fixed(orig->value) +
           " vs the best normalised, " + norm->label + " " + report::fixed(norm->value) +
           ", not tied)";
}

}  // namespace

int fold_of_name(const std::string& file_name, std::uint64_t seed, int folds) {
    pipeline::KeyHasher h;
    h.add("chromasweep-fold/1").add(std::to_string(seed)).add(file_name);
    const pipeline::Key k = h.finish();
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v = v << 8 | k.bytes[static_cast<std::size_t>(i)];
    return static_cast<int>(v % static_cast<std::uint64_t>(folds));
}

int recommend_command(const RecommendArgs& a, const Common& common,
                      const pipeline::StageRegistry& reg,
                      const std::vector<report::Section>& sections) {
    Common c = common;
    Dataset d;
    std::vector<fs::path> photos, train;  // scored; the split's training photos
    fs::path chart;
    FoldPlan folds;
    std::string protocol;
    fs::path out_dir, db_path, manifest_path;
    fs::path kept_classes, scratch;  // LabelMe without a classes file: the one kept beside the
                                     // database, and the copy checked
    std::string made_classes;
    Dataset train_d;  // --train DIR: the training folder, with its own annotations
    bool train_folder = false;
    struct RemoveScratch {
        fs::path& file;
        ~RemoveScratch() {
            std::error_code ec;
            if (!file.empty()) fs::remove(file, ec);
        }
    } remove_scratch{scratch};
    std::vector<std::string> spaces;
    std::vector<int> bins;
    try {
        if (!a.train.empty() && !a.chart.empty())
            throw BadInput("--train and --chart are two ways to make templates: give one");
        d = find_dataset(a);
        spaces = space_list(a.spaces, reg);
        bins = bins_list(a.bins);
        const std::string name = experiment_name(d.listing.root);
        out_dir = a.out.empty() ? fs::path("results") / name : fs::path(a.out);
        db_path = c.db.empty() ? out_dir / "recommend.sqlite" : fs::path(c.db);
        manifest_path = db_path.parent_path() / (db_path.stem().string() + ".manifest.json");
        photos = d.listing.images;
        std::error_code ec;
        if (!a.chart.empty()) {
            chart = d.listing.images_dir / a.chart;
            if (!fs::exists(chart, ec))
                for (const auto& p : photos)
                    if (p.stem() == a.chart) chart = p;
            if (std::find(photos.begin(), photos.end(), chart) == photos.end())
                throw BadInput("--chart " + a.chart + ": not a photo of " +
                               d.listing.images_dir.string());
            photos.erase(std::find(photos.begin(), photos.end(), chart));
            protocol = "templates from the labelled patches of the chart photo " +
                       chart.filename().string() + " (not scored)";
        } else if (!a.train.empty()) {
            if (fs::is_directory(a.train, ec)) {
                RecommendArgs ta = a;
                ta.dataset = a.train;
                train_d = find_dataset(ta);
                train_folder = true;
                if (train_d.format != d.format)
                    throw BadInput(a.train + ": the training folder's annotations are " +
                                   format_name(train_d.format) + ", the dataset's " +
                                   format_name(d.format));
                train = train_d.listing.images;
                protocol = "templates from the training folder " + train_d.listing.root.string() +
                           " (" + std::to_string(train.size()) +
                           " photos), every photo of the dataset scored";
            } else {
                train = read_list(a.train, d.listing);
                for (const auto& t : train)
                    photos.erase(std::remove(photos.begin(), photos.end(), t), photos.end());
                protocol = "templates from the " + std::to_string(train.size()) +
                           " photos listed in " + a.train + ", the other " +
                           std::to_string(photos.size()) + " scored";
            }
        } else {
            int k = 0;
            if (a.folds == "loo")
                k = 0;
            else {
                try {
                    std::size_t used = 0;
                    k = std::stoi(a.folds, &used);
                    if (used != a.folds.size()) k = -1;
                } catch (const std::exception&) {
                    k = -1;
                }
                if (k < 2)
                    throw BadInput("--folds " + a.folds +
                                   ": 2 or more folds, or loo (leave-one-out)");
            }
            const int n = static_cast<int>(photos.size());
            if (n < 2)
                throw BadInput(
                    d.listing.images_dir.string() +
                    ": cross-validation needs 2 or more photos (give --train or --chart for one)");
            folds.leave_one_out = k == 0 || n < 2 * k;
            folds.folds = folds.leave_one_out ? n : k;
            for (int i = 0; i < n; ++i)
                folds.fold_of.push_back(
                    folds.leave_one_out
                        ? i
                        : fold_of_name(photos[static_cast<std::size_t>(i)].filename().string(),
                                       a.seed, k));
            if (!folds.leave_one_out &&
                std::all_of(folds.fold_of.begin(), folds.fold_of.end(),
                            [&](int f) { return f == folds.fold_of.front(); }))
                throw BadInput(
                    "all " + std::to_string(n) + " photos fall in fold " +
                    std::to_string(folds.fold_of.front()) + " with --seed " +
                    std::to_string(a.seed) +
                    ": no fold would have training photos; give another --seed, or --folds loo");
            if (folds.leave_one_out) {
                protocol =
                    "leave-one-out cross-validation over the " + std::to_string(n) + " photos" +
                    (k == 0
                         ? std::string()
                         : " (fewer than 2 photos a fold with " + std::to_string(k) + " folds)") +
                    ": each photo scored with templates from all the others";
            } else {
                std::vector<int> size(static_cast<std::size_t>(k), 0);
                for (int f : folds.fold_of) ++size[static_cast<std::size_t>(f)];
                std::string sizes;
                for (int s : size) sizes += (sizes.empty() ? "" : ", ") + std::to_string(s);
                protocol = std::to_string(k) + "-fold cross-validation (folds of " + sizes +
                           " photos, from a hash of each file name with seed " +
                           std::to_string(a.seed) +
                           "): each photo scored with templates from the other folds' photos only";
            }
        }
        if (photos.empty())
            throw BadInput(d.listing.images_dir.string() + ": no photo is left to score");
        if ((!a.train.empty() || !a.chart.empty()) && a.folds_given)
            throw BadInput(
                "--folds is cross-validation's; --train and --chart make the templates another "
                "way: give one");
        // A training photo that is also scored (the same file, or the same bytes) would put its own
        // pixels in its templates.
        if (!train.empty()) {
            std::map<std::string, fs::path> scored;
            for (const auto& p : photos) scored.emplace(pipeline::hash_file(p.string()).hex(), p);
            for (const auto& t : train) {
                const auto it = scored.find(pipeline::hash_file(t.string()).hex());
                if (it != scored.end())
                    throw BadInput(t.string() + ": this training photo is also scored (" +
                                   it->second.string() +
                                   (fs::equivalent(t, it->second, ec) ? ")" : ", the same bytes)") +
                                   ": templates would see the photo they score");
            }
        }
        if (!out_dir.empty() && fs::exists(out_dir, ec) && !fs::is_directory(out_dir, ec))
            throw BadInput("--out " + out_dir.string() + ": not a folder");
        if (d.format == Format::Labelme && d.classes.empty()) {
            std::vector<fs::path> all = photos;
            all.insert(all.end(), train.begin(), train.end());
            if (!chart.empty()) all.push_back(chart);
            kept_classes = fs::absolute(db_path.parent_path().empty() ? fs::path(".")
                                                                      : db_path.parent_path()) /
                           "classes.json";
            const ClassSet set = labelme_classes(d, all, kept_classes);
            made_classes = annotations::classes_file_text(set);
            // Checked against a copy; the kept file changes only once the run goes ahead.
            scratch = fs::temp_directory_path() /
                      ("chromasweep-classes-" + std::to_string(::getpid()) + ".json");
            scaleout::write_atomically(scratch, made_classes);
            d.classes = scratch;
            if (train_folder && train_d.classes.empty())
                train_d.classes =
                    scratch;  // one set for both: the templates must name what they score
        }
        // Every annotation checked before anything runs: each problem named once, then exit 2.
        std::vector<std::string> problems;
        std::set<std::string> said;
        std::size_t photos_with_problems = 0;
        std::vector<fs::path> every = photos;
        every.insert(every.end(), train.begin(), train.end());
        if (!chart.empty()) every.push_back(chart);
        bool labelled = false;  // some photo has a pixel of a class
        for (const auto& image : every) {
            const bool training =
                train_folder && std::find(train.begin(), train.end(), image) != train.end();
            const Dataset& of = training ? train_d : d;
            annotations::PhotoSource s{image, of.format, of.annotations, of.classes};
            try {
                const cv::Mat mask = annotations::check_annotated_photo(s);
                if (!labelled) labelled = cv::countNonZero((mask != kBackgroundLabel) & (mask != kIgnoreLabel)) > 0;
            } catch (const std::exception& e) {
                ++photos_with_problems;
                const std::string what = printable(e.what());
                if (said.insert(what).second && problems.size() < 50) problems.push_back(what);
            }
        }
        if (!problems.empty()) {
            for (const auto& p : problems) std::cerr << "chromasweep: " << p << '\n';
            std::cerr << "chromasweep: " << said.size() << " annotation problem(s) in "
                      << photos_with_problems << " of " << every.size()
                      << " photos; nothing was run or written\n";
            return kBadInput;
        }
        if (train_folder) {  // the templates must name the classes they score by
            const auto mine =
                annotations::photo_classes({photos.front(), d.format, d.annotations, d.classes});
            const auto theirs = annotations::photo_classes(
                {train.front(), train_d.format, train_d.annotations, train_d.classes});
            if (classes_or_wheel(mine) != classes_or_wheel(theirs))
                throw BadInput(a.train + ": the training folder's classes (" +
                               classes_or_wheel(theirs).names() + ") are not the dataset's (" +
                               classes_or_wheel(mine).names() + ")");
        }
        if (!kept_classes.empty()) {
            if (train_folder && train_d.classes == scratch) train_d.classes = kept_classes;
            d.classes = kept_classes;
        }
        if (!labelled)
            throw BadInput(d.listing.images_dir.string() +
                           ": no photo has a labelled pixel of any class");
    } catch (const BadInput& e) {
        std::cerr << "chromasweep: " << e.what() << '\n';
        return kBadInput;
    } catch (const std::runtime_error& e) {  // a classes or COCO file that cannot be read
        std::cerr << "chromasweep: " << e.what() << '\n';
        return kBadInput;
    }

    // The manifest: editable, rerun with submit. `classes`: the file its photo
    // nodes name (the kept one; the checked copy to validate before it is written).
    const std::string experiment = experiment_name(d.listing.root);
    const std::string detect = folds.folds
                                   ? (folds.leave_one_out ? "backproject_loo" : "backproject_cv")
                               : !train.empty() ? "backproject_split"
                                                : "backproject_chart";
    auto manifest_text = [&](const fs::path& classes) {
        Dataset dd = d, tt = train_d;
        if (!kept_classes.empty()) {
            dd.classes = classes;
            if (tt.classes == kept_classes) tt.classes = classes;
        }
        OJson m;
        m["experiment"] = experiment;
        m["description"] = "chromasweep recommend " + d.listing.root.string() + " (" +
                           format_name(d.format) + " annotations" +
                           (d.classes.empty() ? "" : ", classes " + d.classes.string()) +
                           "). Templates: " + protocol + ".";
        OJson nodes = OJson::object();
        auto image_list = [&](const std::vector<fs::path>& v) {
            OJson list = OJson::array();
            for (const auto& p : v) list.push_back(p.string());
            return list;
        };
        OJson photo = {{"stage", "photo"}, {"params", photo_params(dd)}};
        if (folds.folds) {
            OJson fold_values = OJson::array();
            for (int f : folds.fold_of) fold_values.push_back(f);
            photo["zip"] = OJson::array({{{"image", image_list(photos)}, {"fold", fold_values}}});
            nodes["photo"] = photo;
            add_conversions(nodes, "", "photo", spaces);
            nodes["pool_all"] = {
                {"stage", "pool"},
                {"doc", "every photo's pixels, per class"},
                {"inputs", OJson::array({{{"node", "convert"}, {"gather", {"image", "fold"}}}})}};
            nodes["pool_fold"] = {
                {"stage", "pool"},
                {"doc", "each fold's photos' pixels, per class"},
                {"inputs", OJson::array({{{"node", "convert"}, {"gather", {"image"}}}})}};
            nodes["template"] = {
                {"stage", "holdout"},
                {"doc", "a fold's templates: every photo's pixels less the fold's"},
                {"inputs", {"pool_all", "pool_fold"}}};
        } else {
            photo["sweep"] = {{"image", image_list(photos)}};
            nodes["photo"] = photo;
            add_conversions(nodes, "", "photo", spaces);
            if (!train.empty()) {
                OJson tp = {{"stage", "photo"},
                            {"params", photo_params(train_folder ? tt : dd)},
                            {"sweep", {{"image", image_list(train)}}}};
                nodes["train_photo"] = tp;
                add_conversions(nodes, "train_", "train_photo", spaces);
                nodes["template"] = {
                    {"stage", "pool"},
                    {"doc", "the training photos' pixels, per class"},
                    {"inputs", OJson::array({{{"node", "train_convert"}, {"gather", {"image"}}}})}};
            } else {
                OJson cp = photo_params(dd);
                cp["image"] = chart.string();
                nodes["chart_photo"] = {{"stage", "photo"}, {"params", cp}};
                add_conversions(nodes, "chart_", "chart_photo", spaces);
                nodes["template"] = {{"stage", "template"}, {"inputs", {"chart_convert"}}};
            }
        }
        nodes[detect] = {{"stage", "backproject"},
                         {"inputs", {"convert", "template"}},
                         {"sweep", {{"bins", bins}}}};
        if (a.learned) {
            // The same templates in RGB, the projections learned from them,
            // backprojected over the same photos' RGB counts and ranked with the rest.
            auto rgb = [](const std::string& from) {
                return OJson{{"stage", "convert"}, {"inputs", {from}}, {"params", {{"space", "RGB"}}}};
            };
            nodes["convert_rgb"] = rgb("normalise");
            if (folds.folds) {
                nodes["pool_all_rgb"] = {{"stage", "pool"}, {"inputs", OJson::array({{{"node", "convert_rgb"}, {"gather", {"image", "fold"}}}})}};
                nodes["pool_fold_rgb"] = {{"stage", "pool"}, {"inputs", OJson::array({{{"node", "convert_rgb"}, {"gather", {"image"}}}})}};
                nodes["template_rgb"] = {{"stage", "holdout"}, {"inputs", {"pool_all_rgb", "pool_fold_rgb"}}};
            } else if (!train.empty()) {
                nodes["train_convert_rgb"] = rgb("train_normalise");
                nodes["template_rgb"] = {{"stage", "pool"}, {"inputs", OJson::array({{{"node", "train_convert_rgb"}, {"gather", {"image"}}}})}};
            } else {
                nodes["chart_convert_rgb"] = rgb("chart_normalise");
                nodes["template_rgb"] = {{"stage", "template"}, {"inputs", {"chart_convert_rgb"}}};
            }
            nodes["learn"] = {{"stage", "learn"},
                              {"doc", "a space for each class from the templates' pixels, against the other classes'"},
                              {"inputs", {"template_rgb"}},
                              {"sweep", {{"input", {"linear", "log"}}}}};
            nodes["backproject_learned"] = {{"stage", "backproject"},
                                            {"rank_with", detect},
                                            {"inputs", {"convert_rgb", "learn"}},
                                            {"sweep", {{"bins", bins}}}};
        }
        nodes["cluster"] = {{"stage", "cluster"}, {"inputs", {"convert"}}};
        m["nodes"] = nodes;
        return m.dump(2) + "\n";
    };
    const std::string text = manifest_text(d.classes);
    // Validated and planned before anything is written, as submit does: a refusal
    // here (too many jobs, a file changed since the checks) leaves everything as it was.
    install_signal_handlers();
    pipeline::make_plan(pipeline::parse_manifest(
                            made_classes.empty() ? text : manifest_text(scratch),
                            manifest_path.string(), fs::absolute(manifest_path).parent_path(), reg),
                        plan_options(c));
    if (stop_requested()) return stopped_before_start();
    // Nothing is written until the database is ours: a run refused here (the
    // database in use, not a database) leaves the manifest and classes file as they were.
    const fs::path db_dir = db_path.parent_path().empty() ? fs::path(".") : db_path.parent_path();
    fs::create_directories(db_dir);
    auto lock = lock_db(db_path.string(), c.wait);
    if (!lock) return kBusy;
    db::Store store = open_for_writing(db_path.string(), reg);
    try {
        if (!made_classes.empty()) scaleout::write_atomically(kept_classes, made_classes);
        scaleout::write_atomically(manifest_path, text);
    } catch (const std::exception& e) {
        std::cerr << "chromasweep: " << manifest_path.string()
                  << ": cannot write the manifest: " << e.what() << '\n';
        return kBadInput;
    }
    const pipeline::Manifest manifest = pipeline::load_manifest(manifest_path, reg);
    std::cout << "dataset " << d.listing.root.string() << ": " << photos.size()
              << " photos scored, " << format_name(d.format) << " annotations ("
              << (d.how.empty() ? "given" : d.how) << ")"
              << (d.classes.empty() ? "" : ", classes " + d.classes.string()) << "\n"
              << "templates: " << protocol << "\n"
              << "manifest " << manifest_path.string() << " (edit and rerun it: chromasweep submit "
              << manifest_path.string() << " --db " << db_path.string() << ")\n";
    std::cout.flush();
    c.db = db_path.string();
    const auto row = store.upsert_experiment(
        manifest.experiment, manifest.text, fs::absolute(manifest_path).string(),
        fs::absolute(manifest.base_dir).string(), db::RunStatus::Running);
    const int status = run_experiment(manifest, store, row, c);
    if (status != 0 && status != 1) return status;

    // The answer, per class, from the stored rankings.
    const std::vector<report::RankedConfig> conf = report::confidence_of(store.db(), experiment);
    double theta = 0;
    std::set<std::string> classes;
    for (const auto& r : conf)
        if (r.analysis == "detectability" && r.node == detect) {
            theta = r.theta;
            if (!r.subset.empty()) classes.insert(r.subset);
        }
    std::vector<std::string> ordered(classes.begin(), classes.end());
    std::sort(ordered.begin(), ordered.end(), report::colour_before);
    auto rank = [&](const std::string& measure, const std::string& scope,
                    const std::string& subset) {
        return report::ranking(conf, "detectability", detect, measure, scope, subset, theta);
    };
    std::cout << "\n";
    if (ordered.empty()) {
        std::cout << "no detectability rankings: no class has a template and a scored pixel (see "
                     "the failures above)\n";
    } else {
        const auto overall = rank("f_measure", "combined", "");
        if (!overall.empty()) std::cout << report::confidence_note(*overall.front()) << "\n\n";
        for (const std::string& cls : ordered) {
            const auto f = rank("f_measure", "combined", cls), ap = rank("ap", "combined", cls);
            if (f.empty()) continue;
            const auto* top = best_of(f);
            if (top && top->value == 0 && top->hi == 0) {
                std::cout << cls << "\n  no space detects it with these templates (F 0 in all "
                          << f.size()
                          << "): too few of its pixels in the other photos, or none where it is\n";
                continue;
            }
            std::cout << cls << "\n  best by F:  " << tied_with_intervals(f) << "\n";
            if (!ap.empty() && best_of(ap) && !std::isnan(best_of(ap)->value))
                std::cout << "  best by AP: " << tied_with_intervals(ap) << "\n";
            const std::string norm = normalisation_effect(f);
            if (!norm.empty()) std::cout << "  " << norm << "\n";
        }
        if (!overall.empty())
            std::cout << "\nall classes\n  best by F:  " << tied_with_intervals(overall) << "\n";
        const auto overall_ap = rank("ap", "combined", "");
        if (!overall_ap.empty() && best_of(overall_ap) && !std::isnan(best_of(overall_ap)->value))
            std::cout << "  best by AP: " << tied_with_intervals(overall_ap) << "\n";
    }
    // Discriminability: the cluster node's ranking at its bins.
    std::vector<const report::RankedConfig*> disc;
    for (const auto& r : conf)
        if (r.analysis == "discriminability" && r.node == "cluster" && r.scope == "combined" &&
            r.subset.empty())
            disc.push_back(&r);
    if (!disc.empty()) {
        std::sort(disc.begin(), disc.end(), [](const auto* x, const auto* y) {
            return x->value != y->value ? x->value > y->value : x->label < y->label;
        });
        std::cout << "\ndiscriminability (EM silhouette, mean over photos), top "
                  << std::min<std::size_t>(static_cast<std::size_t>(a.top), disc.size()) << ": ";
        for (std::size_t i = 0; i < disc.size() && i < static_cast<std::size_t>(a.top); ++i)
            std::cout << (i ? ", " : "") << disc[i]->label << " " << interval(*disc[i]);
        std::size_t tied = 0;
        for (const auto* r : disc) tied += r->tied;
        std::cout << " (" << tied << " of " << disc.size() << " tied with the best)\n";
    }
    // Advice: one line.
    if (!ordered.empty()) {
        const auto overall = rank("f_measure", "combined", "");
        std::ostringstream advice;
        if (const auto* b = best_of(overall)) {
            advice << "advice: use " << b->label << " (F " << report::fixed(b->value) << ")";
            std::size_t tied = 0;
            for (const auto* r : overall) tied += r->tied;
            if (tied > 1) advice << " or any of the " << tied - 1 << " tied with it";
            std::vector<std::string> own;
            for (const std::string& cls : ordered) {
                const auto f = rank("f_measure", "combined", cls);
                const auto* overall_best = report::row_of(f, b->label);
                const auto* best = best_of(f);
                if (overall_best && best && !overall_best->tied) own.push_back(cls + ": " + best->label);
            }
            if (!own.empty())
                advice << "; where it is not tied with the best, per class: " << joined(own, "; ");
            const std::string norm = normalisation_effect(overall);
            if (!norm.empty()) advice << "; over all classes " << norm;
        }
        std::cout << "\n" << advice.str() << "\n";
    }
    try {
        const report::HtmlReportResult r = report::write_html_report(
            {db_path.string(), (out_dir / "report").string(), experiment}, sections);
        std::cout << "\nreport " << r.index << "\ndatabase " << db_path.string() << "\n";
    } catch (const std::exception& e) {
        std::cerr << "chromasweep: the report: " << e.what() << '\n';
        return std::max(status, 1);
    }
    return status;
}

}  // namespace chromasweep::cli
