#pragma once
// A DEM scene as a TOML file, parsed at the boundary into the typed config of a scene run
// (packing::SceneConfig, packing/scene_run.hpp). Every key below is optional unless marked
// (required); any other key is refused, since it is most likely a typo. Errors are io::InputError with the file and the
// line of the offending key (toml++ records source positions), name the key in dotted form
// ("walls[1].motion") and say what is allowed. SI units throughout.
//
//   [simulation]
//   dt = 5e-6                      # (required) time step, s; refused above 0.2 x the Rayleigh time
//                                  # (max_time_step_fraction below)
//   steps = 20000                  # run length: exactly one of steps (integer >= 0) ...
//   time = 0.1                     # ... or simulated time, s (steps = round(time / dt))
//   gravity = [0, 0, -9.81]        # m/s^2 (default 0)
//   contact_model = "hertz_mindlin" # or any other law registered in contact/laws.hpp, with its
//                                  # keys (parameter_keys; a key of another law is refused):
//                                  # "linear": k_n (N/m, required), k_t (default 2/7 k_n);
//                                  # "hooke_viscous": k_n, gamma_n (N s/m, required), k_t
//   k_n = 1e4
//   k_t = 2857
//   tangential_scheme = "synchronized"  # or "standard" (simulation.hpp)
//   skin = 0.001                   # Verlet skin, m (default 0.2 x the largest diameter)
//   seed = 1                       # for [[particles.random]] and lattice jitter (default 1)
//   max_time_step_fraction = 0.2   # the guard: dt <= this x the smallest Rayleigh time, in (0, 1]
//                                  # (default 0.2; the paper's fines run at 0.30, so 0.35 there)
//
//   [box]                          # (required)
//   lo = [0, 0, 0]                 # (required) m
//   hi = [0.05, 0.05, 0.2]         # (required) m, hi > lo
//   periodic = "xy"                # any of x, y, z, or "none" (default "none")
//
//   [materials.NAME]               # at least one; NAME is what particles and walls refer to
//   youngs_modulus = 5e7           # (required) E, Pa
//   poisson_ratio = 0.4            # (required) nu
//   restitution = 0.8              # (required) e
//   friction = 0.5                 # (required) mu
//   density = 2500                 # (required) rho, kg/m^3
//   rolling_friction = 0.0         # mu_r
//
//   [groups.NAME]                  # a group "all" always exists and is the default
//   frozen = false                 # infinite mass: never integrated, still a contact partner
//   exclude = ["NAME", ...]        # groups (itself included) it has no contacts with
//
//   [[walls]]
//   axis = "z"                     # (required) x, y or z; must be a bounded axis of the box
//   side = "lo"                    # (required) "lo": below/before the particles (normal +axis),
//                                  #            "hi": above/after them (normal -axis)
//   position = 0.0                 # (required) m
//   material = "NAME"              # (required)
//   motion = "fixed"               # "fixed", "velocity" (velocity = m/s along the axis), or
//                                  # "servo": pressure (Pa), gain (m/s per N), max_speed (m/s),
//                                  # area (m^2, default the box cross-section); walls.hpp
//
//   Particles: any number of blocks of each kind, placed in the order written; every block
//   takes material (required) and group (default "all"); velocity and angular_velocity
//   ([x, y, z]) are optional where they make sense.
//   [[particles.sphere]]           # one sphere: position, radius (required), velocity, angular_velocity
//   [[particles.file]]             # a bed file read by io::read_bed: path (required, relative to
//                                  # the scene file), format ("auto", "csv", "dump", "data");
//                                  # radii and (when present) velocities come from the file
//   [[particles.lattice]]          # a simple cubic lattice of centres lo + (i + 1/2) spacing inside
//                                  # [lo, hi]: lo, hi, spacing, radius (required), count (at most
//                                  # this many, in x-fastest order), jitter (random displacement,
//                                  # as a fraction of (spacing - 2 radius)/2, in [0, 1]), velocity
//   [[particles.random]]           # count spheres at uniformly random non-overlapping positions,
//                                  # whole spheres inside [lo, hi] (LIGGGHTS insert/pack,
//                                  # all_in yes, overlapcheck yes, also against earlier blocks):
//                                  # count, radius, lo, hi (required), max_attempts (default
//                                  # 1000 x count), velocity
//
//   [output]
//   timeseries_every = 1000        # steps between rows of timeseries.csv (0: none; default 1000)
//   timeseries = ["time", "kinetic_energy", "contacts", "overlap", "walls", "stress"]
//                                  # the columns (default all): time (step, time_s),
//                                  # kinetic_energy (translational, rotational, total, J),
//                                  # contacts (pair and wall contacts), overlap (mean and max
//                                  # delta/D), walls (per wall: position, force along the axis,
//                                  # pressure), stress (Love-Weber sigma_xx..sigma_yz, Pa)
//   vtk_every = 10000              # steps between snapshot_<step>.vtp (0: none; default 0)
//   track = [0, 17]                # particles (0-based, in definition order) whose position,
//                                  # velocity, angular velocity and force go to tracks.csv
//                                  # every timeseries_every steps (default none)
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "poresift/bed/bed.hpp"
#include "poresift/contact/material.hpp"
#include "poresift/dem/particles.hpp"
#include "poresift/dem/simulation.hpp"
#include "poresift/dem/walls.hpp"
#include "poresift/io/input_error.hpp"
#include "poresift/packing/scene_run.hpp"

namespace poresift::io {

// Reads and validates a scene; throws InputError (file, line, what is wrong and allowed). The
// particles come as typed blocks (SceneConfig::blocks, each with its file and line), which
// packing::place_particles places (packing::SceneRun does it first): the reader generates nothing.
// Whatever the geometry decides is checked here (a lattice without sites or with fewer than its
// count); only random insertion out of attempts is refused when placed (packing::PlacementError,
// at the block's line).
packing::SceneConfig read_scene_toml(const std::filesystem::path& path);
// The same from text in memory; `source` names it in messages and anchors relative bed paths.
packing::SceneConfig parse_scene_toml(std::string_view text, const std::filesystem::path& source);

// The simulation of a scene whose blocks are placed (packing::place_particles; std::logic_error
// otherwise). Problems only the engine can see (the time-step guard, a box too small for the
// cutoff) are rethrown as InputError naming the scene file.
dem::Simulation build_simulation(const packing::SceneConfig& scene);

// The scene's particles as a bed (id = index + 1, type = group index + 1, velocities included),
// for final.csv, checkpoints and VTK snapshots.
bed::Bed particles_as_bed(const dem::Particles& particles, const bed::Box& box);

}  // namespace poresift::io
