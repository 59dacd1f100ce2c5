// Whole-file reading and atomic writing, plus the zlib wrapper (STYLE.md habit 9).
//
// Outputs are written to a temporary file beside the target and renamed over it only when
// complete, so a failure never leaves a partial file behind.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace pm {

using Bytes = std::vector<std::uint8_t>;

// Reads the whole file; throws FileError if it cannot be opened or read.
Bytes read_file(const std::string& path);

// True if the file starts with the gzip magic bytes.
bool is_gzip(const Bytes& data);

// Inflates a gzip stream (one or more members). Throws FileError naming `path` on corrupt or
// truncated data, or when the inflated size would exceed `max_bytes` (it stops there).
Bytes gunzip(const Bytes& data, const std::string& path, std::uint64_t max_bytes = 1ULL << 34);

// The first `limit` bytes of a file's content, inflated when it is gzip (detected by its magic
// bytes, one or more members), read and inflated in chunks: the memory used is the bytes returned
// plus a constant, however large the file or its inflated stream is (a gzip bomb stops at
// `limit`). `more` says whether the content goes on past `limit` (one byte further is inflated to
// know). Throws FileError naming `path` when it cannot be read, or on gzip data that is corrupt or
// truncated before `limit`.
struct Content {
  Bytes bytes;
  bool gzipped = false;
  bool more = false;
};
Content read_content(const std::string& path, std::uint64_t limit);
// The same over bytes already in memory (`path` only names them in errors).
Content read_content(const Bytes& data, const std::string& path, std::uint64_t limit);

// Compresses as a single gzip member; `level` 1..9 (6 = zlib's default).
Bytes gzip(const Bytes& data, int level = 6);

// CRC-32 (zlib's polynomial) of a byte range.
std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc = 0);

enum class Overwrite { allow, refuse };

// Writes `data` to `path` atomically (temporary file + rename). Throws FileError if the
// directory is not writable, or if the file exists and `overwrite` is refuse.
void write_file_atomic(const std::string& path, const Bytes& data, Overwrite overwrite = Overwrite::allow);
void write_file_atomic(const std::string& path, const std::string& text, Overwrite overwrite = Overwrite::allow);

}  // namespace pm
