// Demonstration files: round trips of Box and Dict observations (images, discrete entries) over
// episodes of different lengths, the errors of damaged and foreign files, and recording.
#include "agents/demos/demo_file.h"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "agents/demos/record.h"
#include "common/rng.h"
#include "tests/agents/toy_env.h"
#include "tests/error_of.h"
#include "tests/temp_files.h"

namespace surgym::agents::demos {
namespace {

namespace fs = std::filesystem;
using envs::Space;
using testing::error_of;

// Fills one raw observation of `space` at `out` with random members (padding stays zero).
void random_obs(const Space& space, common::Rng& rng, std::byte* out) {
  switch (space.kind()) {
    case Space::Kind::kDict:
      for (const auto& [key, entry] : space.entries())
        random_obs(entry, rng, out + space.entry_offset(key));
      return;
    case Space::Kind::kDiscrete:
    case Space::Kind::kMultiDiscrete:
      for (std::size_t i = 0; i < space.nvec().size(); ++i) {
        const auto v = static_cast<std::int64_t>(rng.below(space.nvec()[i]));
        std::memcpy(out + i * sizeof(v), &v, sizeof(v));
      }
      return;
    case Space::Kind::kBox:
      for (std::size_t i = 0; i < space.size(); ++i) {
        if (space.dtype() == envs::DType::kUInt8) {
          out[i] = static_cast<std::byte>(rng.below(256));
        } else {
          const float v = static_cast<float>(rng.uniform(-1, 1));
          std::memcpy(out + i * sizeof(v), &v, sizeof(v));
        }
      }
      return;
  }
}

DemoSet random_set(Space obs, Space action, const std::vector<int>& lengths) {
  DemoSet set;
  set.env_id = "Made-v0";
  set.env_args = {{"size", "3"}, {"mode", "hard"}};
  set.policy = "scripted";
  set.observation_space = std::move(obs);
  set.action_space = std::move(action);
  set.info_fields = {"distance", "is_success"};
  common::Rng rng(11);
  const std::size_t bytes = set.observation_space.byte_size(), A = set.action_space.size();
  for (int T : lengths) {
    DemoEpisode e;
    e.seed = 100 + set.episodes.size();
    e.obs.assign((T + 1) * bytes, std::byte{0});
    for (int t = 0; t <= T; ++t) random_obs(set.observation_space, rng, e.obs.data() + t * bytes);
    e.actions.resize(T * A);
    for (int t = 0; t < T; ++t) {
      set.action_space.sample(rng, std::span(e.actions).subspan(t * A, A));
      e.rewards.push_back(rng.uniform(-1, 1));
      e.costs.push_back(t % 3 == 0 ? 1 : 0);
      e.terminated.push_back(t == T - 1 && T % 2 == 0);
      e.truncated.push_back(t == T - 1 && T % 2 == 1);
    }
    for (int t = 0; t < 2 * (T + 1); ++t) e.infos.push_back(rng.uniform());
    set.episodes.push_back(std::move(e));
  }
  return set;
}

void expect_same(const DemoSet& a, const DemoSet& b) {
  EXPECT_EQ(a.env_id, b.env_id);
  EXPECT_EQ(a.env_args, b.env_args);
  EXPECT_EQ(a.policy, b.policy);
  EXPECT_EQ(a.observation_space.describe(), b.observation_space.describe());
  EXPECT_EQ(a.action_space.describe(), b.action_space.describe());
  EXPECT_EQ(a.observation_space.byte_size(), b.observation_space.byte_size());
  EXPECT_EQ(a.info_fields, b.info_fields);
  ASSERT_EQ(a.episodes.size(), b.episodes.size());
  for (std::size_t k = 0; k < a.episodes.size(); ++k) {
    const DemoEpisode &x = a.episodes[k], &y = b.episodes[k];
    EXPECT_EQ(x.seed, y.seed);
    EXPECT_EQ(x.obs, y.obs) << "episode " << k;
    EXPECT_EQ(x.actions, y.actions) << "episode " << k;
    EXPECT_EQ(x.rewards, y.rewards);
    EXPECT_EQ(x.costs, y.costs);
    EXPECT_EQ(x.terminated, y.terminated);
    EXPECT_EQ(x.truncated, y.truncated);
    EXPECT_EQ(x.infos, y.infos);
  }
}

class DemoFile : public ::testing::Test {
 protected:
  fs::path dir_ = testing::temp_dir("surgym_demos", "file");
  void SetUp() override { fs::create_directories(dir_); }
  void TearDown() override { fs::remove_all(dir_); }
};

TEST_F(DemoFile, BoxObservationsRoundTrip) {
  const Space obs = Space::box({3}, {-1, -2, -std::numeric_limits<double>::infinity()},
                               {1, 2, std::numeric_limits<double>::infinity()});
  const DemoSet set = random_set(obs, Space::box({2}, -1, 1), {5, 1, 12, 0, 7});
  write_demos(dir_ / "box.h5", set);
  EXPECT_FALSE(fs::exists(dir_ / "box.h5.tmp"));
  const DemoSet back = read_demos(dir_ / "box.h5");
  expect_same(set, back);
  EXPECT_EQ(back.total_steps(), 25);
  // Unbounded Box elements come back unbounded.
  EXPECT_TRUE(std::isinf(back.observation_space.high()[2]));
}

TEST_F(DemoFile, DictObservationsWithImagesAndDiscreteEntriesRoundTrip) {
  const Space obs = Space::dict({{"image", Space::box({4, 5, 3}, 0, 255, envs::DType::kUInt8)},
                                 {"vector", Space::box({3}, -1, 1)},
                                 {"count", Space::discrete(7)},
                                 {"heads", Space::multi_discrete({3, 4})}});
  for (const Space& action : {Space::discrete(5), Space::multi_discrete({3, 2})}) {
    const DemoSet set = random_set(obs, action, {3, 9, 4});
    write_demos(dir_ / "dict.h5", set);
    expect_same(set, read_demos(dir_ / "dict.h5"));
  }
}

TEST_F(DemoFile, AnUnclosedWriterLeavesNoFile) {
  const DemoSet set = random_set(Space::box({2}, -1, 1), Space::box({1}, -1, 1), {3});
  {
    DemoWriter writer(dir_ / "half.h5", set);
    writer.write(set.episodes[0]);
  }
  EXPECT_FALSE(fs::exists(dir_ / "half.h5"));
  EXPECT_FALSE(fs::exists(dir_ / "half.h5.tmp"));
}

TEST_F(DemoFile, BadFilesAreOneLineErrorsNamingTheFile) {
  const fs::path good = dir_ / "good.h5";
  write_demos(good, random_set(Space::box({2}, -1, 1), Space::box({1}, -1, 1), {4, 5}));
  const auto error = [](const fs::path& p) { return error_of([&] { read_demos(p); }); };
  EXPECT_EQ(error(dir_ / "none.h5"), (dir_ / "none.h5").string() + ": no such file");

  std::ofstream(dir_ / "text.h5") << "obs,actions\n1,2\n";
  EXPECT_NE(error(dir_ / "text.h5").find("text.h5: not an HDF5 file"), std::string::npos);

  // Truncated: HDF5 finds the end of file short of what the superblock says.
  const std::string bytes = testing::read_file(good);
  std::ofstream(dir_ / "cut.h5", std::ios::binary).write(bytes.data(), bytes.size() / 2);
  EXPECT_NE(error(dir_ / "cut.h5").find("cut.h5: damaged or truncated HDF5 file"),
            std::string::npos)
      << error(dir_ / "cut.h5");

  // Another program's HDF5 file.
  {
    const hid_t f =
        H5Fcreate((dir_ / "foreign.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    H5Gclose(H5Gcreate2(f, "data", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    H5Fclose(f);
  }
  EXPECT_EQ(error(dir_ / "foreign.h5"),
            (dir_ / "foreign.h5").string() +
                ": an HDF5 file but no surgym demonstration file (no 'format' attribute)");

  // A dataset missing, another of the wrong length.
  fs::copy_file(good, dir_ / "edited.h5");
  {
    const hid_t f = H5Fopen((dir_ / "edited.h5").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    H5Ldelete(f, "data/demo_1/costs", H5P_DEFAULT);
    H5Fclose(f);
  }
  EXPECT_EQ(error(dir_ / "edited.h5"),
            (dir_ / "edited.h5").string() + ": data/demo_1/costs is missing");
  {
    const hid_t f = H5Fopen((dir_ / "edited.h5").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    H5Ldelete(f, "data/demo_0/rewards", H5P_DEFAULT);
    const hsize_t n = 3;
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    H5Dclose(H5Dcreate2(f, "data/demo_0/rewards", H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT,
                        H5P_DEFAULT));
    H5Sclose(space);
    H5Fclose(f);
  }
  EXPECT_EQ(error(dir_ / "edited.h5"),
            (dir_ / "edited.h5").string() + ": data/demo_0/rewards has shape (3,), expected (4,)");
}

// A policy that moves right always (Target-v0 Discrete(3): 2).
class Right : public Policy {
 public:
  void act(const ObservationBatch&, std::span<double> action) override { action[0] = 2; }
  std::string in_control() const override { return "right"; }
};

TEST(RecordDemos, EpisodesAreSeededSeedPlusKAndReplayable) {
  const auto registry = testing::toy_registry();
  const auto env = registry.make("Target-v0", {});
  Right policy;
  std::vector<DemoEpisode> episodes;
  const int n =
      record_demos(*env, policy, {.episodes = 6, .seed = 40}, [&](int k, const DemoEpisode& e) {
        EXPECT_EQ(k, static_cast<int>(episodes.size()));
        episodes.push_back(e);
      });
  ASSERT_EQ(n, 6);
  const std::size_t bytes = env->spec().observation_space.byte_size();
  for (int k = 0; k < n; ++k) {
    const DemoEpisode& e = episodes[k];
    EXPECT_EQ(e.seed, 40u + k);
    ASSERT_GT(e.length(), 0);
    EXPECT_EQ(e.obs.size(), (e.length() + 1) * bytes);
    EXPECT_EQ(e.infos.size(), static_cast<std::size_t>(e.length() + 1));
    EXPECT_TRUE(e.terminated.back() || e.truncated.back());
    // The env replays the episode from its seed and actions.
    std::vector<std::byte> obs(bytes);
    std::vector<double> info(1);
    env->reset(e.seed, obs, info);
    EXPECT_EQ(0, std::memcmp(obs.data(), e.obs.data(), bytes));
    for (long long t = 0; t < e.length(); ++t) {
      const auto r = env->step(std::span(e.actions).subspan(t, 1), obs, info);
      EXPECT_EQ(r.reward, e.rewards[t]);
      EXPECT_EQ(0, std::memcmp(obs.data(), e.obs.data() + (t + 1) * bytes, bytes));
    }
  }
  // Stopped before the third episode: two recorded.
  int asked = 0;
  EXPECT_EQ(
      record_demos(*env, policy, {.episodes = 6, .seed = 40}, {}, [&] { return ++asked > 2; }), 2);
}

}  // namespace
}  // namespace surgym::agents::demos
