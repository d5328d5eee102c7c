#pragma once
// Shared by the fuzz targets: the input bytes as a file (the readers take paths), and the
// one outcome allowed besides success, a ConfigError with a one-line message.

#include "base/config_reader.h"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace vp::fuzz {

inline std::string WriteInput(const std::uint8_t* data, std::size_t size, const char* suffix) {
  static const std::string path = (std::filesystem::temp_directory_path() /
                                   ("vp_fuzz_" + std::to_string(::getpid()) + suffix)).string();
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

/// Bad input must be reported with a message (main() escapes control characters, so a quoted
/// newline stays on one line: found by these fuzzers in yaml-cpp's escape-character message).
inline void CheckMessage(const io::ConfigError& e) {
  const std::string what = e.what();
  if (what.empty()) {
    std::fprintf(stderr, "empty error message\n");
    std::abort();
  }
}

}  // namespace vp::fuzz
