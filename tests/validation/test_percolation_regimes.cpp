// The paper's two regimes (Vyas et al., Sec. 2.3, Fig. 3(a)) in the LIGGGHTS settled monodisperse
// bed (tests/data/liggghts/bed.data: 1800 spheres, D = 5 mm, 16.7 D deep, R_t0 = 6.464): fines of
// R = 6 (d_f > d_p of the smallest throats) are trapped near the top within 1.5 s, R = 7 pass
// through. 1000 fines released at rest at random points of the 2 D layer above the free surface,
// the paper's settings (E = 5e7 Pa, nu = 0.4, e = 0.8, mu = 0.5, dt = 5e-6 s, synchronized history),
// the fines counted as passed and removed at the floor.
//
// Thresholds are set with a margin from the values measured with 5000 fines (bench/README.md):
// R = 6 traps 0.82 of the fines by 1.5 s (the paper, in its own denser LS-grown bed: 97 %; this
// poured bed has phi = 0.597), 1 % get through, the depth distribution is log-normal; R = 7 traps
// under 0.2 %, is spread normally about a mean depth of ~10 D at 1 s, and sinks at ~5 cm/s.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "poresift/io/bed_file.hpp"
#include "poresift/percolation/fines_engine.hpp"
#include "poresift/percolation/statistics.hpp"

namespace {

using namespace poresift;

const std::filesystem::path kBedData = std::filesystem::path(PORESIFT_TEST_DATA_DIR) / "liggghts/bed.data";

struct Outcome {
  percolation::PopulationSample last;
  percolation::DepthDistribution depth;
  percolation::Velocities velocity;
};

Outcome run(double R, double time_s, std::size_t n = 1000) {
  const bed::Bed bed = io::read_bed(kBedData);
  const double D = bed.reference_diameter();
  double top = 0.0;
  for (std::size_t i = 0; i < bed.size(); ++i) top = std::max(top, bed.position[i].z + bed.radius[i]);
  const percolation::ReleaseLayer layer{top, top + 2.0 * D, 2024};
  percolation::EngineConfig cfg;  // the paper's defaults
  cfg.release = layer;
  percolation::FinesEngine engine(bed, percolation::release_fines(bed.box, layer, std::vector<double>(n, 0.5 * D / R)),
                                  cfg);
  percolation::PercolationRecorder rec(engine, 0.005);
  const auto steps = static_cast<std::size_t>(std::llround(time_s / cfg.dt_s));
  for (std::size_t done = 0; done < steps; done += 1000) {
    engine.run(1000);
    rec.sample(engine.time_s(), engine.fines());
  }
  const auto fines = engine.fines();
  Outcome out{rec.series().back(), percolation::depth_distribution(fines, engine.free_surface_z_m(), D, engine.time_s()),
              rec.velocities(fines, cfg.dt_s)};
  std::printf("R = %g at %g s: trapped %.4f, passed %.4f, mean depth %.3f D, depth fits: normal KS %.3f, log-normal KS "
              "%.3f (%s), descent %.4g m/s\n",
              R, time_s, out.last.trapped_fraction, out.last.passed_fraction, out.last.mean_depth_over_D,
              out.depth.normal.ks, out.depth.log_normal.ks, out.depth.preferred,
              out.velocity.mean_descent_velocity_m_s.value_or(0.0));
  return out;
}

TEST(PercolationRegimes, SixIsTrappedNearTheTop) {
  const Outcome o = run(6.0, 1.5);
  EXPECT_GT(o.last.trapped_fraction, 0.75);
  EXPECT_LT(o.last.passed_fraction, 0.05);  // a few find a way through the 16.7 D
  EXPECT_LT(o.last.mean_depth_over_D, 8.0);  // of a 16.7 D bed
  EXPECT_STREQ(o.depth.preferred, "log_normal");
}

TEST(PercolationRegimes, SevenPasses) {
  const Outcome o = run(7.0, 1.0);
  EXPECT_LT(o.last.trapped_fraction, 0.03);
  EXPECT_GT(o.last.mean_depth_over_D, 8.0);
  ASSERT_TRUE(o.velocity.mean_descent_velocity_m_s.has_value());
  EXPECT_GT(*o.velocity.mean_descent_velocity_m_s, 0.03);
  EXPECT_STREQ(o.depth.preferred, "normal");
}

}  // namespace
