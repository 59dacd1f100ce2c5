#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include "common/error.h"
#include "common/file_io.h"

using namespace pm;

TEST_CASE("gzip round trip, truncation and corruption are reported with the file name") {
  Bytes data(100000);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<std::uint8_t>((i * 7919) % 251);
  const Bytes z = gzip(data);
  CHECK(is_gzip(z));
  CHECK(gunzip(z, "x.gz") == data);

  Bytes truncated(z.begin(), z.begin() + z.size() / 2);
  CHECK_THROWS_WITH_AS(gunzip(truncated, "half.gz"), "half.gz: truncated gzip data", FileError);

  Bytes corrupt = z;
  corrupt[z.size() / 2] ^= 0xff;
  corrupt[z.size() / 2 + 1] ^= 0x55;
  CHECK_THROWS_AS(gunzip(corrupt, "bad.gz"), FileError);

  CHECK_THROWS_AS(gunzip(z, "big.gz", 1000), FileError);

  // Two concatenated members inflate to both payloads.
  Bytes twice = z;
  twice.insert(twice.end(), z.begin(), z.end());
  CHECK(gunzip(twice, "two.gz").size() == 2 * data.size());
}

TEST_CASE("atomic writes leave no temporary files and can refuse to overwrite") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("pelvimesh_test_file_io_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "out.txt").string();
  write_file_atomic(path, std::string("hello"));
  CHECK(read_file(path).size() == 5);
  CHECK_THROWS_AS(write_file_atomic(path, std::string("again"), Overwrite::refuse), FileError);
  CHECK(read_file(path).size() == 5);
  CHECK_THROWS_AS(write_file_atomic((dir / "missing" / "x.txt").string(), std::string("x")), FileError);
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++files;
  CHECK(files == 1);
  CHECK_THROWS_AS(read_file((dir / "nope").string()), FileError);
  fs::remove_all(dir);
}

TEST_CASE("crc32 matches the standard check value") {
  const std::string s = "123456789";
  CHECK(crc32(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()) == 0xCBF43926u);
}

TEST_CASE("read_content stops at the limit, inflating no further than one byte past it") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("pelvimesh_test_content_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  Bytes data(300000);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<std::uint8_t>((i * 7919) % 251);
  const Bytes z = gzip(data);
  const std::string raw_path = (dir / "raw.bin").string(), gz_path = (dir / "data.gz").string();
  write_file_atomic(raw_path, data);
  write_file_atomic(gz_path, z);
  for (const std::uint64_t limit : {std::uint64_t{0}, std::uint64_t{1}, std::uint64_t{1000}, std::uint64_t{299999},
                                    std::uint64_t{300000}, std::uint64_t{1} << 40}) {
    CAPTURE(limit);
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(limit, data.size()));
    const Bytes expected(data.begin(), data.begin() + static_cast<std::ptrdiff_t>(n));
    for (const Content& c : {read_content(raw_path, limit), read_content(data, "raw", limit), read_content(gz_path, limit),
                             read_content(z, "z", limit)}) {
      CHECK(c.bytes == expected);
      CHECK(c.more == (limit < data.size()));
    }
    CHECK(read_content(gz_path, limit).gzipped);
    CHECK_FALSE(read_content(raw_path, limit).gzipped);
  }
  // Two members: the limit falls inside the second one.
  Bytes twice = z;
  twice.insert(twice.end(), z.begin(), z.end());
  const Content c = read_content(twice, "two.gz", 400000);
  CHECK(c.bytes.size() == 400000);
  CHECK(c.more);
  CHECK(std::equal(c.bytes.begin() + 300000, c.bytes.end(), data.begin()));
  CHECK(read_content(twice, "two.gz", 600000).more == false);
  // Truncated data is an error before the limit, and past it goes unseen (not read).
  const Bytes truncated(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2));
  CHECK_THROWS_WITH_AS(read_content(truncated, "half.gz", 1 << 20), "half.gz: truncated gzip data", FileError);
  CHECK(read_content(truncated, "half.gz", 100).more);
  // A damaged checksum is noticed when the limit is the whole content (the byte past it is probed).
  Bytes bad_crc = z;
  bad_crc[z.size() - 6] ^= 0xff;
  CHECK_THROWS_AS(read_content(bad_crc, "crc.gz", data.size()), FileError);
  CHECK_THROWS_AS(read_content((dir / "missing").string(), 10), FileError);
  CHECK_THROWS_AS(read_content(dir.string(), 10), FileError);
  fs::remove_all(dir);
}

TEST_CASE("a gzip bomb costs the limit, not its inflated size") {
  // 64 MiB of zeros compress to ~64 KiB; asking for 1 MiB reads only what it needs.
  Bytes zeros(std::size_t{64} << 20, 0);
  const Bytes bomb = gzip(zeros, 9);
  zeros = Bytes();
  CHECK(bomb.size() < 200000);
  const Content c = read_content(bomb, "bomb.gz", 1 << 20);
  CHECK(c.bytes.size() == (1u << 20));
  CHECK(c.bytes.capacity() <= (1u << 20));  // reserved from the limit, not from the trailer
  CHECK(c.more);
  CHECK_THROWS_WITH_AS(gunzip(bomb, "bomb.gz", 1 << 20), "bomb.gz: inflated size exceeds the limit of 1048576 bytes",
                       FileError);
}
