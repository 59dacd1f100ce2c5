#include <doctest/doctest.h>

#include <unistd.h>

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
