#include "poresift/packing/scene_particles.hpp"

#include <type_traits>
#include <utility>

#include <fmt/format.h>

#include "poresift/packing/scene_run.hpp"

namespace poresift::packing {
namespace {

std::string located(const std::filesystem::path& file, std::size_t line, const std::string& message) {
  return line == 0 ? fmt::format("{}: {}", file.string(), message) : fmt::format("{}:{}: {}", file.string(), line, message);
}

}  // namespace

PlacementError::PlacementError(std::filesystem::path block_file, std::size_t block_line, std::string what_is_wrong)
    : std::invalid_argument(located(block_file, block_line, what_is_wrong)),
      file(std::move(block_file)),
      line(block_line),
      message(std::move(what_is_wrong)) {}

std::size_t block_size(const ParticleBlock& block) {
  return std::visit(
      [](const auto& b) -> std::size_t {
        using B = std::decay_t<decltype(b)>;
        if constexpr (std::is_same_v<B, GivenSpheres>) {
          return b.position_m.size();
        } else if constexpr (std::is_same_v<B, LatticeBlock>) {
          const auto m = lattice_sites_per_axis(b.fill);
          const std::size_t sites = m[0] * m[1] * m[2];
          if (sites == 0)
            throw PlacementError(b.source.file, b.source.line,
                                 b.source.where + ": the region [lo, hi] holds no lattice site; widen it or lower spacing");
          if (b.fill.count && sites < *b.fill.count)
            throw PlacementError(b.source.file, b.count_line,
                                 fmt::format("{}.count: the lattice has only {} sites", b.source.where, sites));
          return b.fill.count.value_or(sites);
        } else {
          return b.insertion.count;
        }
      },
      block);
}

dem::Particles place_scene_particles(const SceneConfig& config, std::mt19937_64& rng) {
  dem::Particles P = config.particles;
  const auto add = [&](const Vec3& x, double r, std::uint32_t material, std::uint32_t group, const Vec3& v, const Vec3& w) {
    P.add(x, r, dem::sphere_mass(r, config.materials.at(material).density_kg_m3), material, group, v, w);
  };
  for (const ParticleBlock& block : config.blocks) {
    if (const auto* g = std::get_if<GivenSpheres>(&block)) {
      for (std::size_t i = 0; i < g->position_m.size(); ++i)
        add(g->position_m[i], g->radius_m[i], g->material, g->group, g->velocity_m_s[i], g->angular_velocity_rad_s[i]);
    } else if (const auto* l = std::get_if<LatticeBlock>(&block)) {
      (void)block_size(block);  // refuses a lattice that does not fit
      const BlockProperties& c = l->properties;
      for (const Vec3& x : fill_lattice(l->fill, rng))
        add(x, l->fill.radius_m, c.material, c.group, c.velocity_m_s, c.angular_velocity_rad_s);
    } else {
      const auto& b = std::get<RandomBlock>(block);
      const InsertionResult placed = insert_random(config.box, P.position_m, P.radius_m, b.insertion, rng);
      if (!placed.complete)
        throw PlacementError(b.source.file, b.source.line,
                             fmt::format("{}: placed only {} of {} spheres in {} attempts; enlarge the region or lower count",
                                         b.source.where, placed.centres.size(), b.insertion.count,
                                         b.insertion.max_attempts));
      const BlockProperties& c = b.properties;
      for (const Vec3& x : placed.centres)
        add(x, b.insertion.radius_m, c.material, c.group, c.velocity_m_s, c.angular_velocity_rad_s);
    }
  }
  return P;
}

SceneConfig place_particles(SceneConfig config) {
  if (config.blocks.empty()) return config;
  std::mt19937_64 rng(config.seed);
  config.particles = place_scene_particles(config, rng);
  config.blocks.clear();
  return config;
}

}  // namespace poresift::packing
