#pragma once
/// The safety layer's settings as users write them: on the command line
///   --safety none | ipopt[,key=value...] | cbf[,key=value...] | FILE.yaml
/// and in a YAML file (`mode: ipopt|cbf` plus the same keys). Every settable field of
/// SafetyConfig is declared once in safety_spec.cc, in an io::Param table (base/param_table.h:
/// name, member, unit, bounds, meaning); that one table parses both forms, validates, echoes the
/// values into summary.json and writes the help text.

#include "safety/safety_layer.h"

#include <nlohmann/json_fwd.hpp>

#include <memory>
#include <optional>
#include <string>

namespace vp::safety {

/// The configuration a spec names; empty for "none". Mode defaults apply first (see
/// SafetyParamsHelp), then the keys in order; a key given twice, an unknown key or a bad value
/// throws io::ConfigError "--safety: <key>: value <v> <what>" (a file: "<file>: <key>: ...").
std::optional<SafetyConfig> ParseSafetySpec(const std::string& spec);

/// The defaults of a mode ("ipopt" or "cbf"); throws io::ConfigError for another name.
SafetyConfig DefaultSafetyConfig(const std::string& mode);

/// Throws io::ConfigError naming the field and value of the first setting out of its bounds.
void ValidateSafetyConfig(const SafetyConfig& config);

/// Every declared parameter with its value, plus `mode` (summary.json `safety_params`).
/// `sensing_range` reads "controller" when it is the wrapped controller's.
nlohmann::json SafetyParamsJson(const SafetyConfig& config);

/// One line per parameter: name, unit, default, bounds, meaning (for --help and the README).
std::string SafetyParamsHelp();
/// The same as a Markdown table (`vertiport params --markdown safety`).
std::string SafetyParamsMarkdown();

/// `controller` inside the safety layer that `spec` names (ParseSafetySpec), unchanged for
/// "none": how every command and the Python module apply `--safety`.
std::unique_ptr<core::Controller> WithSafety(std::unique_ptr<core::Controller> controller, const std::string& spec);

}  // namespace vp::safety
