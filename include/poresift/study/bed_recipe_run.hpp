#pragma once
// A bed recipe (packing/bed_recipe.hpp) as a run of the library (run/control.hpp): the protocol
// that makes the bed (packing::settle_bed or packing::compress_bed), its summary, the PDF of its
// pair overlaps, and, when the recipe asks, the throat study of the bed. `poresift bed` is this run
// with the recipe read by io/bed_config.hpp and the result written by io/bed_output.hpp.
//
//   study::BedRecipeRun run(io::read_bed_config(path));
//   if (run.run(progress, stop) == run::Outcome::stopped) io::write_bed_checkpoint(dir, run);
//   ... later: run.restore(io::read_bed_checkpoint(dir / "checkpoint.json", run)); run.run(progress, stop);
//
// A stopped run restored continues bit for bit (packing/protocol.hpp: the protocol's checkpoint
// holds the particles, springs, walls, FIRE state and the LS packer's state while it grows).
#include <optional>
#include <string>
#include <vector>

#include "poresift/bed/bed.hpp"
#include "poresift/bed/statistics.hpp"
#include "poresift/packing/bed_recipe.hpp"
#include "poresift/packing/protocol.hpp"
#include "poresift/run/control.hpp"
#include "poresift/study/throat_study.hpp"

namespace poresift::study {

struct BedRecipeResult {
  packing::ProtocolResult protocol;                 // the bed, its summary, the stages
  std::optional<packing::CompressionResult> compression;  // compression only (its protocol moved to `protocol`)
  std::vector<double> overlaps_over_D;              // every pair contact's delta / D
  bed::Histogram overlap_pdf;                       // of those: 50 bins on [0, max(1e-6, max delta/D)]
  std::optional<ThroatStudy> throats;               // recipe.output.throats
  bool resumed = false;                             // this run was restored from a checkpoint
};

class BedRecipeRun {
 public:
  // Validates the recipe's options (std::invalid_argument naming the field). packing: the LS
  // packing to compress (recipe.packing read by the caller), which must have the recipe's count.
  explicit BedRecipeRun(packing::BedRecipe recipe, std::optional<bed::Bed> packing = std::nullopt);

  // Runs the protocol to its static state, or until `stop` asks (then checkpoint() holds where).
  run::Outcome run(const run::ProgressCallback& progress = {}, const run::StopToken& stop = {});
  bool finished() const noexcept { return finished_; }

  // Where a stopped run is; restore() continues from one of the same recipe (the caller checks
  // that it is: io::read_bed_checkpoint does).
  const packing::ProtocolCheckpoint& checkpoint() const noexcept { return checkpoint_; }
  void restore(packing::ProtocolCheckpoint checkpoint);

  const BedRecipeResult& result() const noexcept { return result_; }
  const packing::BedRecipe& recipe() const noexcept { return recipe_; }

 private:
  packing::BedRecipe recipe_;
  std::optional<bed::Bed> packing_;
  std::optional<packing::ProtocolCheckpoint> resume_;
  packing::ProtocolCheckpoint checkpoint_;
  BedRecipeResult result_;
  bool finished_ = false;
};

}  // namespace poresift::study
