// The image files a command is asked to write: checked before any work is
// done, and written with a message naming the option and the file.
#pragma once

#include <string>

#include <opencv2/core.hpp>

namespace chromasweep::cli {

// Throws std::runtime_error naming the option and the file when the path
// cannot take an image: a directory, a folder that does not exist, or an
// extension OpenCV has no writer for.
void check_image_path(const std::string& path, const std::string& option);

// check_image_path, then the write; a failed write is an error naming both.
void write_image(const std::string& path, const cv::Mat& image, const std::string& option);

}  // namespace chromasweep::cli
