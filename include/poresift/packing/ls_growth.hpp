#pragma once
// Random packings of hard spheres by Lubachevsky–Stillinger growth: event-driven molecular
// dynamics of spheres whose diameters grow linearly in time, D_i(t) = d_i s(t), until the packing
// jams or reaches a target packing fraction. Lubachevsky & Stillinger, J. Stat. Phys. 60 (1990)
// 561; the event scheme follows Donev, Torquato & Stillinger, J. Comput. Phys. 202 (2005) 737
// and 765; the jamming criterion and the growth-rate convention follow Skoge, Donev, Stillinger
// & Torquato, Phys. Rev. E 74 (2006) 041127. The paper (Sec. 3.2) builds its 10^4-sphere bed
// this way.
//
// Units. Inside the packer lengths are in units of l = (V/N)^(1/3) (V the box volume, N the
// number of spheres), masses are all 1 and the temperature is kT = 1, so that the thermal speed
// sqrt(kT/m) is 1. The growth rate
//     gamma = d<D>/dt / sqrt(kT/m),
// the speed at which the number-mean diameter grows over the thermal speed, is dimensionless, like
// Skoge et al.'s expansion rate (lengths in D, speeds in sqrt(kT/m)); l is close to D at jamming.
// Everything the caller passes or gets back in a Bed is in metres.
//
// Masses. All spheres have the same mass, also when they differ in size. Whether a configuration
// is jammed is a matter of geometry, not of masses; equal masses give every sphere the same
// thermal speed, so that gamma means the same for small and large spheres.
//
// Boxes. Each axis of the Box is either periodic or bounded by two hard flat walls at lo and hi
// (the paper's bed: periodic in x and y, walls in z).
//
// Pressure. The reduced pressure p = PV/(N kT) is the hard-sphere virial over a window of events
// (Alder & Wainwright, J. Chem. Phys. 33 (1960) 1439; Allen & Tildesley, Computer Simulation of
// Liquids, Sec. 2.4):
//     p = 1 + sum_c sigma_c J_c / integral(sum_i m v_i^2 dt),
// with J_c the impulse and sigma_c the centre distance of collision c. A wall collision enters as
// r J (r the sphere's radius): walls at lo and hi stand for a periodic system of twice the height
// with every sphere mirrored, where a wall collision is a collision with the sphere's own image
// (sigma = 2 r, the same J) and every pair collision happens twice; that system's virial, over
// its 2N spheres, is the sum above.
//
// Events. Each sphere holds one event, its earliest: a collision with a neighbour or a wall, or
// leaving its bounding neighbourhood (Donev et al. 2005, part II), when its neighbour list is
// rebuilt from a cell grid over the neighbourhoods' anchors. The spheres' events sit in a
// tournament tree. A sphere is moved only at its own events; every window all are brought to
// the same time, and the clock restarts, so that event times near jamming (1e-16 apart) keep
// their digits.
//
// Determinism. One seeded std::mt19937_64 draws the initial positions and velocities; nothing is
// random afterwards and every container is ordered, so a seed fixes the result bit for bit, and
// a run stopped and resumed from its LsState gives the bits of the run that never stopped.
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "poresift/bed/bed.hpp"
#include "poresift/geometry/vec3.hpp"

