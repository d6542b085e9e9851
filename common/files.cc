#include "common/files.h"

#include <fstream>
#include <stdexcept>
#include <system_error>

namespace surgym::common {

void write_file_atomically(const std::filesystem::path& path, std::string_view bytes) {
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) throw std::runtime_error(tmp.string() + ": cannot write (disk full?)");
  }
  std::error_code error;
  std::filesystem::rename(tmp, path, error);
  if (error)
    throw std::runtime_error(path.string() + ": cannot rename into place: " + error.message());
}

void write_json_atomically(const std::filesystem::path& path, const nlohmann::json& json) {
  write_file_atomically(path, json.dump(2) + "\n");
}

}  // namespace surgym::common
