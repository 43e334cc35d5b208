#pragma once
// Each subcommand registers its options on the root app and returns what to run once parsed.
#include <functional>

#include <CLI/CLI.hpp>

namespace poresift::cli {

struct Subcommand {
  CLI::App* app = nullptr;
  std::function<int()> run;
  bool spreads_over_ranks = false;  // runs under `mpirun -np N` (N > 1): percolate, reproduce
};

Subcommand add_threshold_command(CLI::App& root);
Subcommand add_throat_command(CLI::App& root);
Subcommand add_figure_command(CLI::App& root);
Subcommand add_throats_command(CLI::App& root);
Subcommand add_dem_command(CLI::App& root);
Subcommand add_percolate_command(CLI::App& root);
Subcommand add_reproduce_command(CLI::App& root);
Subcommand add_bed_command(CLI::App& root);

}  // namespace poresift::cli
