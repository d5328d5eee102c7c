// `vertiport geometry-distances`: signed distance from stdin points to the structure.

#include "apps/command.h"
#include "core/base/config_reader.h"
#include "geometry/vertiport_structure.h"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>

namespace vp::apps {

void RegisterGeometryDistances(CLI::App* root, CommandList* commands) {
  auto* path = new std::string("data/vertiport.yaml");
  CLI::App* app = root->add_subcommand(
      "geometry-distances",
      "Read lines 'x y z' from stdin; print '<signed distance, m> <nearest component>' per line");
  app->add_option("--vertiport", *path, "vertiport structure file")->capture_default_str();
  commands->push_back({app, [path]() {
    const geometry::VertiportStructure structure = geometry::VertiportStructure::Load(*path);
    std::string line;
    long line_no = 0;
    char buf[64];
    while (std::getline(std::cin, line)) {
      ++line_no;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      std::istringstream in(line);
      double x, y, z;
      std::string extra;
      if (!(in >> x >> y >> z) || (in >> extra) || !std::isfinite(x) || !std::isfinite(y) ||
          !std::isfinite(z)) {
        std::cout.flush();
        throw io::ConfigError("stdin: line " + std::to_string(line_no) +
                              ": expected three finite numbers 'x y z', got '" + line + "'");
      }
      const geometry::StructureDistance d = structure.PointDistance({x, y, z});
      std::snprintf(buf, sizeof(buf), "%.17g", d.signed_distance);
      std::cout << buf << ' ' << structure.components()[d.component].name << '\n';
    }
    return 0;
  }});
}

}  // namespace vp::apps

VP_REGISTER_COMMAND(20, vp::apps::RegisterGeometryDistances);
