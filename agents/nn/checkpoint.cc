#include "agents/nn/checkpoint.h"

#include <bit>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string_view>

#include "common/files.h"
#include "common/hash.h"

namespace surgym::agents::nn {
namespace {

static_assert(std::endian::native == std::endian::little, "checkpoints assume little-endian");
constexpr char kMagic[8] = {'S', 'U', 'R', 'G', 'Y', 'M', 'C', 'K'};

using common::fnv1a;

template <typename T>
void append(std::vector<std::byte>& out, const T& value) {
  const auto* p = reinterpret_cast<const std::byte*>(&value);
  out.insert(out.end(), p, p + sizeof(T));
}

void append_bytes(std::vector<std::byte>& out, const void* data, std::size_t size) {
  const auto* p = static_cast<const std::byte*>(data);
  out.insert(out.end(), p, p + size);
}

// Bounds-checked reading of the serialised form.
class Reader {
 public:
  Reader(std::span<const std::byte> bytes, const std::string& source)
      : bytes_(bytes), source_(source) {}
  template <typename T>
  T read(const char* what) {
    T value;
    std::memcpy(&value, take(sizeof(T), what).data(), sizeof(T));
    return value;
  }
  std::span<const std::byte> take(std::uint64_t size, const char* what) {
    if (size > bytes_.size() - pos_)
      throw CheckpointError(source_ + ": truncated checkpoint (file ends inside the " + what + ")");
    auto out = bytes_.subspan(pos_, size);
    pos_ += size;
    return out;
  }
  std::size_t pos() const { return pos_; }

 private:
  std::span<const std::byte> bytes_;
  const std::string& source_;
  std::size_t pos_ = 0;
};

}  // namespace

template <typename T>
void Checkpoint::put_raw(const std::string& name, std::span<const T> values) {
  std::vector<std::byte> data(values.size_bytes());
  if (!values.empty()) std::memcpy(data.data(), values.data(), values.size_bytes());
  sections_[name] = std::move(data);
}

void Checkpoint::put(const std::string& name, std::span<const float> values) {
  put_raw(name, values);
}
void Checkpoint::put(const std::string& name, std::span<const double> values) {
  put_raw(name, values);
}
void Checkpoint::put(const std::string& name, std::span<const std::uint64_t> values) {
  put_raw(name, values);
}

template <typename T>
std::vector<T> Checkpoint::get_raw(const std::string& name, long long count) const {
  const auto it = sections_.find(name);
  if (it == sections_.end())
    throw CheckpointError(source_ + ": checkpoint has no section '" + name + "'");
  const auto& data = it->second;
  if (data.size() % sizeof(T) != 0 ||
      (count >= 0 && data.size() != static_cast<std::size_t>(count) * sizeof(T)))
    throw CheckpointError(source_ + ": section '" + name + "' holds " +
                          std::to_string(data.size() / sizeof(T)) + " values, expected " +
                          std::to_string(count));
  std::vector<T> out(data.size() / sizeof(T));
  if (!out.empty()) std::memcpy(out.data(), data.data(), data.size());
  return out;
}

std::vector<float> Checkpoint::floats(const std::string& name, long long count) const {
  return get_raw<float>(name, count);
}
std::vector<double> Checkpoint::doubles(const std::string& name, long long count) const {
  return get_raw<double>(name, count);
}
std::vector<std::uint64_t> Checkpoint::words(const std::string& name, long long count) const {
  return get_raw<std::uint64_t>(name, count);
}

std::vector<std::byte> Checkpoint::serialize() const {
  std::vector<std::byte> out;
  append_bytes(out, kMagic, sizeof(kMagic));
  append(out, kVersion);
  const std::string text = header.dump();
  append(out, static_cast<std::uint64_t>(text.size()));
  append_bytes(out, text.data(), text.size());
  append(out, static_cast<std::uint32_t>(sections_.size()));
  for (const auto& [name, data] : sections_) {
    append(out, static_cast<std::uint32_t>(name.size()));
    append_bytes(out, name.data(), name.size());
    append(out, static_cast<std::uint64_t>(data.size()));
    append_bytes(out, data.data(), data.size());
  }
  append(out, fnv1a(out));
  return out;
}

void Checkpoint::save(const std::filesystem::path& path) const {
  const auto bytes = serialize();
  try {
    common::write_file_atomically(
        path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  } catch (const std::runtime_error& e) {
    throw CheckpointError(e.what());
  }
}

Checkpoint Checkpoint::load(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw CheckpointError(path.string() + ": cannot open checkpoint");
  std::vector<char> raw((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  return parse(std::as_bytes(std::span(raw)), path.string());
}

Checkpoint Checkpoint::parse(std::span<const std::byte> bytes, const std::string& source) {
  Reader in(bytes, source);
  if (bytes.size() < sizeof(kMagic) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0)
    throw CheckpointError(source + ": not a surgym checkpoint (no SURGYMCK signature)");
  in.take(sizeof(kMagic), "signature");
  const auto version = in.read<std::uint32_t>("version");
  if (version != kVersion)
    throw CheckpointError(source + ": checkpoint format version " + std::to_string(version) +
                          ", this build reads version " + std::to_string(kVersion));
  Checkpoint out;
  out.source_ = source;
  const auto header_size = in.read<std::uint64_t>("header size");
  const auto header_bytes = in.take(header_size, "header");
  const auto sections = in.read<std::uint32_t>("section count");
  for (std::uint32_t s = 0; s < sections; ++s) {
    const auto name_size = in.read<std::uint32_t>("section name size");
    const auto name = in.take(name_size, "section name");
    const auto data_size = in.read<std::uint64_t>("section size");
    const auto data = in.take(data_size, "section data");
    out.sections_[std::string(reinterpret_cast<const char*>(name.data()), name.size())] =
        std::vector<std::byte>(data.begin(), data.end());
  }
  const std::size_t body = in.pos();
  const auto stored = in.read<std::uint64_t>("checksum");
  if (stored != fnv1a(bytes.first(body)))
    throw CheckpointError(source + ": checkpoint checksum mismatch (the file is damaged)");
  if (in.pos() != bytes.size())
    throw CheckpointError(source + ": " + std::to_string(bytes.size() - in.pos()) +
                          " unexpected bytes after the checkpoint's end");
  try {
    out.header = nlohmann::json::parse(
        std::string(reinterpret_cast<const char*>(header_bytes.data()), header_bytes.size()));
  } catch (const nlohmann::json::exception& e) {
    throw CheckpointError(source + ": checkpoint header is not JSON: " + e.what());
  }
  return out;
}

}  // namespace surgym::agents::nn
