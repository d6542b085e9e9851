#include "tests/docs/link_check.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "tests/temp_dir_test.h"

namespace surgym::docs {
namespace {

std::vector<std::string> targets(const std::string& markdown) {
  std::vector<std::string> out;
  for (const Link& link : links(markdown)) out.push_back(link.target);
  return out;
}

TEST(HeadingSlug, FollowsGitHubsRule) {
  EXPECT_EQ(heading_slug("Training: PPO and L-PPO"), "training-ppo-and-l-ppo");
  EXPECT_EQ(heading_slug("Sweeps, reports and experiments"), "sweeps-reports-and-experiments");
  EXPECT_EQ(heading_slug("The `surgym` CLI (C++)"), "the-surgym-cli-c");
  EXPECT_EQ(heading_slug("ColonNav-v0 (thesis Ch 5: deep visuomotor control)"),
            "colonnav-v0-thesis-ch-5-deep-visuomotor-control");
  EXPECT_EQ(heading_slug("snake_case and  two spaces"), "snake_case-and--two-spaces");
  EXPECT_EQ(heading_slug("Presets C0\xE2\x80\x93"
                         "C3 \xC2\xB1 caf\xC3\xA9"),
            "presets-c0c3--caf\xC3\xA9");
}

TEST(HeadingAnchors, NumbersRepeatsAndSkipsCode) {
  const std::set<std::string> anchors = heading_anchors(
      "# Title\n"
      "## Usage ##\n"
      "## Usage\n"
      "### Usage\n"
      "```sh\n"
      "# a shell comment, not a heading\n"
      "```\n"
      "Setext heading\n"
      "---\n"
      "#not-a-heading\n"
      "## [Linked](other.md) heading\n");
  EXPECT_EQ(anchors, (std::set<std::string>{"title", "usage", "usage-1", "usage-2",
                                            "setext-heading", "linked-heading"}));
}

TEST(Links, FindsInlineImageAndReferenceLinksOutsideCode) {
  EXPECT_EQ(
      targets("See [the guide](docs/guide.md#setup) and ![a figure](fig.png \"title\").\n"
              "A [link whose text\nspans lines](wrapped.md), [x](<with space.md>),\n"
              "[paren](a_(b).md) and [web](https://example.org).\n"
              "[ref]: ref.md\n"),
      (std::vector<std::string>{"docs/guide.md#setup", "fig.png", "wrapped.md", "with space.md",
                                "a_(b).md", "https://example.org", "ref.md"}));
  EXPECT_EQ(targets("`[not](a.md)` and ``[nor `this`](b.md)``\n"
                    "~~~\n[in](c.md) a fence\n~~~\n"
                    "````md\n```\n[still](d.md) in the fence\n```\n````\n"
                    "[after](e.md)\n"),
            (std::vector<std::string>{"e.md"}));
}

TEST(Links, ReportsTheLineOfTheTarget) {
  const std::vector<Link> found = links("one\n\n```\n[x](a.md)\n```\n[text\nhere](b.md)\n");
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].line, 7);
  EXPECT_EQ(found[0].target, "b.md");
}

class BrokenLinksTest : public surgym::testing::TempDirTest {
 protected:
  std::string prefix() const override { return "link_check_test"; }
};

TEST_F(BrokenLinksTest, ReportsBrokenFilesAndAnchorsOnly) {
  std::filesystem::create_directories(dir_ / "docs" / "envs");
  std::filesystem::create_directories(dir_ / "build");
  write_file("README.md",
             "# Project\n"
             "## Quick start\n"
             "[guide](docs/guide.md), [its setup](docs/guide.md#setup), [top](#project),\n"
             "[folder](docs/envs/), [from the root](/docs/guide.md), [web](http://x.invalid)\n"
             "[missing](docs/missing.md)\n"
             "[bad anchor](docs/guide.md#nowhere) and [bad local](#quick-start-1)\n");
  write_file("docs/guide.md",
             "# Guide\n## Setup\n[back](../README.md#quick-start), "
             "[a file](../README.md), ![fig](fig.png)\n");
  write_file("docs/envs/page.md", "[up](../../README.md#project) [down](../nope/)\n");
  write_file("build/ignored.md", "[ignored](nowhere.md)\n");
  EXPECT_EQ(broken_links(dir_), (std::vector<std::string>{
                                    "README.md:5: broken link 'docs/missing.md'",
                                    "README.md:6: no heading '#nowhere' in docs/guide.md",
                                    "README.md:6: no heading '#quick-start-1' in README.md",
                                    "docs/envs/page.md:1: broken link '../nope/'",
                                    "docs/guide.md:3: broken link 'fig.png'",
                                }));
}

TEST_F(BrokenLinksTest, AGoodTreeHasNone) {
  write_file("README.md", "# A\n[b](b.md#b-c) [self](#a)\n");
  write_file("b.md", "# B: c\n");
  EXPECT_EQ(markdown_files(dir_), (std::vector<std::filesystem::path>{"README.md", "b.md"}));
  EXPECT_TRUE(broken_links(dir_).empty());
}

// The repository's own Markdown files. On failure, one line per broken link.
TEST(RepositoryDocs, HaveNoBrokenLinks) {
  const std::vector<std::string> broken = broken_links(SURGYM_SOURCE_DIR);
  std::string report;
  for (const std::string& line : broken) report += line + "\n";
  EXPECT_TRUE(broken.empty()) << broken.size() << " broken links:\n" << report;
}

}  // namespace
}  // namespace surgym::docs
