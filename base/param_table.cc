#include "base/param_table.h"

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace vp::io {

std::string NumberText(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string JoinText(const std::vector<std::string>& items, const char* separator) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : separator) + s;
  return out;
}

void FailValue(const std::string& field, const std::string& value, const std::string& what) {
  throw ConfigError(field + ": value " + value + " " + what);
}

double ParseReal(const std::string& key, const std::string& text) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno != 0) FailValue(key, "'" + text + "'", "is not a number");
  return v;
}

std::int64_t ParseInteger(const std::string& key, const std::string& text) {
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno != 0) FailValue(key, "'" + text + "'", "is not an integer");
  return v;
}

bool ParseBoolean(const std::string& key, const std::string& text) {
  if (text == "true" || text == "1") return true;
  if (text == "false" || text == "0") return false;
  FailValue(key, "'" + text + "'", "is not a boolean (true/false)");
}

std::string JsonValueText(const nlohmann::json& v) {
  if (v.is_string()) return "'" + v.get<std::string>() + "'";
  if (v.is_number_float()) return NumberText(v.get<double>());
  return v.dump();
}

std::string IntervalText(double lo, bool lo_open, double hi, bool hi_open) {
  auto end = [](double x) {
    return x == kNoBound ? std::string("inf") : x == -kNoBound ? std::string("-inf") : NumberText(x);
  };
  return std::string(lo_open ? "(" : "[") + end(lo) + ", " + end(hi) + (hi_open ? ")" : "]");
}

bool InInterval(double x, double lo, bool lo_open, double hi, bool hi_open) {
  return std::isfinite(x) && (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
}

void ReadYamlField(MapReader* reader, const std::string& key, ParamKind kind, double lo,
                   bool lo_open, double hi, bool hi_open, const std::vector<std::string>& choices,
                   const std::string& rule, bool required, const nlohmann::json& current,
                   const std::function<void(const nlohmann::json&)>& set) {
  if (required && !reader->Has(key)) reader->Fail(key, "is required but missing");
  if (!reader->Has(key)) return;
  auto in_bounds = [&](double x) { return InInterval(x, lo, lo_open, hi, hi_open); };
  switch (kind) {
    case ParamKind::kReal: {
      const YAML::Node node = reader->Node(key);
      for (const std::string& word : choices) {  // a word admitted beside the numbers
        if (node.IsScalar() && node.Scalar() == word) {
          set(word);
          return;
        }
      }
      double v = current.is_number() ? current.get<double>() : 0.0;
      reader->Read(key, &v, in_bounds, rule);
      set(v);
      return;
    }
    case ParamKind::kInt:
    case ParamKind::kInt64: {
      long long v = current.get<long long>();
      const bool is_int = kind == ParamKind::kInt;
      reader->Read(
          key, &v,
          [&](long long x) {
            return (!is_int || (x >= INT_MIN && x <= INT_MAX)) && in_bounds(static_cast<double>(x));
          },
          rule);
      if (is_int) {
        set(static_cast<int>(v));
      } else {
        set(static_cast<std::int64_t>(v));
      }
      return;
    }
    case ParamKind::kSeed32: {
      long long v = 0;
      reader->Read(key, &v, [](long long x) { return x >= 0 && x <= 0xFFFFFFFFLL; }, rule);
      set(static_cast<std::uint32_t>(v));
      return;
    }
    case ParamKind::kUint64: {
      std::uint64_t v = current.get<std::uint64_t>();
      reader->Read(key, &v);
      set(v);
      return;
    }
    case ParamKind::kBool: {
      bool v = current.get<bool>();
      reader->Read(key, &v);
      set(v);
      return;
    }
    case ParamKind::kText:
    case ParamKind::kChoice: {
      std::string v = current.get<std::string>();
      reader->Read(key, &v);
      if (kind == ParamKind::kChoice) {
        bool known = false;
        for (const std::string& c : choices) known |= v == c;
        if (!known) reader->Fail(key, "value '" + v + "' " + rule);
      }
      set(v);
      return;
    }
    case ParamKind::kVec3: {
      Eigen::Vector3d v;
      for (int i = 0; i < 3; ++i) v[i] = current[i].get<double>();
      reader->Read(key, &v);
      for (int i = 0; i < 3; ++i) {
        if (!in_bounds(v[i])) reader->Fail(key, "value " + reader->Text(key) + " " + rule);
      }
      set(nlohmann::json{v[0], v[1], v[2]});
      return;
    }
  }
}

}  // namespace vp::io
