// A checker of the relative links in a tree of Markdown files: every linked file or folder must
// exist, and every `#anchor` must name a heading of the linked Markdown file, as GitHub renders
// it. External links (any URL scheme) are not checked: the tests run without a network.
#pragma once

#include <filesystem>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace surgym::docs {

/// A link target as written in a Markdown file, with the 1-based line it is on.
struct Link {
  int line = 0;
  std::string target;
};

/// The anchor GitHub gives a heading: its text lowercased, characters other than letters,
/// digits, spaces, hyphens and underscores dropped, spaces turned into hyphens.
std::string heading_slug(std::string_view heading_text);

/// The anchors of every heading of a Markdown text (ATX `# ...` and setext), outside fenced code
/// blocks; a repeated slug gets -1, -2, ... as on GitHub.
std::set<std::string> heading_anchors(std::string_view markdown);

/// The targets of the inline links and images (`[..](target)`, `![..](target)`) and of the
/// reference definitions (`[label]: target`) of a Markdown text, outside fenced code blocks and
/// inline code, external ones included.
std::vector<Link> links(std::string_view markdown);

/// The Markdown files of a source tree, relative to `root` and sorted: those git knows (tracked,
/// or untracked and not ignored) when `root` is in a git work tree, else a walk of the tree that
/// skips hidden folders and the top-level build*, runs and out folders.
std::vector<std::filesystem::path> markdown_files(const std::filesystem::path& root);

/// One line per broken relative link of the Markdown files under `root`, in file and line order:
/// `FILE:LINE: broken link 'TARGET'` (no such file or folder) or
/// `FILE:LINE: no heading '#ANCHOR' in FILE2` (FILE and FILE2 relative to `root`).
std::vector<std::string> broken_links(const std::filesystem::path& root);

}  // namespace surgym::docs