namespace poresift::packing {

// ---- kernels: pure functions of the state of one pair or one sphere and a wall ----

inline constexpr double kNoCollision = std::numeric_limits<double>::infinity();

// Two growing spheres i and j at one instant.
struct GrowingPair {
  Vec3 separation;             // r_j - r_i (minimum image)
  Vec3 relative_velocity;      // v_j - v_i
  double contact_distance = 0.0;     // sigma = (D_i + D_j)/2 now
  double contact_growth_rate = 0.0;  // d sigma / dt >= 0
};

// The time from now until |r + v t| = sigma + sigma' t, the earliest root at which the spheres
// approach each other, or kNoCollision. Touching or overlapping (by rounding) and approaching
// gives 0. The roots are taken in the form that avoids cancellation (Numerical Recipes Sec. 5.6;
// Donev et al. 2005, part I).
double pair_collision_time(const GrowingPair& pair) noexcept;

// r.v - sigma sigma': negative while the gap between the surfaces closes.
inline double pair_approach_rate(const GrowingPair& pair) noexcept {
  return dot(pair.separation, pair.relative_velocity) - pair.contact_distance * pair.contact_growth_rate;
}

// A growing sphere and a flat wall, along the wall's normal.
struct GrowingSphereWall {
  double centre_to_wall = 0.0;      // distance from the centre to the wall plane
  double speed_towards_wall = 0.0;  // velocity component towards the wall
  double radius = 0.0;
  double radius_growth_rate = 0.0;  // dr/dt >= 0
};

// The time from now until the surface reaches the wall, or kNoCollision.
double wall_collision_time(const GrowingSphereWall& contact) noexcept;

// A growing sphere inside its bounding neighbourhood: a fixed sphere of radius R about an anchor
// (Donev, Torquato & Stillinger, J. Comput. Phys. 202 (2005) 765: two spheres can touch
// only if their neighbourhoods overlap, so each sphere needs to look only at those neighbours
// until it leaves its own).
struct GrowingSphereInNeighbourhood {
  Vec3 offset;                      // centre - anchor
  Vec3 velocity;
  double room = 0.0;                // R - r now, > 0 inside
  double radius_growth_rate = 0.0;  // dr/dt >= 0
};

// The time from now until |offset + v t| = room - r' t, when the surface reaches the
// neighbourhood's boundary; 0 if it is there already, kNoCollision if it never gets there.
double neighbourhood_exit_time(const GrowingSphereInNeighbourhood& sphere) noexcept;

struct PairCollision {
  Vec3 velocity_i;
  Vec3 velocity_j;
  double impulse = 0.0;  // |J| along the line of centres, >= 0 for an approaching pair
};

// The collision of two touching growing spheres: elastic for the surfaces, which approach at
// sigma' - u_n (u_n = (v_j - v_i).n; each surface moves out from its centre at sigma' / 2), so
// that u_n becomes 2 sigma' - u_n (Lubachevsky & Stillinger 1990; Donev et al. 2005, part I).
// The surfaces then separate at sigma' - u_n > 0: touching spheres part even though they grow.
// Momentum is conserved; kinetic energy grows by the work of the growth.
PairCollision collide_growing_spheres(const Vec3& velocity_i, const Vec3& velocity_j, const Vec3& separation,
                                      double mass_i, double mass_j, double contact_growth_rate) noexcept;

// The same against a wall, whose frame is at rest: the speed towards the wall u becomes
// -u - 2 r' (the pair rule with the sphere's mirror image). Returns the new speed towards the wall.
inline double wall_bounce_speed(double speed_towards_wall, double radius_growth_rate) noexcept {
  return -speed_towards_wall - 2.0 * radius_growth_rate;
}

// ---- the packer ----

struct LsOptions {
  // The box in metres. A periodic axis must be at least 3 (d_max + 2 neighbour_skin) D long at
  // the packing fraction 1 (or the target), the cell grid's minimum: about 4.5 jammed diameters
  // for equal spheres (some 100 spheres in a periodic cube). A bounded axis has walls at lo, hi.
  bed::Box box;
  // D_i / D for every sphere (N = size()), all > 0. D, the reference diameter, is what the
  // result's Bed reports as reference_diameter_m; for the paper's polydisperse beds, pass
  // diameters in [1 - w, 1 + w] so that D is the midpoint.
  std::vector<double> relative_diameters;
  // gamma, see above; >= 0 (0: no growth, the hard-sphere fluid at the initial packing
  // fraction, which stops at max_events). Faster growth jams lower (Skoge et al.).
  // Measured here for equal spheres in a periodic box (N = 500..10^4): gamma = 1 -> 0.586,
  // 0.3 -> 0.608, 0.1 -> 0.623..0.627, 1e-2 -> 0.643..0.645, 1e-3 -> 0.649 (N = 500); the
  // paper's bed (10^4 spheres, 16 D x 16 D, walls in z) at 1e-2: 0.641.
  // Cost: near jamming every e-fold of the pressure takes about 2 / gamma collisions per sphere,
  // so reaching p = 1e12 costs about 50 / gamma. At 1e-3 the jammed packing is isostatic (mean
  // contact number 5.97 once the 2 % rattlers are removed, as Skoge et al. find); at 1e-2 the
  // pressure outruns the relaxation of the last contacts (5.75, 5 % rattlers) though phi is
  // within ~1e-10 of where it would jam.
  double growth_rate = 1e-2;
  // Random sequential addition at this packing fraction starts the run; it must be below the
  // RSA limit (~0.38), and low values cost growth time at densities where little happens.
  double initial_packing_fraction = 0.2;
  // Stop exactly here (sum of sphere volumes / box volume); 0: grow until jammed.
  double target_packing_fraction = 0.0;
  // Jammed once a window's reduced pressure p = PV/(NkT) exceeds this (Skoge et al.: 1e12).
  double jamming_pressure = 1e12;
  // Stop after this many events (pair and wall collisions, neighbourhood rebuilds).
  std::uint64_t max_events = std::numeric_limits<std::uint64_t>::max();
  std::uint64_t seed = 1;
  // The window for the pressure and the thermostat: every this many collisions per sphere all
  // spheres are brought to the same time, the pressure is taken, velocities are rescaled to
  // kT = 1 (growth heats the system; a hotter system would grow slower than gamma says) and the
  // progress callback is called.
  double collisions_per_sphere_per_window = 10.0;
  // Bounding neighbourhoods (Donev et al. 2005, part II): a sphere's neighbourhood reaches this
  // many D beyond its surface; spheres whose neighbourhoods overlap are neighbours. Larger: fewer
  // rebuilds in the fluid, more neighbours to check at every collision near jamming.
  double neighbour_skin = 0.1;
  // 0: the result keeps the box; D follows from where growth stopped. > 0: the result is scaled
  // uniformly about box.lo (box, centres, radii) so that D is exactly this many metres.
  double output_reference_diameter_m = 0.0;
};

enum class LsStopReason { target_packing_fraction, jammed, event_cap, callback };

struct LsProgress {
  double packing_fraction = 0.0;
  double reduced_pressure = 0.0;          // of the window just closed
  double temperature_before_rescale = 0.0;  // kT at the window's end, before the thermostat
  std::uint64_t events = 0;
  std::uint64_t collisions = 0;  // pair and wall collisions
};

// Called at the end of every window (collisions_per_sphere_per_window collisions per sphere,
// and at the final stop); return false to stop (LsStopReason::callback).
using LsProgressCallback = std::function<bool(const LsProgress&)>;

// Everything a run needs to go on, taken between windows, when all spheres are at the same time.
// Positions are relative to box.lo and, like velocities, in the packer's units (length l,
// thermal speed 1), so that a resumed run gives the bits of one that never stopped.
struct LsState {
  double length_unit_m = 0.0;  // l = (V/N)^(1/3); a resume checks it against its options
  std::vector<Vec3> position;  // wrapped into the box on periodic axes
  std::vector<Vec3> velocity;
  double scale = 0.0;          // s: D = s l
  double time = 0.0;           // simulated time since the start, in l / sqrt(kT/m)
  double reduced_pressure = 0.0;  // of the last window
  std::uint64_t events = 0;
  std::uint64_t collisions = 0;
  std::uint64_t windows = 0;
};

struct LsResult {
  bed::Bed bed;  // centres wrapped on periodic axes, radii in metres, reference_diameter_m = D
  double packing_fraction = 0.0;
  double reduced_pressure = 0.0;  // of the last window
  std::uint64_t events = 0;       // over the whole run, resumed parts included
  std::uint64_t collisions = 0;
  double wall_time_s = 0.0;       // of this call
  LsStopReason stop_reason = LsStopReason::event_cap;
};

// A resumable run. Construction places the spheres (or takes them from a state); run() grows
// them until a stop criterion or the callback stops it, and may be called again to go on (a
// criterion already met stops it at once).
class LsPacker {
 public:
  // Throws std::invalid_argument for options out of range, std::runtime_error when random
  // sequential addition cannot place the spheres at the initial packing fraction.
  explicit LsPacker(LsOptions options);
  // Goes on from a state of a packer with the same box and diameters; the growth rate and the
  // stop criteria may differ (e.g. gamma = 0 to let a packing relax at fixed phi).
  LsPacker(LsOptions options, LsState state);
  LsPacker(LsPacker&&) noexcept;
  LsPacker& operator=(LsPacker&&) noexcept;
  ~LsPacker();

  LsResult run(const LsProgressCallback& progress = {});

  LsState state() const;
  bed::Bed bed() const;
  double packing_fraction() const noexcept;

 private:
  struct Engine;
  std::unique_ptr<Engine> engine_;
};

// One run from the options to the end.
LsResult generate_ls_packing(const LsOptions& options, const LsProgressCallback& progress = {});

// The box of a bed of spheres of diameters relative_diameters * D that fills side x side x
// height at the given packing fraction: the side is side_over_diameter * D, the height follows.
// Periodic in x and y; walls in z or periodic. E.g. the paper's bed (Sec. 3.2): 10^4 spheres of
// D = 4 mm, side 16 D, packing fraction 0.64, walls in z.
struct LsBoxRequest {
  double reference_diameter_m = 0.0;
  double side_over_diameter = 16.0;
  double packing_fraction = 0.64;
  bool walls_in_z = true;
};
bed::Box box_for_packing_fraction(std::span<const double> relative_diameters, const LsBoxRequest& request);

}  // namespace poresift::packing
