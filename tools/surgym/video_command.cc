// video: roll a policy out in an env and write what a camera sees as an MP4, with overlays,
// plus (optionally) the episodes' returns as JSON.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "agents/core/evaluation.h"
#include "envs/render/video_writer.h"
#include "tools/surgym/commands.h"
#include "tools/surgym/frame_composer.h"
#include "tools/surgym/interrupt.h"
#include "tools/surgym/policy.h"

namespace surgym::tools {
namespace {

std::string fixed(double v, int digits) {
  char s[64];
  std::snprintf(s, sizeof s, "%.*f", digits, v);
  return s;
}

}  // namespace

void run_video(const VideoArgs& a) {
  PolicyRun run = make_policy_run(a);
  envs::Env& env = *run.env;
  agents::Policy& policy = *run.policy;
  const envs::EnvSpec& spec = env.spec();
  if (spec.cameras.empty()) throw std::invalid_argument(run.env_id + " has no cameras to film");
  const std::string camera = a.camera.empty() ? spec.cameras.front() : a.camera;
  FrameComposer composer(env, camera, a.size);
  std::vector<std::uint8_t> frame(static_cast<std::size_t>(composer.width()) * a.size * 3);
  // Render once before creating any file: a rendering failure then leaves nothing behind.
  {
    std::vector<std::byte> obs(spec.observation_space.byte_size());
    std::vector<double> info(spec.info_fields.size());
    env.reset(a.seed, obs, info);
  }
  composer.compose(frame.data());
  if (const auto dir = std::filesystem::path(a.out).parent_path(); !dir.empty()) {
    std::error_code error;
    std::filesystem::create_directories(dir, error);
    if (error)
      throw std::runtime_error("cannot create the folder of '" + a.out + "': " + error.message());
  }
  render::VideoWriter video(a.out, composer.width(), a.size, spec.fps);

  nlohmann::json episodes = nlohmann::json::array();
  std::vector<std::string> overlay(5);
  // Envs that detect a lumen (the colon envs) get it in the overlay too.
  auto field = [&](const char* name) {
    const auto at = std::find(spec.info_fields.begin(), spec.info_fields.end(), name);
    return at == spec.info_fields.end() ? -1 : static_cast<int>(at - spec.info_fields.begin());
  };
  const int detected_field = field("lumen_detected"), ld_field = field("lumen_distance");
  agents::EvaluationHooks hooks;
  hooks.stop = [&] { return video.frames_written() >= a.max_frames || interrupted(); };
  hooks.on_reset = [&](int, std::uint64_t) { composer.new_episode(); };
  hooks.on_step = [&](const agents::EvaluationStep& s) {
    const envs::StepResult& r = s.result;
    composer.compose(frame.data());
    overlay[0] = run.env_id + "  policy: " + run.label;
    overlay[1] = "episode " + std::to_string(s.episode + 1) + "  step " + std::to_string(s.step);
    overlay[2] = "reward " + fixed(r.reward, 3) + "  return " + fixed(s.episode_return, 2);
    overlay[3] = "cost " + fixed(s.episode_cost, 0) + (r.terminated ? "  terminated" : "") +
                 (r.truncated ? "  truncated" : "");
    overlay[4] = "control: " + policy.in_control();
    if (detected_field >= 0 && ld_field >= 0)
      overlay[4] +=
          s.info[detected_field] != 0 ? "  LD " + fixed(s.info[ld_field], 2) : "  no lumen";
    if (!a.snapshot.empty() && video.frames_written() == a.snapshot_frame) {
      cv::Mat bgr;
      cv::cvtColor(cv::Mat(a.size, composer.width(), CV_8UC3, frame.data()), bgr,
                   cv::COLOR_RGB2BGR);
      if (!cv::imwrite(a.snapshot, bgr))
        throw std::runtime_error("cannot write snapshot '" + a.snapshot + "'");
    }
    video.write(frame.data(), overlay);
    if (video.frames_written() % 100 == 0)
      std::fprintf(stderr, "surgym video: %d frames\n", video.frames_written());
  };
  hooks.on_episode = [&](const agents::EpisodeRow& r) {
    nlohmann::json ep = {{"episode", r.episode}, {"seed", r.seed},     {"return", r.episode_return},
                         {"cost", r.cost},       {"length", r.length}, {"ended", r.ended}};
    for (std::size_t k = 0; k < r.final_info.size(); ++k)
      ep["final_info"][spec.info_fields[k]] = r.final_info[k];
    for (const auto& [name, value] : r.policy_stats) ep[name] = value;
    episodes.push_back(ep);
  };
  agents::evaluate(env, policy,
                   {.episodes = a.episodes, .seed = a.seed, .stop_within_episodes = true}, hooks);
  video.close();
  if (interrupted())
    throw Interrupted("interrupted: " + a.out + " holds the " +
                      std::to_string(video.frames_written()) + " frames written so far");
  std::printf("wrote %s: %d frames at %.0f fps, %zu episode(s), camera '%s'\n", a.out.c_str(),
              video.frames_written(), spec.fps, episodes.size(), camera.c_str());
  if (!a.metrics.empty()) {
    const nlohmann::json metrics = {
        {"env", run.env_id}, {"env_args", run.env_args},         {"policy", run.label},
        {"video", a.out},    {"frames", video.frames_written()}, {"episodes", episodes}};
    std::ofstream out(a.metrics);
    out << metrics.dump(2) << "\n";
    if (!out) throw std::runtime_error("cannot write metrics file '" + a.metrics + "'");
    std::printf("wrote %s\n", a.metrics.c_str());
  }
}

void add_video(CLI::App& app) {
  auto* cmd = app.add_subcommand("video", "render a policy's rollout to an MP4 (H.264) file");
  auto a = std::make_shared<VideoArgs>();
  add_policy_options(*cmd, *a);
  cmd->add_option("--out", a->out, "output video file (.mp4)")->required();
  cmd->add_option("--camera", a->camera,
                  "camera(s) to film, side by side with '+', e.g. tip+overview (default: the "
                  "env's first)");
  cmd->add_option("--episodes", a->episodes, "episodes to film")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--max-frames", a->max_frames, "stop after this many frames")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--size", a->size, "frame width and height (even, pixels)")
      ->check(CLI::Range(16, 2048))
      ->capture_default_str();
  cmd->add_option("--metrics", a->metrics, "also write the episodes' returns as JSON here");
  cmd->add_option("--snapshot", a->snapshot, "also save one frame (no overlay) as a PNG here");
  cmd->add_option("--snapshot-frame", a->snapshot_frame, "index of the frame --snapshot saves")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->callback([a] { run_video(*a); });
}

}  // namespace surgym::tools
