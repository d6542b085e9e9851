#include "agents/demos/demo_file.h"

#include <hdf5.h>

#include <cstring>
#include <nlohmann/json.hpp>
#include <system_error>
#include <tuple>
#include <utility>

namespace surgym::agents::demos {
namespace {

namespace fs = std::filesystem;

constexpr const char* kFormat = "surgym-demos";
constexpr long long kFormatVersion = 1;

// HDF5 prints its error stack to stderr by default; ours are exceptions with one line.
void silence_hdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// The innermost message of HDF5's error stack ("truncated file: eof = ..."), or "".
std::string hdf5_reason() {
  std::string reason;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_DOWNWARD,
      [](unsigned, const H5E_error2_t* e, void* out) -> herr_t {
        if (e->desc && *e->desc) *static_cast<std::string*>(out) = e->desc;
        return 0;
      },
      &reason);
  return reason;
}

// An HDF5 object id, closed by the function that fits its kind.
class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(Handle&& other) noexcept { *this = std::move(other); }
  Handle& operator=(Handle&& other) noexcept {
    std::swap(id_, other.id_);
    std::swap(close_, other.close_);
    return *this;
  }
  ~Handle() {
    if (id_ >= 0 && close_) close_(id_);
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

// Errors name the file and the object at fault.
struct Where {
  std::string file;
  [[noreturn]] void fail(const std::string& what) const { throw DemoFileError(file + ": " + what); }
  void check(herr_t status, const std::string& what) const {
    if (status < 0) {
      const std::string reason = hdf5_reason();
      fail(what + (reason.empty() ? "" : " (" + reason + ")"));
    }
  }
  Handle checked(hid_t id, herr_t (*close)(hid_t), const std::string& what) const {
    check(id < 0 ? -1 : 0, what);
    return Handle(id, close);
  }
};

Handle string_type() {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  return type;
}

Handle simple_space(const std::vector<hsize_t>& dims) {
  return Handle(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
}

// --- writing -------------------------------------------------------------------------------

void write_attribute(const Where& w, hid_t object, const std::string& name, hid_t file_type,
                     hid_t memory_type, const std::vector<hsize_t>& dims, const void* data) {
  const Handle space = dims.empty() ? Handle(H5Screate(H5S_SCALAR), H5Sclose) : simple_space(dims);
  const Handle attribute =
      w.checked(H5Acreate2(object, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                H5Aclose, "cannot write attribute " + name);
  w.check(H5Awrite(attribute.get(), memory_type, data), "cannot write attribute " + name);
}

void write_text(const Where& w, hid_t object, const std::string& name, const std::string& text) {
  const Handle type = string_type();
  const char* p = text.c_str();
  write_attribute(w, object, name, type.get(), type.get(), {}, &p);
}

void write_texts(const Where& w, hid_t object, const std::string& name,
                 const std::vector<std::string>& texts) {
  const Handle type = string_type();
  std::vector<const char*> pointers;
  for (const auto& t : texts) pointers.push_back(t.c_str());
  write_attribute(w, object, name, type.get(), type.get(), {texts.size()}, pointers.data());
}

void write_integers(const Where& w, hid_t object, const std::string& name,
                    const std::vector<long long>& values, bool scalar = false) {
  static_assert(sizeof(long long) == sizeof(std::int64_t));
  write_attribute(w, object, name, H5T_STD_I64LE, H5T_NATIVE_LLONG,
                  scalar ? std::vector<hsize_t>{} : std::vector<hsize_t>{values.size()},
                  values.data());
}

void write_reals(const Where& w, hid_t object, const std::string& name,
                 const std::vector<double>& values) {
  write_attribute(w, object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {values.size()},
                  values.data());
}

Handle create_group(const Where& w, hid_t parent, const std::string& name) {
  return w.checked(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                   H5Gclose, "cannot create group " + name);
}

void write_dataset(const Where& w, hid_t parent, const std::string& name, hid_t file_type,
                   hid_t memory_type, const std::vector<hsize_t>& dims, const void* data,
                   bool compress = false) {
  const Handle space = simple_space(dims);
  Handle properties(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  // Images: one frame a chunk, deflated (h5py and robomimic read it transparently).
  if (compress && dims.size() >= 3 && dims[0] > 0 && H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0) {
    std::vector<hsize_t> chunk = dims;
    chunk[0] = 1;
    H5Pset_chunk(properties.get(), static_cast<int>(chunk.size()), chunk.data());
    H5Pset_deflate(properties.get(), 4);
  }
  const Handle dataset = w.checked(H5Dcreate2(parent, name.c_str(), file_type, space.get(),
                                              H5P_DEFAULT, properties.get(), H5P_DEFAULT),
                                   H5Dclose, "cannot create dataset " + name);
  if (dims.empty() || dims[0] > 0)
    w.check(H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
            "cannot write dataset " + name);
}

const char* kind_name(envs::Space::Kind kind) {
  switch (kind) {
    case envs::Space::Kind::kBox:
      return "Box";
    case envs::Space::Kind::kDiscrete:
      return "Discrete";
    case envs::Space::Kind::kMultiDiscrete:
      return "MultiDiscrete";
    case envs::Space::Kind::kDict:
      return "Dict";
  }
  return "?";
}

void write_space(const Where& w, hid_t parent, const std::string& name, const envs::Space& space) {
  const Handle group = create_group(w, parent, name);
  write_text(w, group.get(), "kind", kind_name(space.kind()));
  switch (space.kind()) {
    case envs::Space::Kind::kBox:
      write_integers(w, group.get(), "shape", {space.shape().begin(), space.shape().end()});
      write_text(w, group.get(), "dtype", envs::dtype_name(space.dtype()));
      write_reals(w, group.get(), "low", space.low());
      write_reals(w, group.get(), "high", space.high());
      break;
    case envs::Space::Kind::kDiscrete:
      write_integers(w, group.get(), "n", {space.nvec().at(0)}, true);
      break;
    case envs::Space::Kind::kMultiDiscrete:
      write_integers(w, group.get(), "nvec", {space.nvec().begin(), space.nvec().end()});
      break;
    case envs::Space::Kind::kDict: {
      std::vector<std::string> keys;
      for (const auto& [key, entry] : space.entries()) {
        keys.push_back(key);
        write_space(w, group.get(), key, entry);
      }
      write_texts(w, group.get(), "keys", keys);
      break;
    }
  }
}

// --- the layout of observations and actions --------------------------------------------------

// A leaf of a space (a Box, Discrete or MultiDiscrete, under any Dicts): where it lies in a
// raw buffer and its dataset's shape and types. Dict entries are "obs/<key>" datasets.
struct Leaf {
  std::string path;  // under the demo group, e.g. "obs" or "obs/desired_goal"
  std::size_t offset = 0, bytes = 0;
  std::vector<hsize_t> shape;  // per row
  hid_t file_type = -1, memory_type = -1;
};

void leaves_of(const envs::Space& space, const std::string& path, std::size_t offset,
               std::vector<Leaf>& out) {
  if (space.kind() == envs::Space::Kind::kDict) {
    for (const auto& [key, entry] : space.entries()) {
      if (key.empty() || key.find('/') != std::string::npos || key == ".")
        throw std::invalid_argument("demonstrations: Dict entry '" + key +
                                    "' cannot name an HDF5 dataset");
      leaves_of(entry, path + "/" + key, offset + space.entry_offset(key), out);
    }
    return;
  }
  Leaf leaf;
  leaf.path = path;
  leaf.offset = offset;
  leaf.bytes = space.byte_size();
  if (space.kind() == envs::Space::Kind::kBox) {
    for (int d : space.shape()) leaf.shape.push_back(static_cast<hsize_t>(d));
    switch (space.dtype()) {
      case envs::DType::kFloat32:
        leaf.file_type = H5T_IEEE_F32LE;
        leaf.memory_type = H5T_NATIVE_FLOAT;
        break;
      case envs::DType::kUInt8:
        leaf.file_type = H5T_STD_U8LE;
        leaf.memory_type = H5T_NATIVE_UINT8;
        break;
      case envs::DType::kInt64:
        leaf.file_type = H5T_STD_I64LE;
        leaf.memory_type = H5T_NATIVE_INT64;
        break;
    }
  } else {
    if (space.kind() == envs::Space::Kind::kMultiDiscrete) leaf.shape = {space.nvec().size()};
    leaf.file_type = H5T_STD_I64LE;
    leaf.memory_type = H5T_NATIVE_INT64;
  }
  out.push_back(std::move(leaf));
}

std::vector<hsize_t> rows_of(hsize_t rows, const std::vector<hsize_t>& shape) {
  std::vector<hsize_t> dims = {rows};
  dims.insert(dims.end(), shape.begin(), shape.end());
  return dims;
}

// The actions dataset's per-row shape (Box: its shape; MultiDiscrete: heads; Discrete: none).
std::vector<hsize_t> action_shape(const envs::Space& space) {
  if (space.kind() == envs::Space::Kind::kBox)
    return std::vector<hsize_t>(space.shape().begin(), space.shape().end());
  if (space.kind() == envs::Space::Kind::kDiscrete) return {};
  return {space.size()};
}

bool integer_actions(const envs::Space& space) { return space.kind() != envs::Space::Kind::kBox; }

void check_episode(const DemoSet& set, const DemoEpisode& e) {
  const auto T = static_cast<std::size_t>(e.length());
  const std::size_t obs_bytes = set.observation_space.byte_size();
  const std::size_t A = set.action_space.size(), I = set.info_fields.size();
  if (e.obs.size() != (T + 1) * obs_bytes || e.actions.size() != T * A || e.costs.size() != T ||
      e.terminated.size() != T || e.truncated.size() != T || e.infos.size() != (T + 1) * I)
    throw std::invalid_argument("demonstrations: an episode of " + std::to_string(T) +
                                " steps whose arrays do not have T (+1) rows of the spaces' sizes");
}

// --- reading -------------------------------------------------------------------------------

bool exists(hid_t parent, const std::string& name) {
  return H5Lexists(parent, name.c_str(), H5P_DEFAULT) > 0;
}

Handle open_group(const Where& w, hid_t parent, const std::string& name, const std::string& shown) {
  if (!exists(parent, name)) w.fail(shown + " is missing");
  Handle group(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), H5Gclose);
  if (!group.valid()) w.fail(shown + " is not a group");
  return group;
}

Handle open_attribute(const Where& w, hid_t object, const std::string& name,
                      const std::string& shown) {
  if (H5Aexists(object, name.c_str()) <= 0) w.fail("attribute " + shown + " is missing");
  return w.checked(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose,
                   "cannot open attribute " + shown);
}

hssize_t attribute_elements(const Handle& attribute) {
  const Handle space(H5Aget_space(attribute.get()), H5Sclose);
  return H5Sget_simple_extent_npoints(space.get());
}

// Strings: variable-length (ours, h5py's) or fixed-length (other writers').
std::vector<std::string> read_texts(const Where& w, hid_t object, const std::string& name,
                                    const std::string& shown) {
  const Handle attribute = open_attribute(w, object, name, shown);
  const Handle type(H5Aget_type(attribute.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_STRING) w.fail("attribute " + shown + " is not text");
  const auto n = static_cast<std::size_t>(attribute_elements(attribute));
  std::vector<std::string> out;
  if (H5Tis_variable_str(type.get()) > 0) {
    const Handle memory = string_type();
    std::vector<char*> pointers(n, nullptr);
    w.check(H5Aread(attribute.get(), memory.get(), pointers.data()),
            "cannot read attribute " + shown);
    for (char* p : pointers) {
      out.emplace_back(p ? p : "");
      H5free_memory(p);
    }
  } else {
    const std::size_t size = H5Tget_size(type.get());
    const Handle memory(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(memory.get(), size);
    std::vector<char> buffer(n * size);
    w.check(H5Aread(attribute.get(), memory.get(), buffer.data()),
            "cannot read attribute " + shown);
    for (std::size_t i = 0; i < n; ++i)
      out.emplace_back(buffer.data() + i * size, strnlen(buffer.data() + i * size, size));
  }
  return out;
}

std::string read_text(const Where& w, hid_t object, const std::string& name,
                      const std::string& shown) {
  const auto texts = read_texts(w, object, name, shown);
  if (texts.size() != 1) w.fail("attribute " + shown + " is not one text");
  return texts[0];
}

template <class T>
std::vector<T> read_numbers(const Where& w, hid_t object, const std::string& name,
                            const std::string& shown, hid_t memory_type) {
  const Handle attribute = open_attribute(w, object, name, shown);
  const Handle type(H5Aget_type(attribute.get()), H5Tclose);
  const H5T_class_t kind = H5Tget_class(type.get());
  if (kind != H5T_INTEGER && kind != H5T_FLOAT) w.fail("attribute " + shown + " is not numeric");
  std::vector<T> out(static_cast<std::size_t>(attribute_elements(attribute)));
  if (!out.empty())
    w.check(H5Aread(attribute.get(), memory_type, out.data()), "cannot read attribute " + shown);
  return out;
}

long long read_integer(const Where& w, hid_t object, const std::string& name,
                       const std::string& shown) {
  const auto v = read_numbers<long long>(w, object, name, shown, H5T_NATIVE_LLONG);
  if (v.size() != 1) w.fail("attribute " + shown + " is not one number");
  return v[0];
}

envs::DType dtype_of(const Where& w, const std::string& name, const std::string& shown) {
  for (auto d : {envs::DType::kFloat32, envs::DType::kUInt8, envs::DType::kInt64})
    if (name == envs::dtype_name(d)) return d;
  w.fail(shown + ": unknown dtype '" + name + "'");
}

envs::Space read_space(const Where& w, hid_t parent, const std::string& name,
                       const std::string& shown) {
  const Handle group = open_group(w, parent, name, shown);
  const std::string kind = read_text(w, group.get(), "kind", shown + ".kind");
  const auto count = [&](const std::string& key, long long value) {
    if (value < 1 || value > (1LL << 31)) w.fail(shown + "." + key + " out of range");
    return static_cast<int>(value);
  };
  if (kind == "Box") {
    std::vector<int> shape;
    for (long long d :
         read_numbers<long long>(w, group.get(), "shape", shown + ".shape", H5T_NATIVE_LLONG))
      shape.push_back(count("shape", d));
    const envs::DType dtype =
        dtype_of(w, read_text(w, group.get(), "dtype", shown + ".dtype"), shown);
    auto low = read_numbers<double>(w, group.get(), "low", shown + ".low", H5T_NATIVE_DOUBLE);
    auto high = read_numbers<double>(w, group.get(), "high", shown + ".high", H5T_NATIVE_DOUBLE);
    std::size_t size = 1;
    for (int d : shape) size *= static_cast<std::size_t>(d);
    if (low.size() != size || high.size() != size)
      w.fail(shown + ": low/high have " + std::to_string(low.size()) + "/" +
             std::to_string(high.size()) + " elements, the shape " + std::to_string(size));
    return envs::Space::box(shape, std::move(low), std::move(high), dtype);
  }
  if (kind == "Discrete") return envs::Space::discrete(read_integer(w, group.get(), "n", shown));
  if (kind == "MultiDiscrete") {
    auto nvec = read_numbers<long long>(w, group.get(), "nvec", shown + ".nvec", H5T_NATIVE_LLONG);
    for (long long n : nvec) count("nvec", n);
    return envs::Space::multi_discrete({nvec.begin(), nvec.end()});
  }
  if (kind == "Dict") {
    std::vector<std::pair<std::string, envs::Space>> entries;
    for (const auto& key : read_texts(w, group.get(), "keys", shown + ".keys"))
      entries.emplace_back(key, read_space(w, group.get(), key, shown + "/" + key));
    return envs::Space::dict(std::move(entries));
  }
  w.fail(shown + ": unknown space kind '" + kind + "'");
}

// Reads dataset `path` (relative to `parent`, shown as `shown`) of exactly `dims` into `out`.
void read_dataset(const Where& w, hid_t parent, const std::string& path, const std::string& shown,
                  hid_t memory_type, const std::vector<hsize_t>& dims, void* out) {
  if (path.find('/') == std::string::npos
          ? !exists(parent, path)
          : H5Oexists_by_name(parent, path.c_str(), H5P_DEFAULT) <= 0)
    w.fail(shown + " is missing");
  const Handle dataset =
      w.checked(H5Dopen2(parent, path.c_str(), H5P_DEFAULT), H5Dclose, shown + " is not a dataset");
  const Handle space(H5Dget_space(dataset.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> found(rank > 0 ? rank : 0);
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), found.data(), nullptr);
  if (found != dims) {
    const auto text = [](const std::vector<hsize_t>& d) {
      std::string s = "(";
      for (std::size_t i = 0; i < d.size(); ++i) s += (i ? ", " : "") + std::to_string(d[i]);
      return s + (d.size() == 1 ? ",)" : ")");
    };
    w.fail(shown + " has shape " + text(found) + ", expected " + text(dims));
  }
  const Handle type(H5Dget_type(dataset.get()), H5Tclose);
  const H5T_class_t kind = H5Tget_class(type.get());
  if (kind != H5T_INTEGER && kind != H5T_FLOAT) w.fail(shown + " is not numeric");
  if (dims[0] > 0)
    w.check(H5Dread(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out),
            "cannot read " + shown + " (damaged file?)");
}

nlohmann::json env_args_json(const common::KeyValues& args) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [k, v] : args) j[k] = v;
  return j;
}

}  // namespace

long long DemoSet::total_steps() const {
  long long total = 0;
  for (const auto& e : episodes) total += e.length();
  return total;
}

struct DemoWriter::File {
  Where where;
  Handle file, data;
  DemoSet header;  // without episodes
  std::vector<Leaf> obs_leaves;
};

DemoWriter::DemoWriter(const fs::path& path, const DemoSet& header)
    : file_(std::make_unique<File>()), path_(path), temporary_(path.string() + ".tmp") {
  silence_hdf5();
  File& f = *file_;
  f.where.file = path.string();
  f.header.env_id = header.env_id;
  f.header.env_args = header.env_args;
  f.header.policy = header.policy;
  f.header.observation_space = header.observation_space;
  f.header.action_space = header.action_space;
  f.header.info_fields = header.info_fields;
  leaves_of(header.observation_space, "obs", 0, f.obs_leaves);
  if (header.action_space.kind() == envs::Space::Kind::kDict)
    throw std::invalid_argument("demonstrations: Dict action spaces are not supported");
  for (const auto& field : header.info_fields)
    if (field.empty() || field.find('/') != std::string::npos)
      throw std::invalid_argument("demonstrations: info field '" + field +
                                  "' cannot name an HDF5 dataset");
  const Where& w = f.where;
  f.file = w.checked(H5Fcreate(temporary_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                     H5Fclose, "cannot create " + temporary_.string());
  const hid_t root = f.file.get();
  write_text(w, root, "format", kFormat);
  write_integers(w, root, "format_version", {kFormatVersion}, true);
  write_text(w, root, "env_id", header.env_id);
  write_text(w, root, "env_args", env_args_json(header.env_args).dump());
  write_text(w, root, "policy", header.policy);
  write_text(w, root, "observation_space", header.observation_space.describe());
  write_text(w, root, "action_space", header.action_space.describe());
  write_texts(w, root, "info_fields", header.info_fields);
  write_space(w, root, "observation_space", header.observation_space);
  write_space(w, root, "action_space", header.action_space);
  f.data = create_group(w, root, "data");
}

DemoWriter::~DemoWriter() {
  if (!file_) return;
  file_.reset();
  std::error_code ignored;
  fs::remove(temporary_, ignored);
}

void DemoWriter::write(const DemoEpisode& e) {
  if (!file_) throw std::logic_error("DemoWriter::write after close()");
  File& f = *file_;
  const Where& w = f.where;
  check_episode(f.header, e);
  const hsize_t T = static_cast<hsize_t>(e.length());
  const std::string name = "demo_" + std::to_string(episodes_);
  const Handle demo = create_group(w, f.data.get(), name);
  write_integers(w, demo.get(), "num_samples", {static_cast<long long>(T)}, true);
  write_attribute(w, demo.get(), "seed", H5T_STD_U64LE, H5T_NATIVE_UINT64, {}, &e.seed);

  // Observations: one dataset per leaf, rows gathered out of the raw buffers.
  const std::size_t obs_bytes = f.header.observation_space.byte_size();
  Handle obs_group;
  if (f.header.observation_space.kind() == envs::Space::Kind::kDict)
    obs_group = create_group(w, demo.get(), "obs");
  std::vector<std::byte> rows;
  for (const Leaf& leaf : f.obs_leaves) {
    rows.resize((T + 1) * leaf.bytes);
    for (hsize_t t = 0; t <= T; ++t)
      std::memcpy(rows.data() + t * leaf.bytes, e.obs.data() + t * obs_bytes + leaf.offset,
                  leaf.bytes);
    // Nested Dicts: the intermediate groups first.
    std::string relative = leaf.path.substr(leaf.path.find('/') + 1);
    hid_t parent = demo.get();
    std::vector<Handle> groups;
    if (obs_group.valid()) {
      parent = obs_group.get();
      for (std::size_t slash; (slash = relative.find('/')) != std::string::npos;) {
        const std::string part = relative.substr(0, slash);
        groups.push_back(exists(parent, part)
                             ? Handle(H5Gopen2(parent, part.c_str(), H5P_DEFAULT), H5Gclose)
                             : create_group(w, parent, part));
        parent = groups.back().get();
        relative = relative.substr(slash + 1);
      }
    }
    write_dataset(w, parent, relative, leaf.file_type, leaf.memory_type, rows_of(T + 1, leaf.shape),
                  rows.data(), leaf.memory_type == H5T_NATIVE_UINT8);
  }

  const auto& action_space = f.header.action_space;
  const std::vector<hsize_t> action_dims = rows_of(T, action_shape(action_space));
  if (integer_actions(action_space)) {
    std::vector<long long> actions(e.actions.size());
    for (std::size_t i = 0; i < actions.size(); ++i)
      actions[i] = static_cast<long long>(e.actions[i]);
    write_dataset(w, demo.get(), "actions", H5T_STD_I64LE, H5T_NATIVE_LLONG, action_dims,
                  actions.data());
  } else {
    write_dataset(w, demo.get(), "actions", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, action_dims,
                  e.actions.data());
  }
  write_dataset(w, demo.get(), "rewards", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {T}, e.rewards.data());
  write_dataset(w, demo.get(), "costs", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {T}, e.costs.data());
  std::vector<std::uint8_t> dones(T);
  for (hsize_t t = 0; t < T; ++t) dones[t] = e.terminated[t] || e.truncated[t];
  write_dataset(w, demo.get(), "terminated", H5T_STD_U8LE, H5T_NATIVE_UINT8, {T},
                e.terminated.data());
  write_dataset(w, demo.get(), "truncated", H5T_STD_U8LE, H5T_NATIVE_UINT8, {T},
                e.truncated.data());
  write_dataset(w, demo.get(), "dones", H5T_STD_U8LE, H5T_NATIVE_UINT8, {T}, dones.data());
  const Handle infos = create_group(w, demo.get(), "infos");
  const std::size_t I = f.header.info_fields.size();
  std::vector<double> column(T + 1);
  for (std::size_t k = 0; k < I; ++k) {
    for (hsize_t t = 0; t <= T; ++t) column[t] = e.infos[t * I + k];
    write_dataset(w, infos.get(), f.header.info_fields[k], H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                  {T + 1}, column.data());
  }
  ++episodes_;
  total_ += static_cast<long long>(T);
}

void DemoWriter::close() {
  if (!file_) throw std::logic_error("DemoWriter::close twice");
  {
    File& f = *file_;
    const Where& w = f.where;
    write_integers(w, f.data.get(), "total", {total_}, true);
    write_integers(w, f.data.get(), "num_episodes", {episodes_}, true);
    const nlohmann::json robomimic = {{"env_name", f.header.env_id},
                                      {"type", "surgym"},
                                      {"env_kwargs", env_args_json(f.header.env_args)}};
    write_text(w, f.data.get(), "env_args", robomimic.dump());
    f.data = Handle();
    const Handle file = std::move(f.file);
    w.check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "cannot write " + temporary_.string());
  }
  file_.reset();
  std::error_code error;
  fs::rename(temporary_, path_, error);
  if (error)
    throw DemoFileError(path_.string() + ": cannot rename " + temporary_.string() +
                        " into place: " + error.message());
}

void write_demos(const fs::path& path, const DemoSet& set) {
  DemoWriter writer(path, set);
  for (const auto& e : set.episodes) writer.write(e);
  writer.close();
}

DemoSet read_demos(const fs::path& path) {
  silence_hdf5();
  const Where w{path.string()};
  std::error_code error;
  if (!fs::is_regular_file(path, error)) w.fail("no such file");
  const htri_t is_hdf5 = H5Fis_hdf5(path.c_str());
  if (is_hdf5 == 0) w.fail("not an HDF5 file (a demonstration file is HDF5; see record-demos)");
  if (is_hdf5 < 0) w.fail("cannot be read");
  const Handle file = w.checked(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose,
                                "damaged or truncated HDF5 file");
  const hid_t root = file.get();
  if (H5Aexists(root, "format") <= 0)
    w.fail("an HDF5 file but no surgym demonstration file (no 'format' attribute)");
  const std::string format = read_text(w, root, "format", "format");
  if (format != kFormat)
    w.fail("format '" + format + "' is not '" + kFormat + "' (another program's file?)");
  const long long version = read_integer(w, root, "format_version", "format_version");
  if (version != kFormatVersion)
    w.fail("format version " + std::to_string(version) + "; this surgym reads version " +
           std::to_string(kFormatVersion));

  DemoSet set;
  set.env_id = read_text(w, root, "env_id", "env_id");
  const auto args =
      nlohmann::json::parse(read_text(w, root, "env_args", "env_args"), nullptr, false);
  if (!args.is_object()) w.fail("attribute env_args is not a JSON object");
  for (const auto& [key, value] : args.items()) {
    if (!value.is_string()) w.fail("env_args." + key + " is not text");
    set.env_args[key] = value.get<std::string>();
  }
  set.policy = read_text(w, root, "policy", "policy");
  set.info_fields = read_texts(w, root, "info_fields", "info_fields");
  set.observation_space = read_space(w, root, "observation_space", "observation_space");
  set.action_space = read_space(w, root, "action_space", "action_space");
  if (set.action_space.kind() == envs::Space::Kind::kDict)
    w.fail("action_space: a Dict (not supported)");
  std::vector<Leaf> leaves;
  try {
    leaves_of(set.observation_space, "obs", 0, leaves);
  } catch (const std::invalid_argument& e) {
    w.fail(e.what());
  }

  const Handle data = open_group(w, root, "data", "group data");
  const long long count = read_integer(w, data.get(), "num_episodes", "data.num_episodes");
  H5G_info_t info;
  w.check(H5Gget_info(data.get(), &info), "cannot list group data");
  if (count < 0 || static_cast<hsize_t>(count) != info.nlinks)
    w.fail("data.num_episodes is " + std::to_string(count) + " but data holds " +
           std::to_string(info.nlinks) + " entries");
  const std::size_t obs_bytes = set.observation_space.byte_size();
  const std::size_t A = set.action_space.size(), I = set.info_fields.size();
  const std::vector<hsize_t> shape = action_shape(set.action_space);
  long long total = 0;
  for (long long k = 0; k < count; ++k) {
    const std::string name = "demo_" + std::to_string(k), shown = "data/" + name;
    const Handle demo = open_group(w, data.get(), name, shown);
    const long long length = read_integer(w, demo.get(), "num_samples", shown + ".num_samples");
    if (length < 0) w.fail(shown + ".num_samples is negative");
    const auto T = static_cast<hsize_t>(length);
    DemoEpisode e;
    const auto seed =
        read_numbers<std::uint64_t>(w, demo.get(), "seed", shown + ".seed", H5T_NATIVE_UINT64);
    if (seed.size() != 1) w.fail("attribute " + shown + ".seed is not one number");
    e.seed = seed[0];

    e.obs.assign((T + 1) * obs_bytes, std::byte{0});
    std::vector<std::byte> rows;
    for (const Leaf& leaf : leaves) {
      rows.resize((T + 1) * leaf.bytes);
      read_dataset(w, demo.get(), leaf.path, shown + "/" + leaf.path, leaf.memory_type,
                   rows_of(T + 1, leaf.shape), rows.data());
      for (hsize_t t = 0; t <= T; ++t)
        std::memcpy(e.obs.data() + t * obs_bytes + leaf.offset, rows.data() + t * leaf.bytes,
                    leaf.bytes);
    }
    e.actions.resize(T * A);
    read_dataset(w, demo.get(), "actions", shown + "/actions", H5T_NATIVE_DOUBLE, rows_of(T, shape),
                 e.actions.data());
    e.rewards.resize(T);
    e.costs.resize(T);
    e.terminated.resize(T);
    e.truncated.resize(T);
    read_dataset(w, demo.get(), "rewards", shown + "/rewards", H5T_NATIVE_DOUBLE, {T},
                 e.rewards.data());
    read_dataset(w, demo.get(), "costs", shown + "/costs", H5T_NATIVE_DOUBLE, {T}, e.costs.data());
    read_dataset(w, demo.get(), "terminated", shown + "/terminated", H5T_NATIVE_UINT8, {T},
                 e.terminated.data());
    read_dataset(w, demo.get(), "truncated", shown + "/truncated", H5T_NATIVE_UINT8, {T},
                 e.truncated.data());
    e.infos.resize((T + 1) * I);
    std::vector<double> column(T + 1);
    for (std::size_t f = 0; f < I; ++f) {
      const std::string field = "infos/" + set.info_fields[f];
      read_dataset(w, demo.get(), field, shown + "/" + field, H5T_NATIVE_DOUBLE, {T + 1},
                   column.data());
      for (hsize_t t = 0; t <= T; ++t) e.infos[t * I + f] = column[t];
    }
    total += length;
    set.episodes.push_back(std::move(e));
  }
  if (read_integer(w, data.get(), "total", "data.total") != total)
    w.fail("data.total differs from the episodes' num_samples (" + std::to_string(total) + ")");
  return set;
}

void check_demos_fit(const DemoSet& set, const std::string& path, const std::string& env_id,
                     const envs::Space& observation_space, const envs::Space& action_space) {
  if (set.env_id != env_id)
    throw std::invalid_argument("demos: " + path + " holds demonstrations of " + set.env_id +
                                ", this run's env is " + env_id);
  for (const auto& [what, theirs, ours] :
       {std::tuple{"observation", &set.observation_space, &observation_space},
        std::tuple{"action", &set.action_space, &action_space}})
    if (theirs->describe() != ours->describe())
      throw std::invalid_argument("demos: " + path + "'s " + what + " space " + theirs->describe() +
                                  " differs from " + env_id + "'s " + ours->describe() +
                                  " (other env arguments?)");
}

}  // namespace surgym::agents::demos
