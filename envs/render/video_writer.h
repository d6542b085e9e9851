// MP4 writer (OpenCV's video writer, ffmpeg backend, H.264 'avc1') with text overlays.
#pragma once

#include <cstdint>
#include <opencv2/videoio.hpp>
#include <span>
#include <string>

namespace surgym::render {

class VideoWriter {
 public:
  // Throws RenderError when the file cannot be opened for writing (names the path).
  VideoWriter(const std::string& path, int width, int height, double fps);
  ~VideoWriter();
  // `rgb` is height x width x 3, top row first. Each overlay line is drawn top-left, one per row.
  void write(const std::uint8_t* rgb, std::span<const std::string> overlay_lines = {});
  // Flushes and closes; called by the destructor too.
  void close();
  int frames_written() const { return frames_; }

 private:
  std::string path_;
  int width_, height_;
  cv::VideoWriter writer_;
  cv::Mat frame_bgr_;
  int frames_ = 0;
  double font_scale_ = 1;  // overlay text, sized to the frame height
  int font_thickness_ = 1;
  int line_height_ = 0;
};

// Frames in a video file read back with OpenCV (decodes them all); throws if unreadable.
int count_video_frames(const std::string& path);

}  // namespace surgym::render
