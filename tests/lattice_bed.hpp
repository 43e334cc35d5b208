#pragma once
// A small periodic bed for the tests of the fines: a jittered square lattice of touching spheres,
// three layers, D = 5 mm, periodic in x and y.
#include <cstdint>
#include <random>

#include "poresift/bed/bed.hpp"

namespace poresift::test_support {

inline bed::Bed lattice_bed(int nx = 6, int layers = 3) {
  bed::Bed b;
  const double d = 5e-3;
  b.box.lo = {0.0, 0.0, 0.0};
  b.box.hi = {nx * d, nx * d, 0.2};
  b.box.periodic = {true, true, false};
  b.reference_diameter_m = d;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  std::int64_t id = 1;
  for (int k = 0; k < layers; ++k)
    for (int j = 0; j < nx; ++j)
      for (int i = 0; i < nx; ++i) {
        const double off = (k % 2) * 0.5 * d;
        b.add(id++, 1, {(i + 0.5) * d + off + u(rng) * d, (j + 0.5) * d + off + u(rng) * d, 0.5 * d + k * 0.75 * d}, 0.5 * d);
      }
  bed::wrap_into_box(b);
  return b;
}

}  // namespace poresift::test_support
