#pragma once
/// `vertiport validate-geometry`: the closed form and FCL against CGAL exact ground truth on
/// random sphere/cylinder configurations (SPEC section 7).

#include <cstdint>
#include <ostream>

namespace vp::geometry {

struct ValidationOptions {
  std::int64_t samples = 100000;  ///< configurations, > 0
  std::uint64_t seed = 1;
  double delta = 0.1;            ///< collision margin, m
  double tolerance = 1e-9;       ///< max |closed form - exact| allowed, m
};

struct BackendReport {
  double max_abs_error = 0.0;        ///< m, against CGAL
  std::int64_t verdict_disagreements = 0;
  std::int64_t failures = 0;         ///< queries that threw or returned non-finite values
  double ns_per_query = 0.0;
};

struct ValidationReport {
  std::int64_t samples = 0;
  std::int64_t samples_by_case[8] = {};  ///< indexed by the generator's case enum
  BackendReport closed_form;
  BackendReport fcl;
  double exact_ns_per_query = 0.0;
  bool passed = false;  ///< closed form: no disagreement and max error <= tolerance
};

ValidationReport ValidateGeometry(const ValidationOptions& options);
void PrintValidationReport(const ValidationReport& report, const ValidationOptions& options,
                           std::ostream& out);

}  // namespace vp::geometry
