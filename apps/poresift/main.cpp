// poresift: the command-line tool. Parsing and printing only; the physics is in the library.
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli_support.hpp"
#include "commands.hpp"

int main(int argc, char** argv) {
  using namespace poresift::cli;
  CLI::App app{"poresift: which fine particles pass through a packed bed of spheres, and which are trapped.\n"
               "Closed-form trapping thresholds, pore throats of packings, and DEM of percolating fines\n"
               "(after Vyas, Gao, Umbanhowar, Ottino & Lueptow). Values are in SI units.",
               "poresift"};
  app.set_version_flag("--version", std::string("poresift ") + PORESIFT_VERSION);
  app.require_subcommand(1, 1);
  std::vector<Subcommand> commands{add_threshold_command(app), add_throat_command(app), add_throats_command(app),
                                   add_figure_command(app), add_dem_command(app)};
  commands.push_back(add_percolate_command(app));
  commands.push_back(add_reproduce_command(app));
  commands.push_back(add_bed_command(app));

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string where = "poresift";
    for (const auto* sub : app.get_subcommands()) where += " " + sub->get_name();
    std::cerr << fmt::format("{}: error: {} (see '{} --help')\n", where, e.what(), where);
    return kExitUsage;
  }

  for (const auto& command : commands) {
    if (!command.app->parsed()) continue;
    std::string where = "poresift " + command.app->get_name();
    for (const auto* sub : command.app->get_subcommands()) where += " " + sub->get_name();
    try {
      return command.run();
    } catch (const UsageError& e) {
      std::cerr << fmt::format("{}: error: {} (see '{} --help')\n", where, e.what(), where);
      return kExitUsage;
    } catch (const std::exception& e) {
      std::cerr << fmt::format("{}: error: {}\n", where, e.what());
      return kExitRuntimeError;
    }
  }
  return kExitUsage;
}
