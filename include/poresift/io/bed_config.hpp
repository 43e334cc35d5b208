#pragma once
// A packed-bed recipe as a TOML file (`poresift bed --config FILE`), parsed at the boundary into
// packing::BedRecipe (packing/bed_recipe.hpp): the protocol and the typed options of packing::settle_bed
// (settling.hpp) or packing::compress_bed (compression.hpp).
// Every key is optional unless marked (required); any other key is refused (most likely a
// typo). Errors are io::InputError with the file and the line of the offending key, the key in
// dotted form ("settling.stage[1].stiffness") and what is allowed. SI units, lengths of the box
// in units of D.
//
//   [bed]                            # (required)
//   protocol = "settling"            # (required) "settling" (Sec. 2.1) or "compression" (Sec. 3.2)
//   particles = 15000                # N (default: 15000 settling, 10000 compression)
//   seed = 1                         # diameters, lattice jitter, LS packing
//
//   [size_distribution]              # bed::SizeDistribution (default: monodisperse D = 5 mm
//   kind = "uniform"                 #   settling, 4 mm compression); monodisperse, uniform,
//   diameter = 0.005                 #   bidisperse, normal, log_normal, table
//   half_width = 0.1                 # w (uniform, bidisperse)
//   small_fraction = 0.5             # c_s (bidisperse), by basis
//   basis = "volume"                 # or "number"
//   class_increment = 0.01           # class spacing over D (uniform, normal, log_normal)
//   sigma = 5e-4                     # normal, m
//   log_sigma = 0.1                  # log_normal
//   truncation_sigmas = 3            # normal, log_normal
//   table = [[0.004, 0.3], [0.006, 0.7]]  # table: [diameter m, fraction] rows
//
//   [material]                       # spheres and walls
//   density = 2500                   # kg/m^3
//   restitution = 0.5                # e (settling default 0.5, compression 0.8)
//   friction = 0.1                   # mu (settling default 0.1, compression 0.5)
//   youngs_modulus = 1e9             # E, Pa (compression: required; settling: unused, linear law)
//   poisson_ratio = 0.3              # nu (default 0.3 compression, 0.4 settling)
//   rolling_friction = 0.0
//
//   [settling]                       # protocol = "settling"
//   side = 20                        # box side in x and y, in D (or side_x, side_y)
//   gravity = 9.81                   # m/s^2, along -z
//   lattice_gap = 0.05               # lattice_release.hpp
//   lattice_jitter = 0.5
//   time_step_fraction = 0.1         # of pi sqrt(m*_min / k_n), for every stage (settling.hpp)
//   skin = 0.2                       # Verlet skin, in D
//   [[settling.stage]]               # the stages in order (default: the two of settling.hpp)
//   stiffness = 1e4                  # (required) linear k_n, N/m
//   relaxation = "damped"            # or "fire"
//   kinetic_energy_ratio = 1e-7      # static criteria (equilibrium.hpp); defaults per stage as
//   unbalanced_force_ratio = 1e-3    #   in settling.hpp (the first stage's for stage 1, the
//   displacement = 1e-4              #   second's for later ones); displacement in D per check
//   check_interval = 0.01            #   (s), < 0 to skip the test
//   max_time = 10                    # s of simulated time before giving up
//   time_step_fraction = 0.14        # this stage's (over the one above), in (0, 0.3]
//
//   [compression]                    # protocol = "compression"
//   packing = "packing.csv"          # compress this packing (a bed file, relative to the recipe;
//                                    #   io::read_bed) instead of growing one: e.g. the packing.csv
//                                    #   an earlier run wrote, so that several loads share one packing
//   side = 16                        # box side in x and y, in D
//   growth_rate = 1e-2               # LS gamma
//   box_packing_fraction = 0.64      # LS box height: where the spheres fill it at this phi
//   jamming_pressure = 1e12          # LS stop
//   pressure = 1e3                   # servo P, Pa; exactly one of pressure ...
//   target_mean_overlap = 0.01       # ... or the mean delta/D to reach (P found)
//   overlap_tolerance = 0.01         # relative, with target_mean_overlap
//   max_overlap_iterations = 8
//   relaxation = "fire"              # or "damped"
//   time_step_fraction = 0.1
//   servo_crossings = 1.0            # servo time constant in wave crossings of the bed
//   skin = 0.05                      # in D
//   kinetic_energy_ratio = 1e-6      # static criteria (KE / elastic energy)
//   unbalanced_force_ratio = 1e-4
//   pressure_tolerance = 1e-3
//   check_interval = 2e-4            # s
//   max_time = 5                     # s
//
//   [fire]                           # FIRE parameters (fire.hpp)
//   alpha_start = 0.1
//   alpha_decay = 0.99
//   delay_steps = 5
//
//   [output]
//   vtk = true                       # bed.vtp beside bed.csv
//   throats = false                  # run the throat study on the bed; its statistics go into the summary
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string_view>

#include "poresift/bed/bed.hpp"
#include "poresift/packing/bed_recipe.hpp"
#include "poresift/io/input_error.hpp"

namespace poresift::io {

// Reads and validates a recipe; throws InputError (file, line, what is wrong and allowed).
packing::BedRecipe read_bed_config(const std::filesystem::path& path);
// The same from text in memory; `source` names it in messages.
packing::BedRecipe parse_bed_config(std::string_view text, const std::filesystem::path& source);

// The LS packing a compression recipe names (compression.packing, io::read_bed); nothing for a
// recipe that grows its own or settles. InputError naming the file when it cannot be read.
std::optional<bed::Bed> read_recipe_packing(const packing::BedRecipe& recipe);

}  // namespace poresift::io
