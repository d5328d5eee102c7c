#include "core/controller_registry.h"

#include "base/config_reader.h"

namespace vp::core {

bool ControllerSpec::Matches(const std::string& name) const {
  if (!prefix.empty() && prefix.back() == ':') return name.rfind(prefix, 0) == 0;
  if (!prefix.empty() && prefix.back() == ',') {  // "orca," matches "orca" and "orca,key=value..."
    return name.rfind(prefix, 0) == 0 || name == prefix.substr(0, prefix.size() - 1);
  }
  return name == prefix;
}

void ControllerRegistry::Add(ControllerSpec spec) { specs_.push_back(std::move(spec)); }

const ControllerSpec* ControllerRegistry::Find(const std::string& name) const {
  for (const ControllerSpec& s : specs_) {
    if (s.Matches(name)) return &s;
  }
  return nullptr;
}

std::unique_ptr<Controller> ControllerRegistry::Make(const std::string& name, const Model& model) const {
  if (const ControllerSpec* s = Find(name)) return s->make(name, model);
  throw io::ConfigError("--controller: unknown controller '" + name + "' (known: " + Usages(", ") + ")");
}

std::string ControllerRegistry::Usages(const std::string& separator) const {
  std::string out;
  for (const ControllerSpec& s : specs_) out += (out.empty() ? "" : separator) + s.usage;
  return out;
}

}  // namespace vp::core
