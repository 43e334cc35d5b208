#pragma once
// Overburden compression of a random packing (Vyas et al., Sec. 3.2): a Lubachevsky-Stillinger
// packing (ls_growth.hpp) in a box periodic in x and y (16 D sides, D = 4 mm, 10^4 spheres in
// the paper) with walls in z; Hertz-Mindlin contacts (E, nu = 0.3, e = 0.8, mu = 0.5,
// rho = 2500); no gravity; a fixed floor and a top wall servo-controlled to the pressure P
// (walls.hpp); run to static equilibrium.
//
// Force balance (Love-Weber over the bed, equal spheres, branch vectors of length D): the trace
// of the stress is (1/V) sum_c f_c . l_c = (N z / 2) <f> D / V, with N = phi V / (pi D^3 / 6), so
//   <f> = pi D^2 p / (z phi),   p = tr(sigma) / 3,
// and Hertz (delta/D = (3 f / (2 E* D^2))^(2/3) for equal spheres, E* = E / (2 (1 - nu^2)),
// docs/conventions.md) gives the overlap of that force. At E = 1 GPa, P = 1e3 Pa, z = 6,
// phi = 0.64: <f> = 0.013 N and delta/D = 1.7e-4, forty times below the 0.65 % the paper reports.
// Every (E, P) case reaches equilibrium in the small-strain regime where the bed's geometry
// hardly changes, so delta/D depends on P/E* alone, as (P/E*)^(2/3).
//
// The protocol:
//   1. (unless a packing is given) grow the LS packing; its spheres touch the walls at lo and hi;
//   2. pre-compress it affinely in z by the strain that the force-balance estimate predicts
//      (so that the servo does not have to push the whole bed from contact), put the floor at
//      box.lo.z and the servo wall at the compressed top, and relax with FIRE (or the dashpots
//      alone) until static: KE / elastic energy < 1e-6, unbalanced-force ratio < 1e-4 and the
//      wall pressure within 1e-3 of P (equilibrium.hpp);
//   3. with a target mean overlap instead of P: P <- P (target / <delta/D>)^(3/2) (the Hertz
//      scaling) and relax again, until the mean overlap is within overlap_tolerance of the target.
//
// Time step: time_step_fraction x pi sqrt(m*_min / k), k = dF/d delta = 2 E* sqrt(r* delta) the
// Hertz stiffness of two of the smallest spheres at 5 x the estimated mean overlap (the largest
// overlaps of a packing are 3-5 times the mean). The engine's Rayleigh-time guard is switched
// off: it bounds the time step of impacts at elastic-wave speed, here the contacts are static
// and far softer (at E/P = 1e7 the Hertz stiffness at the overlaps reached is that of a contact
// time 30 times the Rayleigh time).
//
// Servo: v = G (P A - F), with G = H / (M A tau): M = (3/2) P / eps the bed's tangent modulus
// (Hertz), H its height, tau = servo_time_crossings x H / sqrt(M / (phi rho)) (that many times
// the time a compression wave takes to cross the bed), max speed 10 eps H / tau.
#include <cstddef>
#include <cstdint>
#include <optional>

#include "poresift/bed/bed.hpp"
#include "poresift/packing/equilibrium.hpp"
#include "poresift/packing/fire.hpp"
#include "poresift/packing/protocol.hpp"
#include "poresift/bed/size_distribution.hpp"
#include "poresift/contact/material.hpp"
#include "poresift/dem/walls.hpp"

namespace poresift::packing {

struct CompressionOptions {
  // The packing (step 1): particles spheres of the distribution (monodisperse D = 4 mm in the
  // paper), side_over_D x side_over_D periodic, walls in z at the height where the spheres fill
  // the box at ls_box_packing_fraction, grown at ls_growth_rate until jammed.
  bed::SizeDistribution distribution = monodisperse_4mm();
  std::size_t particles = 10000;
  double side_over_D = 16.0;
  double ls_growth_rate = 1e-2;
  double ls_box_packing_fraction = 0.64;
  double ls_jamming_pressure = 1e12;
  // The material of the spheres and the walls (Sec. 3.2).
  contact::Material material{1e9, 0.3, 0.8, 0.5, 2500.0, 0.0};
  // The load: the servo's pressure P (Pa); or, when target_mean_overlap > 0, the mean delta/D
  // to reach (P is then found; pressure_pa, if > 0, is the first guess).
  double pressure_pa = 1e3;
  double target_mean_overlap = 0.0;
  double overlap_tolerance = 0.01;  // relative
  std::size_t max_overlap_iterations = 8;
  Relaxation relaxation = Relaxation::fire;
  FireOptions fire;
  StaticCriteria criteria = default_criteria();
  double time_step_fraction = 0.1;
  double servo_time_crossings = 1.0;
  // The coordination number and packing fraction the estimates assume before the bed is known.
  double estimate_coordination = 5.5;
  double estimate_packing_fraction = 0.63;
  double skin_over_D = 0.05;
  std::uint64_t seed = 1;  // the LS packing's (and the diameters' shuffle)
  int threads = 0;
  std::size_t report_every_steps = 100;

