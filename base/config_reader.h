#pragma once
/// Reading plain config structs from YAML with every value checked.
///
/// A `MapReader` wraps one YAML mapping. Each `read*` call names a field, checks its value and
/// stores it; fields that are absent keep the struct's in-class default unless marked required.
/// `finish()` rejects keys that no call asked for, so a typo never goes unnoticed. Every error
/// is a `ConfigError` whose one-line message names the file, the field path and the value.

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <functional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace vp::io {

/// Bad user input in a configuration file or on the command line.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Loads a YAML file; throws ConfigError naming the file if it is unreadable or malformed.
YAML::Node LoadYamlFile(const std::string& path);

/// What a numeric field must satisfy (all numbers must also be finite).
enum class Bound { kAny, kPositive, kNonNegative };

class MapReader {
 public:
  /// `node` must be a mapping; `file` and `path` ("" at top level) only label error messages.
  MapReader(const YAML::Node& node, std::string file, std::string path = "");

  /// Optional fields: absent keeps `*out` as it is.
  void Read(const std::string& key, double* out, Bound bound = Bound::kAny);
  /// A number `admissible` accepts (non-finite numbers reach it too); otherwise fails
  /// "value '<yaml text>' <rule>".
  void Read(const std::string& key, double* out, const std::function<bool(double)>& admissible,
            const std::string& rule);
  /// An integer `admissible` accepts; otherwise fails as above.
  void Read(const std::string& key, long long* out,
            const std::function<bool(long long)>& admissible, const std::string& rule);
  void Read(const std::string& key, int* out, int min_value, int max_value);
  void Read(const std::string& key, std::uint64_t* out);
  void Read(const std::string& key, bool* out);
  void Read(const std::string& key, std::string* out);
  /// A 3-vector written as a sequence `[x, y, z]`.
  void Read(const std::string& key, Eigen::Vector3d* out);

  /// Same as Read, but the field must be present.
  template <typename T, typename... Args>
  void Require(const std::string& key, T* out, Args... args) {
    if (!Has(key)) Fail(key, "is required but missing");
    Read(key, out, args...);
  }

  bool Has(const std::string& key) const;
  /// The field's YAML text as messages quote it ('0.5', '[1, 2, 3]').
  std::string Text(const std::string& key) const;
  /// The raw node of a field (marks it as known). Undefined node if absent.
  YAML::Node Node(const std::string& key);
  /// A nested mapping (required) or a sequence of mappings.
  MapReader Child(const std::string& key);
  std::vector<MapReader> ChildList(const std::string& key);

  /// Throws ConfigError for the first key of the mapping that no Read/Require/Node asked for.
  void Finish() const;

  /// Throws ConfigError "<file>: <path.key>: <what>".
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const;

  const std::string& file() const { return file_; }
  std::string FieldPath(const std::string& key) const;

 private:
  YAML::Node node_;
  std::string file_;
  std::string path_;
  std::set<std::string> known_;
};

/// Checks a finite number against a bound; message as MapReader::Fail. Shared with CLI parsing.
void CheckNumber(double value, Bound bound, const std::string& where);

}  // namespace vp::io
