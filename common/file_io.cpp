#include "common/file_io.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include <unistd.h>
#include <zlib.h>

#include "common/error.h"
#include "common/memory.h"

namespace pm {

Bytes read_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw FileError(path, "is a directory, expected a file");
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw FileError(path, std::string("cannot open: ") + std::strerror(errno));
  Bytes out;
  std::uint8_t buffer[1 << 16];
  std::size_t got;
  while ((got = std::fread(buffer, 1, sizeof buffer, f)) > 0) out.insert(out.end(), buffer, buffer + got);
  const bool failed = std::ferror(f);
  std::fclose(f);
  if (failed) throw FileError(path, "read error");
  return out;
}

bool is_gzip(const Bytes& data) { return data.size() >= 2 && data[0] == 0x1f && data[1] == 0x8b; }

namespace {

// Where content bytes come from: a file read in chunks, or a buffer in memory.
class Source {
public:
  Source(const std::string& path) : path_(path), file_(std::fopen(path.c_str(), "rb")) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) {
      if (file_) std::fclose(file_);
      throw FileError(path, "is a directory, expected a file");
    }
    if (!file_) throw FileError(path, std::string("cannot open: ") + std::strerror(errno));
    if (std::fseek(file_, 0, SEEK_END) == 0) {
      const long end = std::ftell(file_);
      if (end > 0) size_ = static_cast<std::uint64_t>(end);
      // The gzip trailer's ISIZE: the last member's inflated size mod 2^32, a capacity hint.
      std::uint8_t t[4];
      if (size_ >= 18 && std::fseek(file_, -4, SEEK_END) == 0 && std::fread(t, 1, 4, file_) == 4)
        isize_ = t[0] | t[1] << 8 | t[2] << 16 | std::uint32_t{t[3]} << 24;
    }
    std::rewind(file_);
  }
  Source(const Bytes& data, const std::string& path)
      : path_(path), data_(data.data()), size_(data.size()), left_(data.size()) {
    if (size_ >= 18) std::memcpy(&isize_, data.data() + size_ - 4, 4);
  }
  ~Source() {
    if (file_) std::fclose(file_);
  }
  Source(const Source&) = delete;
  Source& operator=(const Source&) = delete;

  // Up to `n` bytes into `out`; 0 at the end.
  std::size_t read(std::uint8_t* out, std::size_t n) {
    if (!file_) {
      const std::size_t got = std::min<std::size_t>(n, left_);
      if (got == 0) return 0;  // (data_ is null for empty input: no memcpy from it)
      std::memcpy(out, data_, got);
      data_ += got, left_ -= got;
      return got;
    }
    const std::size_t got = std::fread(out, 1, n, file_);
    if (got < n && std::ferror(file_)) throw FileError(path_, "read error");
    return got;
  }
  std::uint64_t size() const { return size_; }  // total bytes (0 if unknown)
  std::uint32_t isize() const { return isize_; }

private:
  std::string path_;
  std::FILE* file_ = nullptr;
  const std::uint8_t* data_ = nullptr;
  std::uint64_t size_ = 0, left_ = 0;
  std::uint32_t isize_ = 0;
};

struct InflateGuard {
  z_stream* zs;
  ~InflateGuard() { inflateEnd(zs); }
};

