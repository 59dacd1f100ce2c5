// A stable 64-bit content hash (FNV-1a) for cache keys and file fingerprints: the same bytes
// give the same value on every platform and run (unlike std::hash). Not cryptographic.
//
//   Hash64 h;  h.add_bytes(mask.data);  h.add(label);  h.add("fit v3");  key = h.hex();
// Numbers are added as their little-endian bytes (doubles by their bit pattern), strings with
// their length first, so ("ab", "c") and ("a", "bc") differ.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

namespace pm {

class Hash64 {
public:
  void add_raw(const void* data, std::size_t size) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) {
      h_ ^= p[i];
      h_ *= 0x100000001b3ULL;
    }
  }
  void add(std::uint64_t v) {
    unsigned char b[8];
    for (int i = 0; i < 8; ++i) b[i] = static_cast<unsigned char>(v >> (8 * i));
    add_raw(b, 8);
  }
  void add(std::int64_t v) { add(static_cast<std::uint64_t>(v)); }
  void add(int v) { add(static_cast<std::uint64_t>(static_cast<std::int64_t>(v))); }
  void add(double v) { add(std::bit_cast<std::uint64_t>(v)); }
  void add(std::string_view s) {
    add(static_cast<std::uint64_t>(s.size()));
    add_raw(s.data(), s.size());
  }
  void add(const char* s) { add(std::string_view(s)); }
  template <class T>
  void add_bytes(const std::vector<T>& v) {  // trivially copyable elements, host byte order
    add(static_cast<std::uint64_t>(v.size()));
    add_raw(v.data(), v.size() * sizeof(T));
  }

  std::uint64_t value() const { return h_; }
  std::string hex() const {
    static const char digits[] = "0123456789abcdef";
    std::string s(16, '0');
    for (int i = 0; i < 16; ++i) s[static_cast<std::size_t>(15 - i)] = digits[(h_ >> (4 * i)) & 0xF];
    return s;
  }

private:
  std::uint64_t h_ = 0xcbf29ce484222325ULL;
};

}  // namespace pm
