// `vertiport geometry-distances`: signed distance from stdin points to the structure.

#include "apps/command.h"
#include "base/config_reader.h"
#include "base/format.h"
#include "base/point_line.h"
#include "geometry/vertiport_structure.h"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

namespace vp::apps {

void RegisterGeometryDistances(CLI::App* root, CommandList* commands) {
  auto path = std::make_shared<std::string>("data/vertiport.yaml");
  CLI::App* app = root->add_subcommand(
      "geometry-distances",
      "Read lines 'x y z' from stdin; print '<signed distance, m> <nearest component>' per line");
  app->add_option("--vertiport", *path, "vertiport structure file")->capture_default_str();
  commands->push_back({app, [path]() {
    const geometry::VertiportStructure structure = geometry::VertiportStructure::Load(*path);
    std::string line;
    long line_no = 0;
    while (std::getline(std::cin, line)) {
      ++line_no;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      const geometry::StructureDistance d =
          structure.PointDistance(io::ParsePointLine(line, line_no, "stdin"));
      std::cout << io::Format("%.17g", d.signed_distance) << ' '
                << structure.components()[d.component].name << '\n';
      if (!std::cout) return 1;  // main() reports the failed write
    }
    return 0;
  }});
}

}  // namespace vp::apps

VP_REGISTER_COMMAND(20, vp::apps::RegisterGeometryDistances);
