#include "autodiff/param_file.h"

#include <cstring>
#include <map>
#include <set>

#include "common/error.h"

namespace pm::ad {

namespace {

constexpr char magic[8] = {'P', 'M', 'P', 'A', 'R', 'A', 'M', 'S'};
constexpr std::uint32_t version = 1;

void put_bytes(Bytes& out, const void* data, std::size_t n) {
  const std::size_t at = out.size();
  out.resize(at + n);
  if (n) std::memcpy(out.data() + at, data, n);
}

template <class U>
void put(Bytes& out, U v) {
  put_bytes(out, &v, sizeof(U));  // the format is little-endian, as is every supported host
}

class Reader {
public:
  Reader(const Bytes& data, std::size_t end, const std::string& path) : data_(data), end_(end), path_(path) {}
  template <class U>
  U get(const char* what) {
    need(sizeof(U), what);
    U v;
    std::memcpy(&v, data_.data() + pos_, sizeof(U));
    pos_ += sizeof(U);
    return v;
  }
  std::string string(std::size_t n, const char* what) {
    need(n, what);
    std::string s(reinterpret_cast<const char*>(data_.data() + pos_), n);
    pos_ += n;
    return s;
  }
  const std::uint8_t* bytes(std::size_t n, const char* what) {
    need(n, what);
    const std::uint8_t* p = data_.data() + pos_;
    pos_ += n;
    return p;
  }
  std::size_t remaining() const { return end_ - pos_; }

private:
  void need(std::size_t n, const char* what) {
    if (n > end_ - pos_) throw FileError(path_, std::string("truncated parameter file (while reading ") + what + ")");
  }
  const Bytes& data_;
  std::size_t end_, pos_ = 0;
  const std::string& path_;
};

}  // namespace

template <class T>
void save_parameters(const std::string& path, const std::vector<const Parameter<T>*>& params,
                     const std::string& metadata, Overwrite overwrite) {
  std::set<std::string> names;
  for (const auto* p : params) {
    if (p->name.empty()) throw InputError(path + ": a parameter has an empty name");
    if (!names.insert(p->name).second) throw InputError(path + ": duplicate parameter name '" + p->name + "'");
  }
  Bytes out;
  put_bytes(out, magic, sizeof magic);
  put<std::uint32_t>(out, version);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(metadata.size()));
  put_bytes(out, metadata.data(), metadata.size());
  put<std::uint32_t>(out, static_cast<std::uint32_t>(params.size()));
  for (const auto* p : params) {
    put<std::uint32_t>(out, static_cast<std::uint32_t>(p->name.size()));
    put_bytes(out, p->name.data(), p->name.size());
    put<std::uint8_t>(out, sizeof(T) == 4 ? 1 : 2);
    put<std::uint64_t>(out, static_cast<std::uint64_t>(p->value.rows()));
    put<std::uint64_t>(out, static_cast<std::uint64_t>(p->value.cols()));
    put_bytes(out, p->value.data(), sizeof(T) * static_cast<std::size_t>(p->value.size()));
  }
  put<std::uint32_t>(out, crc32(out.data(), out.size()));
  write_file_atomic(path, out, overwrite);
}

ParameterFile read_parameter_file(const std::string& path) { return decode_parameter_file(read_file(path), path); }

