#pragma once
/// The project's binary records (demonstrations, DAgger data in checkpoints, federated model
/// updates) as plain bytes: trivially copyable values in the machine's byte order (every
/// platform built here is little-endian), vectors as a uint64 count followed by the elements.
/// One writer and one reader, so a format is defined by the sequence of its Put/Get calls.
///
/// Messages: every read failure throws ConfigError "<where>: byte <offset>: <what>".

#include "base/config_reader.h"

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace vp::io {

class ByteWriter {
 public:
  template <typename T>
  void Put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  /// n elements, no count.
  template <typename T>
  void PutArray(const T* data, std::size_t n) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (n > 0) bytes_.append(reinterpret_cast<const char*>(data), n * sizeof(T));
  }
  /// A uint64 count, then the elements.
  template <typename T>
  void PutVector(const std::vector<T>& v) {
    Put<std::uint64_t>(v.size());
    PutArray(v.data(), v.size());
  }
  /// A uint64 count, then the bytes (the layout of PutVector of chars).
  void PutString(std::string_view text) {
    Put<std::uint64_t>(text.size());
    bytes_.append(text);
  }
  void PutRaw(std::string_view raw) { bytes_.append(raw); }

  const std::string& bytes() const { return bytes_; }
  std::string Take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

class ByteReader {
 public:
  /// `bytes` must outlive the reader; `where` names their source in messages.
  ByteReader(std::string_view bytes, std::string where) : bytes_(bytes), where_(std::move(where)) {}

  template <typename T>
  T Get(const char* what) {
    static_assert(std::is_trivially_copyable_v<T>);
    Need(sizeof(T), what);
    T v;
    std::memcpy(&v, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  /// n elements into `out`.
  template <typename T>
  void GetArray(T* out, std::size_t n, const char* what) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (n > (bytes_.size() - at_) / sizeof(T)) Fail(std::string("truncated while reading ") + what);
    if (n > 0) std::memcpy(out, bytes_.data() + at_, n * sizeof(T));
    at_ += n * sizeof(T);
  }
  /// A uint64 count, then that many elements (a count beyond the bytes left fails before any
  /// allocation).
  template <typename T>
  std::vector<T> GetVector(const char* what) {
    const auto n = Get<std::uint64_t>(what);
    if (n > (bytes_.size() - at_) / sizeof(T)) Fail(std::string("truncated while reading ") + what);
    std::vector<T> v(static_cast<std::size_t>(n));
    GetArray(v.data(), v.size(), what);
    return v;
  }
  /// PutString's bytes.
  std::string GetString(const char* what) {
    const auto n = Get<std::uint64_t>(what);
    if (n > bytes_.size() - at_) Fail(std::string("truncated while reading ") + what);
    return std::string(GetRaw(static_cast<std::size_t>(n), what));
  }
  /// The next n bytes as they are.
  std::string_view GetRaw(std::size_t n, const char* what) {
    Need(n, what);
    const std::string_view raw = bytes_.substr(at_, n);
    at_ += n;
    return raw;
  }

  bool AtEnd() const { return at_ == bytes_.size(); }
  std::size_t offset() const { return at_; }
  /// Throws ConfigError "<where>: byte <offset>: <what>" (at the current offset, or at `offset`).
  [[noreturn]] void Fail(const std::string& what) const { FailAt(at_, what); }
  [[noreturn]] void FailAt(std::size_t offset, const std::string& what) const {
    throw ConfigError(where_ + ": byte " + std::to_string(offset) + ": " + what);
  }

 private:
  void Need(std::size_t n, const char* what) const {
    if (bytes_.size() - at_ < n) Fail(std::string("truncated while reading ") + what);
  }
  std::string_view bytes_;
  std::string where_;
  std::size_t at_ = 0;
};

/// The whole file's bytes; throws ConfigError "<path>: cannot open <what>".
std::string ReadFileBytes(const std::string& path, const std::string& what);

}  // namespace vp::io
