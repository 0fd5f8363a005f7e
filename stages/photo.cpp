#include "stages/photo.hpp"

#include <array>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "stages/colour/groups.hpp"

namespace chromasweep {
namespace {

}  // namespace

std::filesystem::path label_path_for(const std::filesystem::path& image) {
    return image.parent_path().parent_path() / "labels" / (image.stem().string() + ".png");
}

void check_label_values(const cv::Mat& mask, const ClassSet& classes, const std::filesystem::path& file) {
    std::array<bool, 256> known{};
    known[kBackgroundLabel] = known[kIgnoreLabel] = true;
    for (const auto& c : classes.classes) known[c.value] = true;
    for (int y = 0; y < mask.rows; ++y) {
        const std::uint8_t* row = mask.ptr<std::uint8_t>(y);
        for (int x = 0; x < mask.cols; ++x)
            if (!known[row[x]]) {
                const bool wheel = is_colour_wheel(&classes);
                std::string declared = wheel ? "1.." + std::to_string(kGroupCount) + ": " : "";
                for (const auto& c : classes.classes)
                    declared += (c.value == classes.classes.front().value ? "" : ", ") + (wheel ? c.name : std::to_string(c.value) + " " + c.name);
                throw std::runtime_error(file.string() + ": label " + std::to_string(row[x]) + " at (" + std::to_string(x) + ", " + std::to_string(y) +
                                         "); labels are 0 (background), 255 (ignore) or a declared class (" + declared + ")");
            }
    }
}

LabelledImage read_photo(const std::filesystem::path& image, const std::filesystem::path& labels, const ClassSet* classes) {
    LabelledImage out;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(image, ec)) throw std::runtime_error(image.string() + ": no such image file");
    if (!std::filesystem::is_regular_file(labels, ec))
        throw std::runtime_error(labels.string() + ": missing label mask for " + image.filename().string());
    // Sizes from the headers first: a mismatch is found before any pixel is decoded.
    const auto image_size = image_header_size(image.string()), mask_size = image_header_size(labels.string());
    if (image_size && mask_size && *image_size != *mask_size)
        throw std::runtime_error(labels.string() + ": the mask is " + std::to_string(mask_size->width) + "x" + std::to_string(mask_size->height) +
                                 ", the image " + std::to_string(image_size->width) + "x" + std::to_string(image_size->height));
    out.rgb = read_rgb_image(image.string());
    if (image_format_of(labels.string()) != "png") throw std::runtime_error(labels.string() + ": a label mask is a PNG, this file is not one");
    const cv::Mat mask = read_image(labels.string(), cv::IMREAD_UNCHANGED);
    if (mask.type() != CV_8UC1)
        throw std::runtime_error(labels.string() + ": a label mask is 8-bit single channel, this one has " + std::to_string(mask.channels()) +
                                 " channel(s) of depth " + std::to_string(mask.depth()));
    if (mask.size() != out.rgb.size())
        throw std::runtime_error(labels.string() + ": the mask is " + std::to_string(mask.cols) + "x" + std::to_string(mask.rows) + ", the image " +
                                 std::to_string(out.rgb.cols) + "x" + std::to_string(out.rgb.rows));
    check_label_values(mask, classes ? *classes : colour_wheel_classes(), labels);
    out.labels = mask;
    return out;
}

std::vector<ChartPatch> parse_chart_patches(const std::string& text) {
    std::vector<ChartPatch> out;
    std::stringstream all(text);
    std::size_t index = 0;
    for (std::string item; std::getline(all, item, ';');) {
        ++index;
        std::stringstream one(item);
        std::string code, extra;
        ChartPatch p;
        if (!(one >> code)) {
            if (item.find_first_not_of(" \t\n") == std::string::npos) continue;
        }
        if (!(one >> p.x >> p.y >> p.w >> p.h) || (one >> extra))
            throw std::invalid_argument("patch " + std::to_string(index) + " '" + item + "': expected a group code and x y w h");
        p.label = group_label(code);
        if (p.label == 0)
            throw std::invalid_argument("patch " + std::to_string(index) + ": unknown colour group '" + code + "' (known: " + group_codes() + ")");
        if (p.x < 0 || p.y < 0 || p.w < 1 || p.h < 1)
            throw std::invalid_argument("patch " + std::to_string(index) + ": x, y >= 0 and w, h >= 1");
        out.push_back(p);
    }
    if (out.empty()) throw std::invalid_argument("no patches: give 'code x y w h; ...'");
    return out;
}

LabelledImage read_chart_patches(const std::filesystem::path& image, const std::vector<ChartPatch>& patches) {
    LabelledImage out;
    out.rgb = read_rgb_image(image.string());
    out.labels = cv::Mat::zeros(out.rgb.size(), CV_8UC1);
    for (std::size_t i = 0; i < patches.size(); ++i) {
        const ChartPatch& p = patches[i];
        if (p.x + p.w > out.rgb.cols || p.y + p.h > out.rgb.rows)
            throw std::runtime_error(image.string() + ": patch " + std::to_string(i + 1) + " (" + std::to_string(p.x) + " " + std::to_string(p.y) +
                                     " " + std::to_string(p.w) + " " + std::to_string(p.h) + ") is outside the " +
                                     std::to_string(out.rgb.cols) + "x" + std::to_string(out.rgb.rows) + " image");
        cv::Mat roi = out.labels(cv::Rect(p.x, p.y, p.w, p.h));
        if (cv::countNonZero(roi) > 0)
            throw std::runtime_error(image.string() + ": patch " + std::to_string(i + 1) + " overlaps an earlier one");
        roi.setTo(p.label);
    }
    return out;
}

const std::vector<ReferencePatch>& colorchecker_reference() {
    // sRGB (D65) of the ColorChecker Classic's chromatic patches as X-Rite
    // publishes them (after November 2014); group by the nearest CIELAB hue
    // among the twelve wheel colours' (docs/datasets.md has the hues).
    static const std::vector<ReferencePatch> patches = {
        {"dark skin", 115, 82, 68, 6},      {"light skin", 194, 150, 130, 6}, {"blue sky", 98, 122, 157, 1},
        {"foliage", 87, 108, 67, 3},        {"blue flower", 133, 128, 177, 2}, {"bluish green", 103, 189, 170, 3},
        {"orange", 214, 126, 44, 5},        {"purplish blue", 80, 91, 166, 2}, {"moderate red", 193, 90, 99, 8},
        {"purple", 94, 60, 108, 10},        {"yellow green", 157, 188, 64, 4}, {"orange yellow", 224, 163, 46, 11},
        {"blue", 56, 61, 150, 2},           {"green", 70, 148, 73, 3},         {"red", 175, 54, 60, 7},
        {"yellow", 231, 199, 31, 11},       {"magenta", 187, 86, 149, 10},     {"cyan", 8, 133, 161, 1},
    };
    return patches;
}

LabelledImage colorchecker_image(int size) {
    if (size < 1) throw std::invalid_argument("patch size must be >= 1");
    const auto& patches = colorchecker_reference();
    LabelledImage out{cv::Mat(3 * size, 6 * size, CV_8UC3), cv::Mat(3 * size, 6 * size, CV_8UC1), nullptr, nullptr};
    for (std::size_t i = 0; i < patches.size(); ++i) {
        const cv::Rect r(static_cast<int>(i % 6) * size, static_cast<int>(i / 6) * size, size, size);
        out.rgb(r).setTo(cv::Scalar(patches[i].r, patches[i].g, patches[i].b));
        out.labels(r).setTo(patches[i].label);
    }
    return out;
}

}  // namespace chromasweep
