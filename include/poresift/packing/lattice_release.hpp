#pragma once
// The starting state of a bed settled under gravity: "particles released from their initial
// positions on a cubic lattice settle in the periodic box under gravity" (Vyas et al., Sec. 2.1),
// the box periodic in x and y (20D × 20D in the paper).
//
// Layout: one sphere per site of a simple cubic lattice, filled in the order the diameters are
// given, x fastest, then y, then upward layer by layer. Pass the shuffled list of draw_diameters
// (size_distribution.hpp): a sorted list would release a bed already segregated by size.
//
// Spacing: pitch = d_max (1 + gap), the largest diameter plus a clearance, vertically; horizontally
// nx = floor(L_x / pitch) sites per row spread evenly over the period (spacing L_x / nx >= pitch),
// so the lattice is periodic itself and a sphere's periodic images are as far as its neighbours.
// gap = 0.05 by default: enough clearance that the released state has no contact to resolve even
// after jitter and rounding, and small enough that the column stays dense (simple cubic at
// 1.05 d_max: packing fraction 0.45 for equal spheres), so that the fall, the impact speeds and the
// settling time stay short.
//
// No overlaps, guaranteed: jitter moves each sphere horizontally by at most jitter × (s/2 − r) per
// axis (s the spacing on that axis), so two spheres on sites one spacing apart stay at least
// s − (s/2 − r_i) − (s/2 − r_j) = r_i + r_j apart along it; distinct sites (and images) differ by at
// least one spacing on some axis. jitter = 1 may therefore leave spheres touching, never overlapping.
#include <cstddef>
#include <random>
#include <span>

#include "poresift/bed/bed.hpp"

namespace poresift::packing {

struct LatticeRelease {
  double side_x_m = 0.0;  // the periodic box's side along x, L_x (the paper's 20D)
  double side_y_m = 0.0;  // along y, L_y
  double origin_x_m = 0.0;  // the box's lower corner in x and y
  double origin_y_m = 0.0;
  double floor_z_m = 0.0;   // z0: the lowest sphere's bottom is at or above it
  double gap = 0.05;        // pitch = d_max (1 + gap); >= 0
  // Random horizontal displacement, in [0, 1], as a fraction of the room each sphere has on its site.
  // 0 (the default) keeps a perfect lattice; equal spheres then need some jitter to break the
  // symmetry that would otherwise stack them in columns as they fall.
  double jitter = 0.0;
  // Each velocity component uniform in [−speed, speed], m/s; 0 (the default) leaves Bed::velocity empty.
  double speed_m_s = 0.0;
  // Stored as Bed::reference_diameter_m (0: unset, and the Bed then uses the diameter range's midpoint).
  double reference_diameter_m = 0.0;
};

struct LatticeBed {
  // Box [origin, origin + L) in x and y, periodic there; z from floor_z_m to top_m, bounded.
  // id: the index in the diameter list. type: 1 + the rank of the sphere's diameter among the
  // distinct diameters (bidisperse: 1 small, 2 large), as LAMMPS types start at 1.
  bed::Bed bed;
  double top_m = 0.0;      // max(z + r): the highest sphere's top
  double pitch_m = 0.0;    // d_max (1 + gap), the vertical spacing
  double spacing_x_m = 0.0;  // L_x / nx >= pitch
  double spacing_y_m = 0.0;
  std::size_t sites_x = 0;   // nx
  std::size_t sites_y = 0;   // ny
  std::size_t layers = 0;    // ceil(N / (nx ny)); the top layer may be partly filled
};

// Places the spheres. rng gives first the jitter (x then y, sphere by sphere; drawn even when
// jitter = 0), then the velocities (x, y, z, sphere by sphere), so that turning either on or off
// leaves the other as it was. Throws
// std::invalid_argument for no diameters, a non-positive or non-finite diameter, side or origin,
// gap < 0, jitter outside [0, 1], a negative speed, or a side shorter than one pitch.
LatticeBed release_on_lattice(std::span<const double> diameters_m, const LatticeRelease& options, std::mt19937_64& rng);

}  // namespace poresift::packing
