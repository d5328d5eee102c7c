#pragma once
/// CRC-32 (the zip / PNG polynomial), to detect corrupt files on load.

#include <cstddef>
#include <cstdint>
#include <string>

namespace vp::io {

/// CRC-32 of `n` bytes (IEEE 802.3 polynomial, as zip stores it).
std::uint32_t Crc32(const unsigned char* data, std::size_t n);
inline std::uint32_t Crc32(const std::string& bytes) {
  return Crc32(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
}

}  // namespace vp::io
