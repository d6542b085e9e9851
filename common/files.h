// Files written whole or not at all: the text goes to PATH.tmp, which is then renamed over
// PATH, so a reader (or a crash) never sees half a file.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string_view>

namespace surgym::common {

// Throws std::runtime_error naming the file when it cannot be written or renamed.
void write_file_atomically(const std::filesystem::path& path, std::string_view bytes);
// The JSON indented by 2, with a final newline.
void write_json_atomically(const std::filesystem::path& path, const nlohmann::json& json);

}  // namespace surgym::common
