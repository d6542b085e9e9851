#include "envs/render/video_writer.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "envs/render/render_error.h"

namespace surgym::render {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

}  // namespace

VideoWriter::VideoWriter(const std::string& path, int width, int height, double fps)
    : path_(path), width_(width), height_(height) {
  // H.264 in yuv420p subsamples chroma 2x2: the encoder rejects odd sizes.
  if (width <= 0 || height <= 0 || width % 2 != 0 || height % 2 != 0) {
    throw std::invalid_argument("video frame size " + std::to_string(width) + "x" +
                                std::to_string(height) + " must be positive and even (H.264)");
  }
  if (!(fps > 0)) {
    throw std::invalid_argument("video fps " + std::to_string(fps) + " must be positive");
  }
  const cv::Size size(width, height);
  if (!writer_.open(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('a', 'v', 'c', '1'), fps, size)) {
    writer_.open(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps, size);
  }
  if (!writer_.isOpened()) {
    throw RenderError("cannot open video file '" + path +
                      "' for writing: OpenCV's ffmpeg backend could open it with neither H.264 "
                      "('avc1') nor MPEG-4 ('mp4v'); check that the directory exists and is "
                      "writable, and that libopencv-videoio is built with ffmpeg");
  }
  frame_bgr_.create(height, width, CV_8UC3);

  // Text scales with the frame (about 16 lines fit from 180 px up); below that it keeps the
  // smallest legible Hershey scale.
  font_scale_ = std::max(0.3, height / 600.0);
  font_thickness_ = std::max(1, static_cast<int>(std::lround(font_scale_ * 1.5)));
  int baseline = 0;
  const cv::Size text = cv::getTextSize("Ag", kFont, font_scale_, font_thickness_, &baseline);
  line_height_ = text.height + baseline + font_thickness_ + 2;
}

VideoWriter::~VideoWriter() {
  try {
    close();
  } catch (const cv::Exception&) {
    // A destructor must not throw; the file may be truncated, as after a crash.
  }
}

void VideoWriter::write(const std::uint8_t* rgb, std::span<const std::string> overlay_lines) {
  if (!writer_.isOpened()) {
    throw RenderError("video file '" + path_ + "' written after close()");
  }
  const cv::Mat frame_rgb(height_, width_, CV_8UC3, const_cast<std::uint8_t*>(rgb));
  cv::cvtColor(frame_rgb, frame_bgr_, cv::COLOR_RGB2BGR);
  // White text over a thicker dark outline reads on any background.
  int y = line_height_ - 2;
  for (const std::string& line : overlay_lines) {
    const cv::Point origin(3, y);
    cv::putText(frame_bgr_, line, origin, kFont, font_scale_, cv::Scalar(0, 0, 0),
                font_thickness_ + 2, cv::LINE_AA);
    cv::putText(frame_bgr_, line, origin, kFont, font_scale_, cv::Scalar(255, 255, 255),
                font_thickness_, cv::LINE_AA);
    y += line_height_;
  }
  writer_.write(frame_bgr_);
  ++frames_;
}

void VideoWriter::close() {
  if (writer_.isOpened()) writer_.release();
}

int count_video_frames(const std::string& path) {
  cv::VideoCapture capture(path, cv::CAP_FFMPEG);
  if (!capture.isOpened()) {
    throw RenderError("cannot open video file '" + path +
                      "' for reading (missing, or not a video OpenCV's ffmpeg backend decodes)");
  }
  // CAP_PROP_FRAME_COUNT comes from the container header and is often wrong: decode them all.
  int frames = 0;
  cv::Mat frame;
  while (capture.read(frame)) ++frames;
  return frames;
}

}  // namespace surgym::render
