// Prints the number of frames OpenCV decodes from a video file (for shell-level CLI tests).
#include <cstdio>
#include <exception>

#include "envs/render/video_writer.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: count_video_frames FILE\n");
    return 2;
  }
  try {
    std::printf("%d\n", surgym::render::count_video_frames(argv[1]));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "count_video_frames: %s\n", e.what());
    return 1;
  }
  return 0;
}
