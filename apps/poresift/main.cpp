// poresift: the command-line tool. Parsing and printing only; the physics is in the library.
#include <exception>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli_support.hpp"
#include "commands.hpp"
#ifdef PORESIFT_WITH_MPI
#include "poresift/mpi/mpi_collective.hpp"
#endif

namespace {

// Under mpirun with several ranks, a rank that fails ends them all (MPI_Abort): the others may be
// waiting for it in a collective. Rank 0 alone prints the error the ranks share (they read the
// same input); another rank prints its own only if it is not a usage error. An error every rank
// meets before any collective (the command line itself) ends each rank alone, without the abort.
enum class Where { every_rank, this_rank };
int failed(int code, const std::string& message, bool usage, Where where = Where::this_rank) {
  using namespace poresift::cli;
  const bool spread = mpi_ranks() && mpi_ranks()->size() > 1 && where == Where::this_rank;
  if (is_root()) std::cerr << message;
  else if (!usage) std::cerr << fmt::format("(rank {}) {}", mpi_ranks()->rank(), message);
#ifdef PORESIFT_WITH_MPI
  if (spread) {
    std::cerr.flush();
    poresift::mpi::Session::abort(code);
  }
#else
  (void)spread;
#endif
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace poresift::cli;
#ifdef PORESIFT_WITH_MPI
  std::optional<poresift::mpi::Session> mpi;
  if (poresift::mpi::launched()) {
    try {
      mpi.emplace(argc, argv);
      mpi_ranks() = mpi->world();
    } catch (const std::exception& e) {
      std::cerr << fmt::format("poresift: error: MPI did not start: {}\n", e.what());
      return kExitRuntimeError;
    }
  }
#endif
  CLI::App app{"poresift: which fine particles pass through a packed bed of spheres, and which are trapped.\n"
               "Closed-form trapping thresholds, pore throats of packings, and DEM of percolating fines\n"
               "(after Vyas, Gao, Umbanhowar, Ottino & Lueptow). Values are in SI units.",
               "poresift"};
  app.set_version_flag("--version", std::string("poresift ") + PORESIFT_VERSION);
  app.require_subcommand(1, 1);
  std::vector<Subcommand> commands{add_threshold_command(app), add_throat_command(app), add_throats_command(app),
                                   add_figure_command(app), add_dem_command(app)};
  commands.push_back(add_percolate_command(app));
  commands.back().spreads_over_ranks = true;
  commands.push_back(add_reproduce_command(app));
  commands.back().spreads_over_ranks = true;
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
    return failed(kExitUsage, fmt::format("{}: error: {} (see '{} --help')\n", where, e.what(), where), true,
                  Where::every_rank);
  }

  for (const auto& command : commands) {
    if (!command.app->parsed()) continue;
    std::string where = "poresift " + command.app->get_name();
    for (const auto* sub : command.app->get_subcommands()) where += " " + sub->get_name();
    if (mpi_ranks() && mpi_ranks()->size() > 1 && !command.spreads_over_ranks)
      return failed(kExitUsage,
                    fmt::format("{}: error: it does not run over MPI ({} ranks); only percolate and reproduce do: run "
                                "it without mpirun\n",
                                where, mpi_ranks()->size()),
                    true, Where::every_rank);
    try {
      return command.run();
    } catch (const UsageError& e) {
      return failed(kExitUsage, fmt::format("{}: error: {} (see '{} --help')\n", where, e.what(), where), true);
    } catch (const std::exception& e) {
      return failed(kExitRuntimeError, fmt::format("{}: error: {}\n", where, e.what()), false);
    }
  }
  return kExitUsage;
}