  static StaticCriteria default_criteria();
  static bed::SizeDistribution monodisperse_4mm();
};

// The force-balance estimates (see the file comment).
// <f> = pi D^2 p / (z phi).
double mean_contact_force_estimate(double pressure_pa, double diameter_m, double coordination, double packing_fraction);
// delta / D of two equal spheres of diameter D pressed by force f: (3 f / (2 E* D^2))^(2/3).
double hertz_overlap_over_D(double force_n, double effective_modulus_pa, double diameter_m);
// The two composed, with E* = E / (2 (1 - nu^2)).
double force_balance_overlap_over_D(double pressure_pa, const contact::Material& material, double diameter_m,
                                    double coordination, double packing_fraction);

// Runs the protocol: grows the packing (or takes `packing`, a bed periodic in x and y whose z
// extent [box.lo.z, box.hi.z] is the space between the walls), compresses and relaxes it.
// Validates the options (std::invalid_argument naming the field). A checkpoint of an earlier call
// with the same options continues it. The result's summary has the wall pressure and the stress;
// `pressure_pa` in the checkpoint/result is the pressure finally applied.
struct CompressionResult {
  ProtocolResult protocol;
  double pressure_pa = 0.0;       // applied (found, with a target overlap)
  std::size_t overlap_iterations = 0;
  double ls_packing_fraction = 0.0;  // of the LS packing, before compression (box between walls)
  double force_balance_overlap_over_D = 0.0;  // the estimate at the bed's own z, phi and P
  double force_balance_overlap_trace_over_D = 0.0;  // the same with p = tr(sigma)/3 measured
  std::vector<double> overlaps_over_D;  // every pair contact's delta / D (the distribution)
  bed::Bed packing;  // the LS packing before compression (when grown by this call), to reuse
};
CompressionResult compress_bed(const CompressionOptions& options, const ProgressCallback& progress = {},
                               const ProtocolCheckpoint* resume = nullptr, const bed::Bed* packing = nullptr);

// The protocol's first two steps alone, for a bed another engine is to compress (io/lammps_deck.hpp).
// Step 1: the LS packing compress_bed grows for these options (the same bed, bit for bit).
bed::Bed grow_compression_packing(const CompressionOptions& options);

// Step 2's starting state for `packing` (grown, or the recipe's packing file): the spheres at
// rest, pre-compressed affinely by `strain` above the floor; the servo wall at lid_z_m with its
// law v = G (P A - F) (servo.gain_m_s_n, servo.max_speed_m_s; A = area_m2); the time step. With a
// target overlap, pressure_pa is the first pressure of the search.
struct CompressionStart {
  bed::Bed bed;  // box: the packing's (periodic x, y; z between the walls before compression)
  double pressure_pa = 0.0;
  double strain = 0.0;
  double floor_z_m = 0.0;
  double lid_z_m = 0.0;
  double area_m2 = 0.0;
  double time_step_s = 0.0;
  dem::ServoControl servo;
  double mean_overlap_estimate = 0.0;  // delta/D of force balance at the estimated z and phi
  double height0_m = 0.0;              // the packing's height between the walls, before the strain
  double solid_volume_m3 = 0.0;        // of its spheres
  double compressed_z(double z) const noexcept { return floor_z_m + (z - floor_z_m) * (1.0 - strain); }
};
CompressionStart compression_start(const CompressionOptions& options, const bed::Bed& packing);

std::string describe(const CompressionOptions& options);

// Throws std::invalid_argument naming the first field out of range (compress_bed calls it first).
void validate(const CompressionOptions& options);

// The same bed with n particles: side_over_D scales by (n / particles)^(1/3) (same aspect ratio).
CompressionOptions with_particles(const CompressionOptions& options, std::size_t n);

}  // namespace poresift::packing
