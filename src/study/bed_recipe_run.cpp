#include "poresift/study/bed_recipe_run.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "poresift/bed/contacts.hpp"

namespace poresift::study {
namespace {

// The overlap PDF's bins: fine enough for the shape, coarse enough for a few thousand contacts.
constexpr std::size_t kOverlapBins = 50;

}  // namespace

BedRecipeRun::BedRecipeRun(packing::BedRecipe recipe, std::optional<bed::Bed> packing)
    : recipe_(std::move(recipe)), packing_(std::move(packing)) {
  if (recipe_.protocol == packing::BedProtocol::settling) {
    packing::validate(recipe_.settling);
  } else {
    packing::validate(recipe_.compression);
    if (packing_ && packing_->size() != recipe_.compression.particles)
      throw std::invalid_argument(fmt::format("the packing has {} spheres, the recipe {}", packing_->size(),
                                              recipe_.compression.particles));
  }
}

void BedRecipeRun::restore(packing::ProtocolCheckpoint checkpoint) {
  if (checkpoint.n_particles != recipe_.particles() || checkpoint.seed != recipe_.seed())
    throw std::invalid_argument(fmt::format("the checkpoint is of {} particles and seed {}, the recipe {} and {}",
                                            checkpoint.n_particles, checkpoint.seed, recipe_.particles(), recipe_.seed()));
  resume_ = std::move(checkpoint);
  result_.resumed = true;
  finished_ = false;
}

run::Outcome BedRecipeRun::run(const run::ProgressCallback& progress, const run::StopToken& stop) {
  if (finished_) return run::Outcome::finished;
  const auto on_progress = [&](const packing::ProtocolProgress& p) {
    if (progress) {
      const std::string state = std::isfinite(p.reduced_pressure)
                                    ? fmt::format("phi {:.4f} p {:.2g}", p.packing_fraction, p.reduced_pressure)
                                    : fmt::format("t {:.3g} s UFR {:.2g}", p.simulated_time_s, p.unbalanced_force_ratio);
      progress({std::clamp(p.fraction, 0.0, 1.0), fmt::format("{}/{} {}  {}", p.stage_index + 1, p.stage_count, p.stage, state)});
    }
    return !stop.requested();
  };
  const packing::ProtocolCheckpoint* resume = resume_ ? &*resume_ : nullptr;
  packing::ProtocolResult protocol;
  if (recipe_.protocol == packing::BedProtocol::settling) {
    protocol = packing::settle_bed(recipe_.settling, on_progress, resume);
  } else {
    result_.compression = packing::compress_bed(recipe_.compression, on_progress, resume, packing_ ? &*packing_ : nullptr);
    protocol = std::move(result_.compression->protocol);
    result_.compression->protocol = {};
  }
  if (!protocol.completed) {
    checkpoint_ = std::move(protocol.checkpoint);
    resume_ = checkpoint_;
    return run::Outcome::stopped;
  }
  result_.protocol = std::move(protocol);
  const packing::BedSummary& s = result_.protocol.summary;
  result_.overlaps_over_D.clear();
  if (result_.compression) {
    result_.overlaps_over_D = result_.compression->overlaps_over_D;
  } else {
    for (const auto& c : bed::find_contacts(result_.protocol.bed, 0.0))
      if (c.overlap_m > 0.0) result_.overlaps_over_D.push_back(c.overlap_m / s.reference_diameter_m);
  }
  result_.overlap_pdf = bed::histogram(result_.overlaps_over_D, kOverlapBins, 0.0, std::max(1e-6, s.max_overlap_over_D));
  if (recipe_.output.throats) result_.throats = run_throat_study(result_.protocol.bed);
  finished_ = true;
  return run::Outcome::finished;
}

}  // namespace poresift::study
