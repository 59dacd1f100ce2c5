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

Bytes gunzip(const Bytes& data, const std::string& path, std::uint64_t max_bytes) {
  if (data.size() >= (1ULL << 32)) throw FileError(path, "compressed file larger than 4 GiB");
  z_stream zs{};
  // 16 + MAX_WBITS: gzip wrapper only.
  if (inflateInit2(&zs, 16 + MAX_WBITS) != Z_OK) throw FileError(path, "zlib initialisation failed");
  zs.next_in = const_cast<Bytef*>(data.data());
  zs.avail_in = static_cast<uInt>(data.size());
  // Inflate through a small buffer appended to the output, whose capacity is reserved from the
  // gzip trailer (ISIZE, the last member's size mod 2^32): the output is written once, never
  // zero-filled first (a CT label map inflates to ~40 MB).
  std::uint64_t guess = 1 << 16;
  if (data.size() >= 18) {
    std::uint32_t isize;
    std::memcpy(&isize, data.data() + data.size() - 4, 4);
    // Deflate never exceeds a ratio of 1032:1, so a corrupt trailer cannot ask for more.
    guess = std::max<std::uint64_t>(guess, std::min<std::uint64_t>(isize + 1ULL, 1032ULL * data.size()));
  }
  Bytes out;
  out.reserve(static_cast<std::size_t>(std::min(guess, max_bytes + 1)));
  advise_huge_pages(out.data(), out.capacity());
  std::vector<std::uint8_t> chunk(1 << 18);
  std::uint64_t produced = 0;
  for (;;) {
    zs.next_out = chunk.data();
    zs.avail_out = static_cast<uInt>(chunk.size());
    const int ret = inflate(&zs, Z_NO_FLUSH);
    const std::size_t got = chunk.size() - zs.avail_out;
    produced += got;
    std::string problem;
    if (produced > max_bytes)
      (problem = "inflated size exceeds the limit of ").append(std::to_string(max_bytes)).append(" bytes");
    else {
      out.insert(out.end(), chunk.begin(), chunk.begin() + static_cast<std::ptrdiff_t>(got));
      if (ret == Z_STREAM_END) {
        // Concatenated members are valid gzip; trailing zero padding is ignored.
        while (zs.avail_in > 0 && *zs.next_in == 0) ++zs.next_in, --zs.avail_in;
        if (zs.avail_in == 0) break;
        if (inflateReset(&zs) != Z_OK) problem = "corrupt gzip data";
      } else if (ret == Z_BUF_ERROR || (ret == Z_OK && zs.avail_in == 0 && got < chunk.size()))
        problem = "truncated gzip data";
      else if (ret != Z_OK)
        problem = "corrupt gzip data";
    }
    if (!problem.empty()) {
      inflateEnd(&zs);
      throw FileError(path, problem);
    }
  }
  inflateEnd(&zs);
  return out;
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
