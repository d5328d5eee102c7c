#pragma once
// Zip CRC repair for the policy fuzzer and its corpus generator: lets an edited or mutated
// record pass the container's CRC-32 check so that the bytes reach the checks behind it.

#include "base/crc32.h"

#include <cstdint>
#include <string>

namespace vp::fuzz {
namespace detail {

inline std::uint64_t Le(const std::string& b, std::uint64_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= std::uint64_t(static_cast<unsigned char>(b[at + i])) << (8 * i);
  return v;
}

inline void PutLe32(std::string* b, std::uint64_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) (*b)[at + i] = static_cast<char>((v >> (8 * i)) & 0xFF);
}

}  // namespace detail

// Recomputes the CRC-32 of every stored (uncompressed) record in the central directory and its
// local header; deflated records and anything malformed are left alone. True if a CRC changed.
inline bool RepairStoredCrcs(std::string* b) {
  const std::uint64_t n = b->size();
  if (n < 22) return false;
  std::uint64_t eocd = n - 22;
  while (detail::Le(*b, eocd, 4) != 0x06054b50u) {
    if (eocd == 0 || n - eocd > 22 + 65535) return false;
    --eocd;
  }
  const std::uint64_t entries = detail::Le(*b, eocd + 10, 2);
  const std::uint64_t cd = detail::Le(*b, eocd + 16, 4);
  bool changed = false;
  std::uint64_t at = cd;
  for (std::uint64_t k = 0; k < entries; ++k) {
    if (at > eocd || eocd - at < 46 || detail::Le(*b, at, 4) != 0x02014b50u) break;
    const std::uint64_t method = detail::Le(*b, at + 10, 2);
    const std::uint64_t csize = detail::Le(*b, at + 20, 4);
    const std::uint64_t usize = detail::Le(*b, at + 24, 4);
    const std::uint64_t local = detail::Le(*b, at + 42, 4);
    const std::uint64_t record_len =
        46 + detail::Le(*b, at + 28, 2) + detail::Le(*b, at + 30, 2) + detail::Le(*b, at + 32, 2);
    if (method == 0 && csize == usize && local <= n - 30 && detail::Le(*b, local, 4) == 0x04034b50u) {
      const std::uint64_t data =
          local + 30 + detail::Le(*b, local + 26, 2) + detail::Le(*b, local + 28, 2);
      if (data <= n && usize <= n - data) {
        const std::uint32_t crc =
            io::Crc32(reinterpret_cast<const unsigned char*>(b->data()) + data, usize);
        if (crc != detail::Le(*b, at + 16, 4)) {
          detail::PutLe32(b, at + 16, crc);
          detail::PutLe32(b, local + 14, crc);
          changed = true;
        }
      }
    }
    at += record_len;
  }
  return changed;
}

}  // namespace vp::fuzz
