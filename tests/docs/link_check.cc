#include "tests/docs/link_check.h"

#include <sys/wait.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <regex>
#include <stdexcept>

namespace surgym::docs {
namespace {

namespace fs = std::filesystem;

std::vector<std::string_view> split_lines(std::string_view text) {
  std::vector<std::string_view> lines;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t end = std::min(text.find('\n', start), text.size());
    lines.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return lines;
}

// The fence a line opens or closes (``` or ~~~, three or more), or "" when it is none.
std::string_view fence_of(std::string_view line) {
  const size_t start = line.find_first_not_of(" \t");
  if (start == std::string_view::npos) return {};
  const char c = line[start];
  if (c != '`' && c != '~') return {};
  const size_t end = std::min(line.find_first_not_of(c, start), line.size());
  return end - start >= 3 ? line.substr(start, end - start) : std::string_view{};
}

// The text with every line of a fenced code block (its fences included) emptied, so that
// nothing in code is read as a heading or a link while the line numbers stay.
std::string without_code_blocks(std::string_view markdown) {
  std::string out;
  std::string_view open;  // the fence of the block we are in, if any
  for (const std::string_view line : split_lines(markdown)) {
    const std::string_view fence = fence_of(line);
    if (open.empty() && !fence.empty()) {
      open = fence;
    } else if (!open.empty()) {
      // A closing fence: the opener's character, at least as long, nothing after it.
      const size_t rest = line.find_first_not_of(" \t", line.find(fence) + fence.size());
      if (!fence.empty() && fence[0] == open[0] && fence.size() >= open.size() &&
          rest == std::string_view::npos) {
        open = {};
      }
    } else {
      out += line;
    }
    out += '\n';
  }
  out.pop_back();
  return out;
}

// The text with every inline code span (`x`, ``x ` y``) blanked to spaces, newlines kept. A span
// ends at the next backtick run of the same length within its paragraph; an unmatched run is
// literal text.
std::string without_inline_code(std::string text) {
  size_t i = 0;
  while ((i = text.find('`', i)) != std::string::npos) {
    const size_t run = std::min(text.find_first_not_of('`', i), text.size()) - i;
    const size_t paragraph_end = std::min(text.find("\n\n", i), text.size());
    size_t close = i + run;
    while ((close = text.find(std::string(run, '`'), close)) < paragraph_end &&
           close + run < text.size() && text[close + run] == '`') {
      close = text.find_first_not_of('`', close);
    }
    if (close >= paragraph_end) {
      i += run;
      continue;
    }
    for (size_t k = i; k < close + run; ++k) {
      if (text[k] != '\n') text[k] = ' ';
    }
    i = close + run;
  }
  return text;
}

// The target after an inline link's "](": <...>, or up to whitespace or the unbalanced ")".
std::string inline_target(std::string_view text, size_t start) {
  while (start < text.size() && std::isspace(static_cast<unsigned char>(text[start]))) ++start;
  if (start < text.size() && text[start] == '<') {
    const size_t end = text.find('>', start);
    return end == std::string_view::npos ? std::string{}
                                         : std::string(text.substr(start + 1, end - start - 1));
  }
  int depth = 0;
  size_t end = start;
  for (; end < text.size(); ++end) {
    const char c = text[end];
    if (std::isspace(static_cast<unsigned char>(c))) break;
    if (c == '(') ++depth;
    if (c == ')' && depth-- == 0) break;
  }
  return std::string(text.substr(start, end - start));
}

bool is_external(std::string_view target) {
  static const std::regex scheme("^[A-Za-z][A-Za-z0-9+.-]*:");
  return target.starts_with("//") || std::regex_search(target.begin(), target.end(), scheme);
}

std::string percent_decoded(std::string_view text) {
  std::string out;
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '%' && i + 2 < text.size() &&
        std::isxdigit(static_cast<unsigned char>(text[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(text[i + 2]))) {
      out += static_cast<char>(std::stoi(std::string(text.substr(i + 1, 2)), nullptr, 16));
      i += 2;
    } else {
      out += text[i];
    }
  }
  return out;
}

// The text a heading line renders as, for its slug: the #'s and a closing # sequence removed,
// links reduced to their text.
std::string heading_text(std::string_view line) {
  static const std::regex link(R"(!?\[([^\]]*)\]\([^)]*\))");
  std::string text(line.substr(line.find_first_not_of(' ')));
  text.erase(0, text.find_first_not_of('#'));
  text.erase(0, text.find_first_not_of(" \t"));
  text.erase(text.find_last_not_of(" \t") + 1);
  const size_t hashes = text.find_last_not_of('#');
  if (hashes != std::string::npos && hashes + 1 < text.size() && text[hashes] == ' ') {
    text.erase(hashes);
  }
  return std::regex_replace(text, link, "$1");
}

bool is_atx_heading(std::string_view line) {
  static const std::regex atx("^ {0,3}#{1,6}([ \t].*)?$");
  return std::regex_match(line.begin(), line.end(), atx);
}

// A setext underline (=== or ---) below a line of paragraph text, not a list item, table row,
// quote or heading.
bool is_setext_heading(std::string_view text, std::string_view underline) {
  static const std::regex rule("^ {0,3}(=+|-+)[ \t]*$");
  static const std::regex not_paragraph(R"(^\s*$|^ {0,3}([-*+>|#]|\d+[.)]))");
  return std::regex_match(underline.begin(), underline.end(), rule) &&
         !std::regex_search(text.begin(), text.end(), not_paragraph);
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot open the Markdown file");
  return {std::istreambuf_iterator<char>(in), {}};
}

// Runs `git ls-files` in root; false when that fails (no git, or not a work tree).
bool git_markdown_files(const fs::path& root, std::vector<fs::path>& files) {
  std::string quoted = "'";
  for (const char c : root.string()) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  quoted += "'";
  const std::string command = "git -C " + quoted +
                              " ls-files -z --cached --others --exclude-standard -- '*.md' "
                              "2>/dev/null";
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return false;
  std::string out;
  char buffer[4096];
  for (size_t n; (n = fread(buffer, 1, sizeof buffer, pipe)) > 0;) out.append(buffer, n);
  const int status = pclose(pipe);
  if (status == -1 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) return false;
  for (size_t start = 0, end; (end = out.find('\0', start)) != std::string::npos; start = end + 1) {
    const fs::path file = out.substr(start, end - start);
    // A tracked file deleted from the work tree is listed too.
    if (fs::is_regular_file(root / file)) files.push_back(file);
  }
  return true;
}

}  // namespace

std::string heading_slug(std::string_view heading_text) {
  std::string slug;
  for (size_t i = 0; i < heading_text.size();) {
    const auto c = static_cast<unsigned char>(heading_text[i]);
    if (c < 0x80) {
      if (std::isalnum(c) || c == '_' || c == '-') slug += static_cast<char>(std::tolower(c));
      if (c == ' ') slug += '-';
      ++i;
      continue;
    }
    // A multi-byte UTF-8 character. GitHub keeps letters of any script; we keep every character
    // but those of the punctuation and symbol blocks (Latin-1's, U+2000-U+2BFF, CJK
    // punctuation, emoji), and lowercase ASCII only.
    const size_t length = c >= 0xF0 ? 4 : c >= 0xE0 ? 3 : c >= 0xC0 ? 2 : 1;
    char32_t code = length == 1 ? c : c & (0x7F >> length);
    for (size_t k = 1; k < length && i + k < heading_text.size(); ++k) {
      code = (code << 6) | (static_cast<unsigned char>(heading_text[i + k]) & 0x3F);
    }
    const bool symbol = (code >= 0xA0 && code <= 0xBF) || code == 0xD7 || code == 0xF7 ||
                        (code >= 0x2000 && code <= 0x2BFF) || (code >= 0x3000 && code <= 0x303F) ||
                        code >= 0x1F000;
    if (!symbol) slug += heading_text.substr(i, length);
    i += length;
  }
  return slug;
}

std::set<std::string> heading_anchors(std::string_view markdown) {
  const std::string text = without_code_blocks(markdown);
  const std::vector<std::string_view> lines = split_lines(text);
  std::set<std::string> anchors;
  std::map<std::string, int> repeats;
  for (size_t i = 0; i < lines.size(); ++i) {
    std::string heading;
    if (is_atx_heading(lines[i])) {
      heading = heading_text(lines[i]);
    } else if (i > 0 && is_setext_heading(lines[i - 1], lines[i])) {
      heading = heading_text(lines[i - 1]);
    } else {
      continue;
    }
    const std::string slug = heading_slug(heading);
    std::string anchor = slug;
    // GitHub numbers a repeated slug, skipping any number another heading already took.
    while (anchors.contains(anchor)) anchor = slug + "-" + std::to_string(++repeats[slug]);
    anchors.insert(anchor);
  }
  return anchors;
}

std::vector<Link> links(std::string_view markdown) {
  const std::string text = without_inline_code(without_code_blocks(markdown));
  std::vector<Link> found;
  const auto line_of = [&](size_t offset) {
    return 1 + static_cast<int>(std::count(text.begin(), text.begin() + offset, '\n'));
  };
  for (size_t at = 0; (at = text.find("](", at)) != std::string::npos; at += 2) {
    std::string target = inline_target(text, at + 2);
    if (!target.empty()) found.push_back({line_of(at), std::move(target)});
  }
  static const std::regex definition(R"(^ {0,3}\[[^\]]+\]:[ \t]*<?([^\s>]+))");
  int line_number = 0;
  for (const std::string_view line : split_lines(text)) {
    ++line_number;
    std::match_results<std::string_view::const_iterator> match;
    if (std::regex_search(line.begin(), line.end(), match, definition)) {
      found.push_back({line_number, match[1].str()});
    }
  }
  std::stable_sort(found.begin(), found.end(),
                   [](const Link& a, const Link& b) { return a.line < b.line; });
  return found;
}

std::vector<fs::path> markdown_files(const fs::path& root) {
  std::vector<fs::path> files;
  if (!git_markdown_files(root, files)) {
    files.clear();
    for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator();
         ++it) {
      const std::string name = it->path().filename().string();
      const bool top = it.depth() == 0;
      if (it->is_directory() &&
          (name.starts_with(".") ||
           (top && (name.starts_with("build") || name == "runs" || name == "out")))) {
        it.disable_recursion_pending();
      } else if (it->is_regular_file() && it->path().extension() == ".md") {
        files.push_back(it->path().lexically_relative(root));
      }
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<std::string> broken_links(const fs::path& root) {
  std::vector<std::string> broken;
  std::map<fs::path, std::set<std::string>> anchors_of;  // by path relative to root
  const auto anchors = [&](const fs::path& file) -> const std::set<std::string>& {
    auto it = anchors_of.find(file);
    if (it == anchors_of.end()) {
      it = anchors_of.emplace(file, heading_anchors(read_text(root / file))).first;
    }
    return it->second;
  };
  for (const fs::path& file : markdown_files(root)) {
    for (const Link& link : links(read_text(root / file))) {
      if (is_external(link.target)) continue;
      const size_t hash = link.target.find('#');
      const std::string path =
          percent_decoded(link.target.substr(0, std::min(link.target.find('?'), hash)));
      const std::string anchor =
          hash == std::string::npos ? "" : percent_decoded(link.target.substr(hash + 1));
      // GitHub resolves a path from "/" at the repository's root.
      const fs::path target = path.empty() ? file
                                           : (path.starts_with("/") ? fs::path(path.substr(1))
                                                                    : file.parent_path() / path)
                                                 .lexically_normal();
      const std::string where = file.string() + ":" + std::to_string(link.line) + ": ";
      if (!fs::exists(root / target)) {
        broken.push_back(where + "broken link '" + link.target + "'");
      } else if (!anchor.empty() && target.extension() == ".md" &&
                 fs::is_regular_file(root / target) && !anchors(target).contains(anchor)) {
        broken.push_back(where + "no heading '#" + anchor + "' in " + target.string());
      }
    }
  }
  return broken;
}

}  // namespace surgym::docs
