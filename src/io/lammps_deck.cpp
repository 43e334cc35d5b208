#include "poresift/io/lammps_deck.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <system_error>

#include <fmt/format.h>

#include "poresift/contact/material.hpp"
#include "poresift/dem/particles.hpp"
#include "poresift/io/csv.hpp"
#include "poresift/packing/settling.hpp"

namespace poresift::io {

namespace {

// Tsuji et al., Powder Technol. 71 (1992) 239, as LAMMPS's pair granular evaluates it.
double tsuji_alpha(double e) {
  constexpr double c[] = {1.2728, -4.2783, 11.087, -22.348, 27.467, -18.022, 4.8218};
  double a = 0.0;
  for (int k = 6; k >= 0; --k) a = a * e + c[k];
  return a;
}

// The shortest text that reads back as the same double: LAMMPS gets the numbers poresift uses.
std::string num(double x) { return fmt::format("{}", x); }

std::size_t steps_for(double time_s, double dt_s) {
  return static_cast<std::size_t>(std::max(1.0, std::ceil(time_s / dt_s)));
}

std::string data_file(const packing::LatticeBed& lattice, double density, const packing::BedRecipe& recipe) {
  const bed::Bed& b = lattice.bed;
  const int types = b.type.empty() ? 1 : *std::max_element(b.type.begin(), b.type.end());
  // Room above the top layer: the box's top is shrink-wrapped ("m") anyway, this is its minimum.
  const double z_hi = lattice.top_m + lattice.pitch_m;
  std::string s = fmt::format("LAMMPS data file: the release lattice of {} ({} spheres, seed {}), by poresift bed --export-lammps\n\n",
                              recipe.source.filename().string(), b.size(), recipe.seed());
  s += fmt::format("{} atoms\n{} atom types\n\n", b.size(), types);
  s += fmt::format("{} {} xlo xhi\n{} {} ylo yhi\n{} {} zlo zhi\n\n", num(b.box.lo.x), num(b.box.hi.x), num(b.box.lo.y),
                   num(b.box.hi.y), num(0.0), num(z_hi));
  s += "Atoms # sphere\n\n";
  for (std::size_t i = 0; i < b.size(); ++i)
    s += fmt::format("{} {} {} {} {} {} {}\n", i + 1, b.type[i], num(2.0 * b.radius[i]), num(density),
                     num(b.position[i].x), num(b.position[i].y), num(b.position[i].z));
  return s;
}

// The contact coefficients of a linear stage, for pair_coeff and fix wall/gran alike.
std::string linear_coefficients(const packing::SettlingStage& stage, const contact::Material& m, double tsuji_e) {
  const double kt = (2.0 / 7.0) * stage.normal_stiffness_n_m;
  return fmt::format("hooke {} {} tangential linear_history {} 1.0 {} damping tsuji limit_damping",
                     num(stage.normal_stiffness_n_m), num(tsuji_e), num(kt), num(m.friction));
}

std::string settling_deck(const packing::SettlingOptions& o, const packing::LatticeBed& lattice,
                          const packing::BedRecipe& recipe, const std::filesystem::path& dir) {
  const bed::Bed& b = lattice.bed;
  const double D = b.reference_diameter_m;
  double lifting = 0.0;
  for (double r : b.radius) lifting += dem::sphere_mass(r, o.material.density_kg_m3) * o.gravity_m_s2 * D;
  const double beta = contact::restitution_beta(o.material.restitution);
  const double alpha = -2.0 * beta;
  const double tsuji_e = tsuji_restitution_for_alpha(alpha);
  const double t_fall = std::sqrt(2.0 * lattice.top_m / o.gravity_m_s2);

  std::string s;
  s += fmt::format(
      "# LAMMPS input deck written by `poresift bed --config {} --particles {} --seed {} --export-lammps {}`.\n"
      "# Recipe: {}\n"
      "# Run it in this directory: mpirun -np P lmp -in in.bed (LAMMPS with GRANULAR; checked with\n"
      "# 29 Sep 2021). It reads bed.data (the release lattice poresift's settling starts from) and\n"
      "# writes bed.dump, which poresift throats and poresift percolate --bed read.\n"
      "#\n"
      "# How poresift's model maps onto LAMMPS (docs/beds.md, \"On a cluster with LAMMPS\"):\n"
      "#   linear law: F_n = k_n delta + gamma_n v_n (never attractive: limit_damping), gamma_n =\n"
      "#   -2 beta sqrt(k_n m*) with beta = ln e / sqrt(ln^2 e + pi^2) = {:.6g} (e = {}); LAMMPS's\n"
      "#   damping tsuji is eta_n = alpha(e') sqrt(m* k_n), so e' = {:.9g} is the restitution whose\n"
      "#   Tsuji polynomial gives alpha = -2 beta = {:.9g}: the same dashpot for every pair and size.\n"
      "#   k_t = (2/7) k_n, gamma_t = gamma_n (tangential damping multiplier 1), mu = {}.\n"
      "#   The floor (z = 0) has the same coefficients; m* of a sphere-wall contact is the sphere's\n"
      "#   mass in both codes. Gravity {} m/s^2 along -z; x and y periodic.\n"
      "#   Each stage: poresift's time step and k_n; after a minimum time, run until the kinetic\n"
      "#   energy of the spheres with >= 2 contacts over sum(m g D) (D = {} m) and the unbalanced-\n"
      "#   force ratio <|F_i|> / <|f_c|> are below the stage's limits (fix halt), at most max_time_s.\n"
      "#\n"
      "# Where LAMMPS differs (it cannot express these):\n"
      "#   - a FIRE stage runs as damped dynamics: LAMMPS's min_style fire is an energy minimizer\n"
      "#     that moves positions only (no rotations, no tangential history), not poresift's FIRE\n"
      "#     on top of the contact dynamics; the stopping criteria are the same;\n"
      "#   - the displacement test of poresift's static check (at most {} of the load-bearing\n"
      "#     spheres moving more than its limit in one check interval) is not expressed;\n"
      "#   - the Coulomb limit applies to the total tangential force (spring + dashpot) in LAMMPS,\n"
      "#     to the spring alone in poresift (LIGGGHTS 3.8's rule);\n"
      "#   - <|f_c|> is the pair contacts' total normal force (compute pair/local), poresift's the\n"
      "#     elastic normal force of pair and wall contacts; rattlers (left out of the kinetic\n"
      "#     energy) are spheres with < 2 pair contacts, poresift counts floor contacts too;\n"
      "#   - at a change of stiffness the floor's fix is redefined, so its contacts' tangential\n"
      "#     springs restart from zero (the pairs' springs keep their stretch, as in poresift);\n"
      "#   - a stage that is not static after max_time_s ends the run with an error, as in poresift.\n\n",
      recipe.source.string(), b.size(), o.seed, dir.string(), packing::describe(o), beta, num(o.material.restitution), tsuji_e, alpha,
      num(o.material.friction), num(o.gravity_m_s2), num(D), o.stages.front().criteria.moving_fraction);

  s += fmt::format(
      "units           si\n"
      "atom_style      sphere\n"
      "atom_modify     map array\n"
      "boundary        p p fm\n"
      "# A settled bed fills the lower part of the box only: split the processors in x and y.\n"
      "processors      * * 1\n"
      "comm_modify     vel yes\n"
      "read_data       bed.data\n"
      "neighbor        {} bin\n"
      "neigh_modify    delay 0\n"
      "pair_style      granular\n"
      "pair_coeff      * * {}\n"
      "fix             gravity all gravity {} vector 0 0 -1\n"
      "fix             integrate all nve/sphere\n\n",
      num(o.skin_over_D * D), linear_coefficients(o.stages.front(), o.material, tsuji_e), num(o.gravity_m_s2));

  s += fmt::format(
      "# The static check's measures (evaluated on thermo and halt steps only).\n"
      "compute         contacts all contact/atom\n"
      "compute         ke_atom all ke/atom\n"
      "compute         rot_atom all erotate/sphere/atom\n"
      "variable        skeleton_ke_atom atom (c_ke_atom+c_rot_atom)*(c_contacts>=2)\n"
      "compute         skeleton_ke all reduce sum v_skeleton_ke_atom\n"
      "variable        force_atom atom sqrt(fx*fx+fy*fy+fz*fz)\n"
      "compute         unbalanced all reduce ave v_force_atom\n"
      "compute         pair_force all pair/local force\n"
      "compute         pair_force_sum all reduce sum c_pair_force\n"
      "compute         contact_sum all reduce sum c_contacts\n"
      "variable        lifting_energy equal {}\n"
      "variable        ke_ratio equal c_skeleton_ke/v_lifting_energy\n"
      "# Without a contact (free fall) the ratio is ~1e300 (poresift: +inf); LAMMPS refuses to divide by 0.\n"
      "variable        mean_contact_force equal c_pair_force_sum/(0.5*c_contact_sum+(c_contact_sum==0))\n"
      "variable        ufr equal c_unbalanced/(v_mean_contact_force+1e-300)\n"
      "thermo_style    custom step time ke v_ke_ratio v_ufr c_contact_sum\n"
      "thermo_modify   lost error norm no\n\n",
      num(lifting));

  for (std::size_t k = 0; k < o.stages.size(); ++k) {
    const packing::SettlingStage& st = o.stages[k];
    const double dt = packing::settling_time_step(o, st);
    const std::size_t check = steps_for(st.criteria.check_interval_s, dt);
    const std::size_t max_steps = ((steps_for(st.criteria.max_time_s, dt) + check - 1) / check) * check;
    const std::size_t n = k + 1;
    s += fmt::format("# Stage {}: {} k_n = {} N/m ({} in poresift{}); dt = {} s (fraction {} of the smallest pair's\n"
                     "# linear contact time); static: KE ratio < {}, unbalanced-force ratio < {}, checked every {} s.\n",
                     n, k == 0 ? "settle," : "stiffen,", num(st.normal_stiffness_n_m), packing::name(st.relaxation),
                     st.relaxation == packing::Relaxation::fire ? "; damped dynamics here" : "", num(dt),
                     num(st.time_step_fraction), num(st.criteria.kinetic_energy_ratio),
                     num(st.criteria.unbalanced_force_ratio), num(st.criteria.check_interval_s));
    if (k > 0) {
      s += "unfix           floor\n";
      s += fmt::format("pair_coeff      * * {}\n", linear_coefficients(st, o.material, tsuji_e));
    }
    s += fmt::format("fix             floor all wall/gran granular {} zplane 0.0 NULL\n",
                     linear_coefficients(st, o.material, tsuji_e));
    s += fmt::format("timestep        {}\nthermo          {}\n", num(dt), check);
    if (k == 0) {
      // poresift checks the first stage only after the lattice's top could have fallen to the floor.
      s += fmt::format("# The fall of the lattice's top (sqrt(2 H / g) = {:.4g} s) before the first check.\n", t_fall);
      s += fmt::format("run             {}\n", ((steps_for(t_fall, dt) + check - 1) / check) * check);
    }
    s += fmt::format("variable        static_{} equal (v_ke_ratio<{})&&(v_ufr<{})\n", n, num(st.criteria.kinetic_energy_ratio),
                     num(st.criteria.unbalanced_force_ratio));
    s += fmt::format("fix             halt_{} all halt {} v_static_{} == 1 error continue\n", n, check, n);
    s += fmt::format("run             {}\n", max_steps);
    s += fmt::format("unfix           halt_{}\n", n);
    s += fmt::format("if \"${{static_{}}} == 0\" then \"print 'poresift: stage {} is not static after max_time_s = {} s'\" "
                     "\"quit 1\"\n",
                     n, n, num(st.criteria.max_time_s));
    s += fmt::format("print           \"poresift: stage {} static at step $(step), KE ratio ${{ke_ratio}}, unbalanced-force ratio ${{ufr}}\"\n\n",
                     n);
  }
  s += "# The frozen bed: positions and radii, box bounds pp pp fm, SI units (io::read_bed); every digit,\n"
       "# since the contacts overlap by ~1e-5 D, below the default format's 6 significant digits.\n"
       "write_dump      all custom bed.dump id type x y z radius modify sort id units yes format float %.17g\n";
  return s;
}

}  // namespace

double tsuji_restitution_for_alpha(double alpha) {
  double lo = 0.0, hi = 1.0;  // alpha(lo) >= alpha >= alpha(hi)
  if (!(alpha < tsuji_alpha(0.0))) return 0.0;
  if (!(alpha > tsuji_alpha(1.0))) return 1.0;
  for (int i = 0; i < 200 && hi - lo > 1e-16; ++i) {
    const double mid = 0.5 * (lo + hi);
    (tsuji_alpha(mid) > alpha ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

LammpsDeckFiles write_lammps_deck(const std::filesystem::path& dir, const packing::BedRecipe& recipe_in,
                                  std::size_t particles) {
  packing::BedRecipe recipe = recipe_in;
  if (recipe.protocol != packing::BedProtocol::settling)
    throw std::invalid_argument(
        "--export-lammps: only settling recipes can be exported; LAMMPS has no servo-controlled wall like the "
        "compression protocol's (docs/beds.md, \"On a cluster with LAMMPS\")");
  if (particles != recipe.particles()) packing::set_particles(recipe, particles);
  const packing::SettlingOptions& o = recipe.settling;
  const packing::LatticeBed lattice = packing::settling_release(o);  // validates the options

  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot create directory '{}': {}", dir.string(), ec.message()));
  LammpsDeckFiles files{dir / "in.bed", dir / "bed.data", dir / "bed.dump"};
  write_file_atomically(files.data, data_file(lattice, o.material.density_kg_m3, recipe));
  write_file_atomically(files.deck, settling_deck(o, lattice, recipe, dir));
  return files;
}

}  // namespace poresift::io
