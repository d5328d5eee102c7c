#include "base/config_reader.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

namespace vp::io {
namespace {

constexpr std::uintmax_t kMaxYamlBytes = 16u << 20;

// The value as it appears in a one-line message: newlines escaped, at most 80 characters.
std::string Scalar(const YAML::Node& node) {
  std::string text;
  if (node.IsScalar()) {
    text = node.Scalar();
  } else {
    YAML::Emitter out;
    out << YAML::Flow << node;
    text = out.good() ? out.c_str() : "(unprintable)";
  }
  std::string shown;
  for (char c : text) {
    if (shown.size() >= 80) {
      shown += "...";
      break;
    }
    if (c == '\n') shown += "\\n";
    else if (c == '\r') shown += "\\r";
    else shown += c;
  }
  return "'" + shown + "'";
}

std::string BoundText(Bound bound) {
  switch (bound) {
    case Bound::kPositive: return "must be > 0";
    case Bound::kNonNegative: return "must be >= 0";
    case Bound::kAny: break;
  }
  return "must be finite";
}

bool Satisfies(double value, Bound bound) {
  if (!std::isfinite(value)) return false;
  if (bound == Bound::kPositive) return value > 0.0;
  if (bound == Bound::kNonNegative) return value >= 0.0;
  return true;
}

}  // namespace

YAML::Node LoadYamlFile(const std::string& path) {
  // A directory opens as a stream on Linux and reads as an empty document: say what it is.
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw ConfigError(path + ": file: is a directory, not a YAML file");
  }
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open file for reading (" + std::strerror(errno) + ")");
  if (std::filesystem::file_size(path, ec) > kMaxYamlBytes) {
    throw ConfigError(path + ": file: larger than 16 MiB, not a configuration file");
  }
  try {
    YAML::Node node = YAML::Load(in);
    if (in.bad()) throw ConfigError(path + ": file: read error");
    if (!node.IsMap()) throw ConfigError(path + ": top level: must be a mapping of fields");
    return node;
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": malformed YAML at line " + std::to_string(e.mark.line + 1) + ": " +
                      e.msg);
  }
}

void CheckNumber(double value, Bound bound, const std::string& where) {
  if (!Satisfies(value, bound)) {
    std::ostringstream out;
    out << where << ": value " << value << " " << BoundText(bound);
    throw ConfigError(out.str());
  }
}

MapReader::MapReader(const YAML::Node& node, std::string file, std::string path)
    : node_(node), file_(std::move(file)), path_(std::move(path)) {
  const std::string where = path_.empty() ? "top level" : path_;
  if (!node_.IsMap()) {
    throw ConfigError(file_ + ": " + where + ": expected a mapping of fields, got " + Scalar(node_));
  }
  // yaml-cpp keeps duplicate keys and answers lookups with the first: a second value of a field
  // would be ignored without a word. Keys must also be plain scalars to name a field at all.
  std::set<std::string> seen;
  for (const auto& kv : node_) {
    if (!kv.first.IsScalar()) {
      throw ConfigError(file_ + ": " + where + ": key " + Scalar(kv.first) +
                        " must be a plain field name");
    }
    if (!seen.insert(kv.first.Scalar()).second) Fail(kv.first.Scalar(), "duplicate key");
  }
}

