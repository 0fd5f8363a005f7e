#include "pipeline/cli/image_files.hpp"

#include <filesystem>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>

namespace chromasweep::cli {

void check_image_path(const std::string& path, const std::string& option) {
    namespace fs = std::filesystem;
    const std::string at = option + " '" + path + "'";
    std::error_code ec;
    if (path.empty()) throw std::runtime_error(option + ": an empty file name");
    if (fs::is_directory(path, ec)) throw std::runtime_error(at + " is a directory; give a file name, such as map.png");
    const fs::path parent = fs::path(path).parent_path();
    if (!parent.empty() && !fs::is_directory(parent, ec)) throw std::runtime_error(at + ": no folder " + parent.string() + " to write it in");
    bool writable = false;
    try {
        writable = cv::haveImageWriter(path);
    } catch (const cv::Exception&) {
    }
    if (!writable)
        throw std::runtime_error(at + ": no image format for '" + fs::path(path).extension().string() + "' (use .png, or .tiff, .jpg, .bmp)");
}

void write_image(const std::string& path, const cv::Mat& image, const std::string& option) {
    check_image_path(path, option);
    bool ok = false;
    std::string why;
    try {
        ok = cv::imwrite(path, image);
    } catch (const cv::Exception& e) {
        why = e.err;
    }
    if (!ok) throw std::runtime_error(option + " '" + path + "': cannot write it" + (why.empty() ? std::string() : " (" + why + ")"));
}

}  // namespace chromasweep::cli
