#pragma once
// A bed recipe as a LAMMPS run (`poresift bed --export-lammps DIR`): DIR/in.bed, an input deck
// for LAMMPS's GRANULAR package (checked with LAMMPS 29 Sep 2021), and DIR/bed.data, the state
// the recipe's protocol starts from: for settling packing::settling_release (the diameters on the
// release lattice), for compression packing::compression_start (the LS packing grown from the
// seed, packing::grow_compression_packing, or the recipe's packing file, pre-compressed).
// `mpirun lmp -in in.bed`, run inside DIR, carries out the protocol's stages and writes
// DIR/bed.dump (dump custom: id type x y z radius, box bounds "pp pp fm", units si), which
// `poresift throats` and `poresift percolate --bed` read (io/lammps.hpp).
//
// The mapping of poresift's model onto LAMMPS, and what LAMMPS cannot express, is written into
// the deck's comments and docs/beds.md ("On a cluster with LAMMPS"). In short, for settling:
//   linear law k_n, k_t = (2/7) k_n, gamma_n = -2 beta sqrt(k_n m*), gamma_t = gamma_n, F_n >= 0
//     -> pair granular hooke k_n e' tangential linear_history k_t 1 mu damping tsuji
//        limit_damping, e' the restitution whose Tsuji alpha(e') equals -2 beta(e), so that
//        eta_n = alpha sqrt(m* k_n) is poresift's gamma_n for every pair (exact, polydisperse
//        too); the floor is fix wall/gran with the same coefficients (m* = m, as in poresift);
//   each stage: the same k_n, time step, gravity; run for at least the recipe's minimum time,
//     then until KE(skeleton)/(sum m g D) and the unbalanced-force ratio are below the stage's
//     limits (fix halt), for at most its max_time_s.
// What differs: a FIRE stage runs as damped dynamics (LAMMPS's FIRE is a minimizer: it moves
// positions only, without rotations or the contacts' tangential history); the displacement test
// is not expressed; LAMMPS limits the total tangential force (poresift the spring's); the
// unbalanced-force ratio's contact force is the mean of the pair contacts' total normal force
// (poresift: the elastic part, walls included); rattlers are spheres with < 2 pair contacts
// (poresift counts the floor too); a stiffened floor starts its contacts' tangential springs from
// zero (fix wall/gran is redefined).
// For compression: Hertz-Mindlin -> hertz/material E e' nu tangential mindlin 8G* 2 sqrt(G*/E*)
// mu damping tsuji limit_damping, alpha(e') = -sqrt(5) beta (poresift's dashpot uses the tangent
// stiffness 2 E* a, Tsuji's the secant (4/3) E* a); the walls get E / (1 + nu), since LAMMPS's
// wall fixes take E* = E' / (2 (1 - nu)); the servo lid is a region plane under fix
// wall/gran/region at the height of a point atom that fix move drives at the servo velocity
// clamp(G (P A - F)) (F from the fix's contacts array); no gravity; one stage to static: KE of the
// skeleton over a lower bound of the elastic energy (pair granular has none), the unbalanced-force
// ratio and the lid pressure's error. A target-overlap recipe is refused (std::invalid_argument):
// the pressure search is not exported.
#include <cstddef>
#include <filesystem>

#include "poresift/packing/bed_recipe.hpp"

namespace poresift::io {

struct LammpsDeckFiles {
  std::filesystem::path deck;  // DIR/in.bed
  std::filesystem::path data;  // DIR/bed.data
  std::filesystem::path dump;  // DIR/bed.dump, written by LAMMPS when the deck has run
};

// Writes the deck and the data file of the recipe with `particles` spheres (the box scaled as
// `poresift bed --particles` scales it) into `dir` (created if missing), each atomically. Throws
// std::invalid_argument for a target-overlap recipe or options the protocol refuses, io::InputError
// for a packing file that cannot be read.
LammpsDeckFiles write_lammps_deck(const std::filesystem::path& dir, const packing::BedRecipe& recipe,
                                  std::size_t particles);

// The restitution e' to give LAMMPS's `damping tsuji` so that its alpha(e') (the Tsuji et al.
// polynomial) is `alpha`: alpha decreases monotonically from 1.2728 at e' = 0 to 3e-4 at e' = 1,
// and an alpha outside that range is clamped to it.
double tsuji_restitution_for_alpha(double alpha);

}  // namespace poresift::io