std::string MapReader::FieldPath(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

void MapReader::Fail(const std::string& key, const std::string& what) const {
  throw ConfigError(file_ + ": " + FieldPath(key) + ": " + what);
}

bool MapReader::Has(const std::string& key) const { return bool(node_[key]); }

std::string MapReader::Text(const std::string& key) const { return Scalar(node_[key]); }

YAML::Node MapReader::Node(const std::string& key) {
  known_.insert(key);
  return node_[key];
}

void MapReader::Read(const std::string& key, double* out, Bound bound) {
  Read(key, out, [bound](double v) { return Satisfies(v, bound); }, BoundText(bound));
}

void MapReader::Read(const std::string& key, double* out,
                     const std::function<bool(double)>& admissible, const std::string& rule) {
  YAML::Node n = Node(key);
  if (!n) return;
  double value = 0.0;
  if (!n.IsScalar()) Fail(key, "expected a number, got " + Scalar(n));
  try {
    value = n.as<double>();
  } catch (const YAML::Exception&) {
    Fail(key, "expected a number, got " + Scalar(n));
  }
  if (!admissible(value)) Fail(key, "value " + Scalar(n) + " " + rule);
  *out = value;
}

void MapReader::Read(const std::string& key, int* out, int min_value, int max_value) {
  long long value = *out;
  Read(
      key, &value, [&](long long v) { return v >= min_value && v <= max_value; },
      "must be in [" + std::to_string(min_value) + ", " + std::to_string(max_value) + "]");
  *out = static_cast<int>(value);
}

void MapReader::Read(const std::string& key, long long* out,
                     const std::function<bool(long long)>& admissible, const std::string& rule) {
  YAML::Node n = Node(key);
  if (!n) return;
  long long value = 0;
  if (!n.IsScalar()) Fail(key, "expected an integer, got " + Scalar(n));
  try {
    value = n.as<long long>();
  } catch (const YAML::Exception&) {
    Fail(key, "expected an integer, got " + Scalar(n));
  }
  if (!admissible(value)) Fail(key, "value " + Scalar(n) + " " + rule);
  *out = value;
}

void MapReader::Read(const std::string& key, std::uint64_t* out) {
  YAML::Node n = Node(key);
  if (!n) return;
  if (!n.IsScalar() || n.Scalar().empty() || n.Scalar()[0] == '-') {
    Fail(key, "expected a non-negative integer, got " + Scalar(n));
  }
  try {
    *out = n.as<std::uint64_t>();
  } catch (const YAML::Exception&) {
    Fail(key, "expected a non-negative integer, got " + Scalar(n));
  }
}

void MapReader::Read(const std::string& key, bool* out) {
  YAML::Node n = Node(key);
  if (!n) return;
  try {
    *out = n.as<bool>();
  } catch (const YAML::Exception&) {
    Fail(key, "expected true or false, got " + Scalar(n));
  }
}

void MapReader::Read(const std::string& key, std::string* out) {
  YAML::Node n = Node(key);
  if (!n) return;
  if (!n.IsScalar()) Fail(key, "expected a string, got " + Scalar(n));
  *out = n.Scalar();
}

void MapReader::Read(const std::string& key, Eigen::Vector3d* out) {
  YAML::Node n = Node(key);
  if (!n) return;
  if (!n.IsSequence() || n.size() != 3) Fail(key, "expected [x, y, z], got " + Scalar(n));
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    try {
      v[i] = n[i].as<double>();
    } catch (const YAML::Exception&) {
      Fail(key, "expected [x, y, z] of numbers, got " + Scalar(n));
    }
    if (!std::isfinite(v[i])) Fail(key, "value " + Scalar(n) + " must be finite");
  }
  *out = v;
}

MapReader MapReader::Child(const std::string& key) {
  YAML::Node n = Node(key);
  if (!n) Fail(key, "is required but missing");
  if (!n.IsMap()) Fail(key, "expected a mapping, got " + Scalar(n));
  return MapReader(n, file_, FieldPath(key));
}

std::vector<MapReader> MapReader::ChildList(const std::string& key) {
  YAML::Node n = Node(key);
  if (!n) Fail(key, "is required but missing");
  if (!n.IsSequence()) Fail(key, "expected a list, got " + Scalar(n));
  std::vector<MapReader> children;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string path = FieldPath(key) + "[" + std::to_string(i) + "]";
    if (!n[i].IsMap()) {
      throw ConfigError(file_ + ": " + path + ": expected a mapping, got " + Scalar(n[i]));
    }
    children.emplace_back(n[i], file_, path);
  }
  return children;
}

void MapReader::Finish() const {
  for (const auto& kv : node_) {
    const std::string key = kv.first.Scalar();
    if (!known_.count(key)) Fail(key, "unknown field");
  }
}

}  // namespace vp::io
