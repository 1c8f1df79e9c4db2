#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "render/renderer.h"

namespace rolab::render {

void writePng(const Image& image, const std::filesystem::path& path) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() != static_cast<std::size_t>(image.width) * image.height * 3) {
    throw RenderError("render: cannot write " + path.string() + ": image size does not match its pixel data");
  }
  // OpenCV wants BGR; the Mat header only borrows the pixels, cvtColor makes the copy.
  const cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  bool ok = false;
  std::string why;
  try {
    ok = cv::imwrite(path.string(), bgr);
  } catch (const cv::Exception& e) {  // imwrite throws for some failures and returns false for others
    why = std::string(": ") + e.what();
  }
  if (!ok) throw RenderError("render: failed to write PNG " + path.string() + why);
}

Image readPng(const std::filesystem::path& path) {
  // Checked here so a missing file is one clear error rather than an OpenCV warning plus one.
  if (!std::filesystem::is_regular_file(path)) throw RenderError("render: no image file at " + path.string());
  cv::Mat bgr;
  try {
    bgr = cv::imread(path.string(), cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    throw RenderError("render: failed to read image " + path.string() + ": " + e.what());
  }
  if (bgr.empty()) throw RenderError("render: failed to read image " + path.string());
  Image out;
  out.width = bgr.cols;
  out.height = bgr.rows;
  out.rgb.resize(static_cast<std::size_t>(out.width) * out.height * 3);
  cv::Mat rgb(out.height, out.width, CV_8UC3, out.rgb.data());
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return out;
}

}  // namespace rolab::render
