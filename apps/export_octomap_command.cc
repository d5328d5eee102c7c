// `vertiport export-octomap`: the inflated structure as an OctoMap .bt file for octovis and
// for planners that read OctoMap directly.

#include "apps/command.h"
#include "geometry/occupancy.h"
#include "geometry/vertiport_structure.h"

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

namespace vp::apps {
namespace {

struct ExportOctomapArgs {
  std::string out;                               ///< .bt file to write
  std::string vertiport = "data/vertiport.yaml";  ///< structure file
  geometry::OccupancyOptions occupancy;           ///< resolution and inflation, m
};

int RunExportOctomap(const ExportOctomapArgs& args) {
  const geometry::VertiportStructure structure = geometry::VertiportStructure::Load(args.vertiport);
  const auto start = std::chrono::steady_clock::now();
  const geometry::StructureOccupancy occupancy(structure, args.occupancy);
  const double build_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  occupancy.WriteBinary(args.out);

  std::printf("occupied voxels: %zu (resolution %g m, inflate %g m, built in %.3f s)\n",
              occupancy.NumOccupiedVoxels(), args.occupancy.resolution, args.occupancy.inflate,
              build_s);
  std::printf("tree memory: %zu bytes\n", occupancy.MemoryUsageBytes());
  std::printf("wrote: %s (%ju bytes)\n", args.out.c_str(),
              static_cast<std::uintmax_t>(std::filesystem::file_size(args.out)));
  return 0;
}

}  // namespace

void RegisterExportOctomap(CLI::App* root, CommandList* commands) {
  // Shared with the command's closure, which lives as long as the CLI11 tree that binds to it
  // (a plain `new` showed up as a leak under LeakSanitizer and changed the exit code).
  auto args = std::make_shared<ExportOctomapArgs>();
  CLI::App* app = root->add_subcommand(
      "export-octomap", "Write the structure, inflated, as an OctoMap binary file (.bt)");
  app->add_option("--out", args->out, "OctoMap file to write (.bt)")->required();
  app->add_option("--resolution", args->occupancy.resolution, "voxel edge, m, in [0.001, 10]")
      ->check(RealRange(1e-3, 10.0))
      ->capture_default_str();
  app->add_option("--inflate", args->occupancy.inflate,
                  "margin added to every component, m, in [0, 10]")
      ->check(RealRange(0.0, 10.0))
      ->capture_default_str();
  app->add_option("--vertiport", args->vertiport, "vertiport structure file")
      ->capture_default_str();
  commands->push_back({app, [args]() { return RunExportOctomap(*args); }});
}

}  // namespace vp::apps

VP_REGISTER_COMMAND(30, vp::apps::RegisterExportOctomap);
