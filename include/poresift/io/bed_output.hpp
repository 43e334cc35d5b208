#pragma once
// The files of a bed recipe run (study/bed_recipe_run.hpp), and its checkpoint.
//
// write_bed_outputs(dir, run) writes, every file whole or not at all:
//   bed.csv          the bed (poresift's bed format, for `poresift throats` and `poresift percolate`)
//   packing.csv      compression: the LS packing before compression, for other loads of the same packing
//   bed.vtp          for ParaView (when the recipe's output.vtk)
//   overlap_pdf.csv  the PDF of the pair overlaps delta/D
//   passing.csv      P_p(R) of the throat study (when the recipe's output.throats)
//   summary.json     bed_summary_json
//
// The checkpoint: checkpoint.json (the recipe it belongs to, the stage and its step count, walls,
// FIRE state, the LS packer's state while it grows), checkpoint.csv (the particles with their
// velocities), checkpoint_dem.txt (forces and tangential springs, io/dem_state.hpp) and
// checkpoint_reference.csv (the positions of the stage's last static check).
#include <filesystem>
#include <string>

#include "poresift/packing/bed_recipe.hpp"
#include "poresift/packing/protocol.hpp"
#include "poresift/study/bed_recipe_run.hpp"

namespace poresift::io {

struct BedOutputLabels {
  std::string recipe;  // the recipe file as the user named it
  std::string out;     // the output folder likewise
};

void write_bed_outputs(const std::filesystem::path& dir, const study::BedRecipeRun& run, const BedOutputLabels& labels);
// summary.json's object (the bed's summary, the stages, the protocol's own numbers, the throats);
// indent < 0: on one line.
std::string bed_summary_json(const study::BedRecipeRun& run, const BedOutputLabels& labels, int indent);

void write_bed_checkpoint(const std::filesystem::path& dir, const study::BedRecipeRun& run);
// Reads a checkpoint written for `recipe` (the same recipe file and protocol; InputError naming the
// file otherwise, or when it is damaged). Its particle count and seed are the run's: the caller
// sets them into the recipe (packing::set_particles, set_seed) before building the run.
packing::ProtocolCheckpoint read_bed_checkpoint(const std::filesystem::path& path, const packing::BedRecipe& recipe);
// A finished run's checkpoint files are spent: the next run in the folder starts afresh.
void remove_bed_checkpoint(const std::filesystem::path& dir);

}  // namespace poresift::io
