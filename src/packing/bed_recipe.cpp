#include "poresift/packing/bed_recipe.hpp"

namespace poresift::packing {

void set_particles(BedRecipe& c, std::size_t n) {
  if (c.protocol == BedProtocol::settling) c.settling = with_particles(c.settling, n);
  else c.compression = with_particles(c.compression, n);
}

void continue_from(BedRecipe& c, const ProtocolCheckpoint& checkpoint) {
  if (checkpoint.n_particles != c.particles()) set_particles(c, checkpoint.n_particles);
  set_seed(c, checkpoint.seed);
}

void set_seed(BedRecipe& c, std::uint64_t seed) {
  c.settling.seed = seed;
  c.compression.seed = seed;
}

}  // namespace poresift::packing