Content read_limited(Source& src, const std::string& path, std::uint64_t limit) {
  Content c;
  std::vector<std::uint8_t> in(1 << 16);
  std::size_t have = src.read(in.data(), in.size());
  c.gzipped = have >= 2 && in[0] == 0x1f && in[1] == 0x8b;
  if (!c.gzipped) {
    c.bytes.reserve(static_cast<std::size_t>(std::min(limit, src.size() > 0 ? src.size() : std::uint64_t{have})));
    advise_huge_pages(c.bytes.data(), c.bytes.capacity());
    for (;;) {
      const std::uint64_t room = limit - c.bytes.size();
      const std::size_t keep = static_cast<std::size_t>(std::min<std::uint64_t>(have, room));
      c.bytes.insert(c.bytes.end(), in.begin(), in.begin() + static_cast<std::ptrdiff_t>(keep));
      if (keep < have) {
        c.more = true;
        return c;
      }
      if (have == 0) return c;
      have = src.read(in.data(), in.size());
    }
  }
  z_stream zs{};
  // 16 + MAX_WBITS: gzip wrapper only.
  if (inflateInit2(&zs, 16 + MAX_WBITS) != Z_OK) throw FileError(path, "zlib initialisation failed");
  InflateGuard guard{&zs};
  zs.next_in = in.data();
  zs.avail_in = static_cast<uInt>(have);
  bool eof = have == 0;
  auto refill = [&] {
    if (zs.avail_in > 0 || eof) return;
    const std::size_t got = src.read(in.data(), in.size());
    eof = got == 0;
    zs.next_in = in.data();
    zs.avail_in = static_cast<uInt>(got);
  };
  // The output is reserved once from the trailer's size, capped by the limit and by deflate's
  // largest ratio (1032:1), and written once, never zero-filled first (a CT label map inflates to
  // ~40 MB); a wrong hint only costs regrowth.
  std::uint64_t guess = std::max<std::uint64_t>(1 << 16, std::min<std::uint64_t>(src.isize() + 1ULL, 1032ULL * src.size()));
  c.bytes.reserve(static_cast<std::size_t>(std::min(guess, limit)));
  advise_huge_pages(c.bytes.data(), c.bytes.capacity());
  std::vector<std::uint8_t> chunk(1 << 18);
  std::uint64_t produced = 0;
  for (;;) {
    refill();
    // Up to one byte past the limit, to learn whether the content goes on.
    const std::uint64_t want = limit + 1 - produced;
    zs.next_out = chunk.data();
    zs.avail_out = static_cast<uInt>(std::min<std::uint64_t>(chunk.size(), want));
    const uInt offered = zs.avail_out;
    const int ret = inflate(&zs, Z_NO_FLUSH);
    const std::size_t got = offered - zs.avail_out;
    const std::size_t keep = static_cast<std::size_t>(std::min<std::uint64_t>(got, limit - produced));
    c.bytes.insert(c.bytes.end(), chunk.begin(), chunk.begin() + static_cast<std::ptrdiff_t>(keep));
    produced += got;
    if (produced > limit) {
      c.more = true;
      return c;
    }
    if (ret == Z_STREAM_END) {
      // Concatenated members are valid gzip; trailing zero padding is ignored.
      for (;;) {
        refill();
        if (zs.avail_in == 0 || *zs.next_in != 0) break;
        ++zs.next_in, --zs.avail_in;
      }
      if (zs.avail_in == 0) return c;
      if (inflateReset(&zs) != Z_OK) throw FileError(path, "corrupt gzip data");
    } else if (ret == Z_BUF_ERROR || (ret == Z_OK && got == 0)) {
      if (zs.avail_in == 0 && eof) throw FileError(path, "truncated gzip data");
    } else if (ret != Z_OK) {
      throw FileError(path, "corrupt gzip data");
    }
  }
}

}  // namespace

Content read_content(const std::string& path, std::uint64_t limit) {
  Source src(path);
  return read_limited(src, path, limit);
}

Content read_content(const Bytes& data, const std::string& path, std::uint64_t limit) {
  Source src(data, path);
  return read_limited(src, path, limit);
}

Bytes gunzip(const Bytes& data, const std::string& path, std::uint64_t max_bytes) {
  if (!is_gzip(data)) throw FileError(path, "not gzip data");
  Content c = read_content(data, path, max_bytes);
  if (c.more) throw FileError(path, "inflated size exceeds the limit of " + std::to_string(max_bytes) + " bytes");
  return std::move(c.bytes);
}

Bytes gzip(const Bytes& data, int level) {
  z_stream zs{};
  if (deflateInit2(&zs, level, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    throw InternalError("zlib deflateInit2 failed");
  Bytes out(deflateBound(&zs, static_cast<uLong>(data.size())) + 64);
  zs.next_in = const_cast<Bytef*>(data.data());
  zs.avail_in = static_cast<uInt>(data.size());
  zs.next_out = out.data();
  zs.avail_out = static_cast<uInt>(out.size());
  const int ret = deflate(&zs, Z_FINISH);
  deflateEnd(&zs);
  if (ret != Z_STREAM_END) throw InternalError("zlib deflate failed");
  out.resize(zs.total_out);
  return out;
}

std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc) {
  uLong c = crc;
  while (size > 0) {
    const uInt chunk = static_cast<uInt>(std::min<std::size_t>(size, 1u << 30));
    c = ::crc32(c, data, chunk);
    data += chunk;
    size -= chunk;
  }
  return static_cast<std::uint32_t>(c);
}

namespace {

void write_atomic_impl(const std::string& path, const void* data, std::size_t size, Overwrite overwrite) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (overwrite == Overwrite::refuse && fs::exists(path, ec))
    throw FileError(path, "already exists (refusing to overwrite)");
  if (fs::is_directory(path, ec)) throw FileError(path, "is a directory");
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (!fs::is_directory(dir, ec)) throw FileError(path, std::string("directory ").append(dir.string()).append(" does not exist"));
  std::random_device rd;
  // A hidden name unique to this process and call (the name never reaches the output's bytes).
  std::string name(1, '.');
  name.append(target.filename().string()).append(".tmp").append(std::to_string(::getpid()));
  name.append("-").append(std::to_string(rd()));
  const std::string tmp = (dir / name).string();
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw FileError(path, std::string("cannot write: ") + std::strerror(errno));
  const bool ok = (size == 0 || std::fwrite(data, 1, size, f) == size) && std::fflush(f) == 0;
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) {
    fs::remove(tmp, ec);
    throw FileError(path, "write failed (disk full?)");
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw FileError(path, std::string("cannot rename temporary file into place: ").append(ec.message()));
  }
}

}  // namespace

void write_file_atomic(const std::string& path, const Bytes& data, Overwrite overwrite) {
  write_atomic_impl(path, data.data(), data.size(), overwrite);
}

void write_file_atomic(const std::string& path, const std::string& text, Overwrite overwrite) {
  write_atomic_impl(path, text.data(), text.size(), overwrite);
}

}  // namespace pm