ParameterFile decode_parameter_file(const Bytes& data, const std::string& path) {
  if (data.size() < 8 + 4 + 4 + 4 + 4 || std::memcmp(data.data(), magic, 8) != 0) {
    if (data.size() >= 8 && std::memcmp(data.data(), magic, 8) == 0)
      throw FileError(path, "truncated parameter file");
    throw FileError(path, "not a pelvimesh parameter file (bad magic)");
  }
  const std::size_t body = data.size() - 4;
  std::uint32_t stored_crc;
  std::memcpy(&stored_crc, data.data() + body, 4);
  Reader in(data, body, path);
  in.bytes(8, "magic");
  const auto file_version = in.get<std::uint32_t>("version");
  if (file_version != version)
    throw FileError(path, "unsupported parameter file version " + std::to_string(file_version) + " (expected " +
                              std::to_string(version) + ")");
  if (crc32(data.data(), body) != stored_crc)
    throw FileError(path, "checksum mismatch: the file is corrupted or truncated");
  ParameterFile file;
  const auto meta_len = in.get<std::uint32_t>("metadata length");
  file.metadata = in.string(meta_len, "metadata");
  const auto count = in.get<std::uint32_t>("tensor count");
  for (std::uint32_t k = 0; k < count; ++k) {
    NamedTensor t;
    t.name = in.string(in.get<std::uint32_t>("name length"), "name");
    const auto dtype = in.get<std::uint8_t>("dtype");
    if (dtype != 1 && dtype != 2) throw FileError(path, "tensor '" + t.name + "': unknown dtype " + std::to_string(dtype));
    t.stored_as_double = dtype == 2;
    const auto rows = in.get<std::uint64_t>("rows");
    const auto cols = in.get<std::uint64_t>("cols");
    const std::size_t elem = dtype == 1 ? 4 : 8;
    if (rows > (1ULL << 40) || cols > (1ULL << 40) || (rows && cols > in.remaining() / elem / rows))
      throw FileError(path, "tensor '" + t.name + "': shape " + std::to_string(rows) + "x" + std::to_string(cols) +
                                " larger than the file");
    const std::uint8_t* raw = in.bytes(rows * cols * elem, "tensor data");
    t.value.resize(static_cast<Index>(rows), static_cast<Index>(cols));
    for (std::size_t i = 0; i < rows * cols; ++i) {
      if (dtype == 1) {
        float f;
        std::memcpy(&f, raw + 4 * i, 4);
        t.value.data()[i] = f;
      } else {
        std::memcpy(t.value.data() + i, raw + 8 * i, 8);
      }
    }
    file.tensors.push_back(std::move(t));
  }
  if (in.remaining() != 0) throw FileError(path, "unexpected bytes after the last tensor");
  return file;
}

template <class T>
std::string load_parameters(const std::string& path, const std::vector<Parameter<T>*>& params) {
  ParameterFile file = read_parameter_file(path);
  std::map<std::string, const NamedTensor*> by_name;
  for (const auto& t : file.tensors)
    if (!by_name.emplace(t.name, &t).second) throw FileError(path, "duplicate tensor '" + t.name + "'");
  for (const auto* p : params) {
    auto it = by_name.find(p->name);
    if (it == by_name.end()) throw FileError(path, "missing parameter '" + p->name + "'");
    const auto& v = it->second->value;
    if (v.rows() != p->value.rows() || v.cols() != p->value.cols())
      throw FileError(path, "parameter '" + p->name + "' has shape " + shape_string(v.rows(), v.cols()) +
                                ", expected " + shape_string(p->value.rows(), p->value.cols()));
  }
  if (by_name.size() != params.size()) {
    std::set<std::string> wanted;
    for (const auto* p : params) wanted.insert(p->name);
    for (const auto& [name, t] : by_name)
      if (!wanted.count(name)) throw FileError(path, "unexpected parameter '" + name + "' (another architecture?)");
  }
  for (auto* p : params) p->value = by_name.at(p->name)->value.template cast<T>();
  return file.metadata;
}

template void save_parameters<float>(const std::string&, const std::vector<const Parameter<float>*>&,
                                     const std::string&, Overwrite);
template void save_parameters<double>(const std::string&, const std::vector<const Parameter<double>*>&,
                                      const std::string&, Overwrite);
template std::string load_parameters<float>(const std::string&, const std::vector<Parameter<float>*>&);
template std::string load_parameters<double>(const std::string&, const std::vector<Parameter<double>*>&);

}  // namespace pm::ad
