#include "poresift/io/lammps_deck.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <system_error>

#include <fmt/format.h>

#include "poresift/contact/hertz.hpp"
#include "poresift/contact/hertz_mindlin.hpp"
#include "poresift/contact/material.hpp"
#include "poresift/dem/particles.hpp"
#include "poresift/io/bed_config.hpp"
#include "poresift/io/csv.hpp"
#include "poresift/packing/compression.hpp"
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

// LAMMPS's atom types start at 1, poresift's at 0 or 1 (an LS packing's are 0): shifted by one
// when there is a type 0.
int lammps_type_offset(const bed::Bed& b) {
  if (b.type.empty()) return 0;
  const int lowest = *std::min_element(b.type.begin(), b.type.end());
  return lowest < 1 ? 1 - lowest : 0;
}
int lammps_type(const bed::Bed& b, std::size_t i) { return b.type.empty() ? 1 : b.type[i] + lammps_type_offset(b); }
int lammps_type_count(const bed::Bed& b) {
  return b.type.empty() ? 1 : *std::max_element(b.type.begin(), b.type.end()) + lammps_type_offset(b);
}

// The spheres of `b` in a box [z_lo, z_hi] in z (x and y: the bed's periodic box); `what` names them.
std::string data_file(const bed::Bed& b, double z_lo, double z_hi, double density, const std::string& what,
                      const packing::BedRecipe& recipe) {
  const int types = lammps_type_count(b);
  std::string s = fmt::format("LAMMPS data file: {} of {} ({} spheres, seed {}), by poresift bed --export-lammps\n\n", what,
                              recipe.source.filename().string(), b.size(), recipe.seed());
  s += fmt::format("{} atoms\n{} atom types\n\n", b.size(), types);
  s += fmt::format("{} {} xlo xhi\n{} {} ylo yhi\n{} {} zlo zhi\n\n", num(b.box.lo.x), num(b.box.hi.x), num(b.box.lo.y),
                   num(b.box.hi.y), num(z_lo), num(z_hi));
  s += "Atoms # sphere\n\n";
  for (std::size_t i = 0; i < b.size(); ++i)
    s += fmt::format("{} {} {} {} {} {} {}\n", i + 1, lammps_type(b, i), num(2.0 * b.radius[i]), num(density),
                     num(b.position[i].x), num(b.position[i].y), num(b.position[i].z));
  return s;
}

// The static check's measures over `group`: the kinetic energy of the spheres with >= 2 pair
// contacts (c_skeleton_ke) and the unbalanced-force ratio <|F_i|> / <|f_c|> (v_ufr).
std::string static_measures(const std::string& g) {
  return fmt::format(
      "# The static check's measures (evaluated on thermo and halt steps only).\n"
      "compute         contacts {0} contact/atom\n"
      "compute         ke_atom {0} ke/atom\n"
      "compute         rot_atom {0} erotate/sphere/atom\n"
      "variable        skeleton_ke_atom atom (c_ke_atom+c_rot_atom)*(c_contacts>=2)\n"
      "compute         skeleton_ke {0} reduce sum v_skeleton_ke_atom\n"
      "variable        force_atom atom sqrt(fx*fx+fy*fy+fz*fz)\n"
      "compute         unbalanced {0} reduce ave v_force_atom\n"
      "compute         pair_force {0} pair/local force\n"
      "compute         pair_force_sum {0} reduce sum c_pair_force\n"
      "compute         contact_sum {0} reduce sum c_contacts\n"
      "# Without a contact (free fall) the ratio is ~1e300 (poresift: +inf); LAMMPS refuses to divide by 0.\n"
      "variable        mean_contact_force equal c_pair_force_sum/(0.5*c_contact_sum+(c_contact_sum==0))\n"
      "variable        ufr equal c_unbalanced/(v_mean_contact_force+1e-300)\n",
      g);
}

// Stage n's run: until `condition` holds (checked every `check` steps), at most max_steps; not
// static then ends the run with an error, as poresift does. `also` is printed with the result.
std::string halted_run(std::size_t n, const std::string& condition, std::size_t check, std::size_t max_steps,
                       double max_time_s, const std::string& also) {
  std::string s;
  s += fmt::format("variable        static_{} equal {}\n", n, condition);
  s += fmt::format("fix             halt_{} all halt {} v_static_{} == 1 error continue\n", n, check, n);
  s += fmt::format("run             {}\n", max_steps);
  s += fmt::format("unfix           halt_{}\n", n);
  s += fmt::format("if \"${{static_{}}} == 0\" then \"print 'poresift: stage {} is not static after max_time_s = {} s'\" "
                   "\"quit 1\"\n",
                   n, n, num(max_time_s));
  s += fmt::format("print           \"poresift: stage {} static at step $(step), KE ratio ${{ke_ratio}}, unbalanced-force ratio ${{ufr}}{}\"\n\n",
                   n, also);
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

  s += static_measures("all");
  s += fmt::format(
      "variable        lifting_energy equal {}\n"
      "variable        ke_ratio equal c_skeleton_ke/v_lifting_energy\n"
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
    s += halted_run(n, fmt::format("(v_ke_ratio<{})&&(v_ufr<{})", num(st.criteria.kinetic_energy_ratio),
                                   num(st.criteria.unbalanced_force_ratio)),
                    check, max_steps, st.criteria.max_time_s, "");
  }
  s += "# The frozen bed: positions and radii, box bounds pp pp fm, SI units (io::read_bed); every digit,\n"
       "# since the contacts overlap by ~1e-5 D, below the default format's 6 significant digits.\n"
       "write_dump      all custom bed.dump id type x y z radius modify sort id units yes format float %.17g\n";
  return s;
}

// The Hertz-Mindlin coefficients of a contact with spheres of material m: `modulus` is what
// hertz/material is given (E for pairs; the wall fixes need another value, see compression_deck).
std::string hertz_mindlin_coefficients(double modulus, const contact::Material& m, double tsuji_e) {
  const contact::ElasticMaterial el = contact::elastic(m);
  const double e_star = contact::effective_modulus(el, el);
  const double g_star = contact::effective_shear_modulus(el, el);
  return fmt::format("hertz/material {} {} {} tangential mindlin {} {} {} damping tsuji limit_damping", num(modulus),
                     num(tsuji_e), num(m.poisson_ratio), num(8.0 * g_star), num(2.0 * std::sqrt(g_star / e_star)),
                     num(m.friction));
}

std::string compression_deck(const packing::CompressionOptions& o, const packing::CompressionStart& st,
                             const packing::BedRecipe& recipe, const std::filesystem::path& dir, bool packing_file) {
  const bed::Bed& b = st.bed;
  const contact::Material& m = o.material;
  const double D = bed::reference_diameter(o.distribution);  // compress_bed's, a packing file's too
  const contact::ElasticMaterial el = contact::elastic(m);
  const double e_star = contact::effective_modulus(el, el);
  const double beta = contact::restitution_beta(m.restitution);
  const double alpha = -std::sqrt(5.0) * beta;
  const double tsuji_e = tsuji_restitution_for_alpha(alpha);
  // LAMMPS 2021's wall fixes take E* = E / (2 (1 - nu)) for hertz/material (measured: a sphere
  // pressed on fix wall/gran and on fix wall/gran/region by 10 N overlaps as that E* predicts, to
  // 10 digits), poresift's sphere-wall E* is E / (2 (1 - nu^2)): E / (1 + nu) gives it.
  const double wall_modulus = m.youngs_modulus_pa / (1.0 + m.poisson_ratio);
  const double dt = st.time_step_s;
  const packing::StaticCriteria& c = o.criteria;
  const std::size_t check = steps_for(c.check_interval_s, dt);
  const std::size_t max_steps = ((steps_for(c.max_time_s, dt) + check - 1) / check) * check;
  const double load = st.pressure_pa * st.area_m2;
  const double vmax = st.servo.max_speed_m_s;
  const int types = lammps_type_count(b);
  const std::size_t lid_id = b.size() + 1;
  const double x_mid = 0.5 * (b.box.lo.x + b.box.hi.x), y_mid = 0.5 * (b.box.lo.y + b.box.hi.y);
  // E_el >= (2/5) sum_c f_c delta(<f>) for equal spheres (f delta(f) ~ f^(5/3) is convex: Jensen).
  const double hertz_k = 4.0 * e_star * std::sqrt(0.25 * D) / 3.0;

  std::string s;
  s += fmt::format(
      "# LAMMPS input deck written by `poresift bed --config {} --particles {} --seed {} --export-lammps {}`.\n"
      "# Recipe: {}\n"
      "# Run it in this directory: mpirun -np P lmp -in in.bed (LAMMPS with GRANULAR; checked with\n"
      "# 29 Sep 2021). It reads bed.data ({}, pre-compressed affinely by eps = {:.6g} above the floor, as\n"
      "# poresift's compression starts) and writes bed.dump, which poresift throats and percolate --bed read.\n"
      "#\n"
      "# How poresift's model maps onto LAMMPS (docs/beds.md, \"On a cluster with LAMMPS\"):\n"
      "#   Hertz-Mindlin (E = {} Pa, nu = {}, mu = {}; no gravity): k_n = (4/3) E* a, k_t = 8 G* a, a =\n"
      "#   sqrt(r* delta), E* = E / (2 (1 - nu^2)), 1/G* = 4 (2 - nu)(1 + nu) / E: hertz/material E with\n"
      "#   mindlin k_t = 8 G* = {} Pa. Dashpots: poresift gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*), S_n =\n"
      "#   2 E* a = (3/2) k_n, beta = ln e / sqrt(ln^2 e + pi^2) = {:.6g} (e = {}); LAMMPS's damping tsuji is\n"
      "#   eta_n = alpha(e') sqrt(m* k_n), so alpha = -sqrt(5) beta = {:.9g}, e' = {:.9g}; gamma_t / gamma_n =\n"
      "#   sqrt(S_t / S_n) = 2 sqrt(G*/E*), the tangential damping multiplier. F_n >= 0: limit_damping.\n"
      "#   Walls: the same material, m* = the sphere's mass in both codes; hertz/material is given\n"
      "#   E / (1 + nu) = {} Pa there, since LAMMPS's wall fixes take E* = E' / (2 (1 - nu)).\n"
      "#   Floor: fix wall/gran zplane at z = {}. Lid: a region plane under fix wall/gran/region, whose\n"
      "#   height is atom {}'s (a point with no pair interactions), moved by fix move at poresift's servo\n"
      "#   velocity v = clamp(G (P A - F), +-v_max) downwards, G = {} m/(s N), P A = {} N, v_max = {} m/s,\n"
      "#   F the lid's contact force (the contacts array of fix wall/gran/region). x and y periodic.\n"
      "#   Time step {} s (poresift's: fraction {} of the Hertz contact time of two of the smallest\n"
      "#   spheres at 5 x the estimated mean overlap {:.4g} D).\n"
      "#   Static, checked every {} s, at most max_time_s = {} s: KE of the spheres with >= 2 pair contacts\n"
      "#   over the elastic energy < {}, unbalanced-force ratio < {}, |lid pressure / P - 1| < {}.\n"
      "#\n"
      "# Where LAMMPS differs (it cannot express these):\n"
      "#   - the elastic energy: pair granular does not compute it and compute pair/local cannot raise delta\n"
      "#     to 5/2; the deck divides by a lower bound instead, (2/5) sum_c f_c delta(<f>), delta(f) the\n"
      "#     Hertz overlap of two spheres of D = {} m (exact for equal spheres: f delta(f) ~ f^(5/3) is\n"
      "#     convex, Jensen), pair contacts only (poresift counts the walls' too): a stricter test;\n"
      "#   - FIRE relaxation runs as damped dynamics (the dashpots alone): LAMMPS's min_style fire is a\n"
      "#     minimizer of positions only, without rotations or tangential history;\n"
      "#   - the Coulomb limit applies to the total tangential force (spring + dashpot) in LAMMPS, to the\n"
      "#     spring alone in poresift (LIGGGHTS 3.8's rule);\n"
      "#   - <|f_c|> is the pair contacts' total normal force (compute pair/local), poresift's the elastic\n"
      "#     normal force of pair and wall contacts; rattlers are spheres with < 2 pair contacts;\n"
      "#   - a target mean overlap (the pressure search) is not exported: give the pressure it found.\n\n",
      recipe.source.string(), b.size(), o.seed, dir.string(), packing::describe(o),
      packing_file ? "the recipe's packing file" : "the Lubachevsky-Stillinger packing poresift grows from the seed",
      st.strain, num(m.youngs_modulus_pa), num(m.poisson_ratio), num(m.friction),
      num(8.0 * contact::effective_shear_modulus(el, el)), beta, num(m.restitution), alpha, tsuji_e, num(wall_modulus),
      num(st.floor_z_m), lid_id, num(st.servo.gain_m_s_n), num(load), num(vmax), num(dt), num(o.time_step_fraction),
      st.mean_overlap_estimate, num(c.check_interval_s), num(c.max_time_s), num(c.kinetic_energy_ratio),
      num(c.unbalanced_force_ratio), num(c.pressure_tolerance), num(D));

  s += fmt::format(
      "units           si\n"
      "atom_style      sphere\n"
      "atom_modify     map array\n"
      "boundary        p p fm\n"
      "comm_modify     vel yes\n"
      "read_data       bed.data extra/atom/types 1\n"
      "# The lid's height: a point atom that only fix move touches.\n"
      "create_atoms    {0} single {1} {2} {3} units box\n"
      "set             type {0} diameter {4}\n"
      "set             type {0} density {5}\n"
      "group           lid_atom type {0}\n"
      "group           bed subtract all lid_atom\n"
      "neighbor        {6} bin\n"
      "neigh_modify    delay 0 exclude group lid_atom all\n"
      "pair_style      granular\n"
      "pair_coeff      * * {7}\n"
      "fix             floor bed wall/gran granular {8} zplane {9} NULL\n"
      "variable        lid_z equal z[{10}]\n"
      "variable        lid_dz equal v_lid_z-{3}\n"
      "region          lid_plane plane {1} {2} {3} 0 0 -1 side in move NULL NULL v_lid_dz units box\n"
      "fix             lid bed wall/gran/region granular {8} region lid_plane contacts\n"
      "compute         lid_fz bed reduce sum f_lid[4]\n"
      "variable        lid_force equal -c_lid_fz\n"
      "variable        lid_pressure equal v_lid_force/{11}\n"
      "# The servo (poresift dem::servo_velocity): the inward speed G (P A - F), clamped to v_max.\n"
      "variable        lid_u equal {12}*({13}-v_lid_force)\n"
      "variable        lid_vz equal -(v_lid_u*(abs(v_lid_u)<={14})+{14}*(v_lid_u>{14})-{14}*(v_lid_u<-{14}))\n"
      "fix             lid_motion lid_atom move variable NULL NULL NULL NULL NULL v_lid_vz\n"
      "fix             integrate bed nve/sphere\n\n",
      types + 1, num(x_mid), num(y_mid), num(st.lid_z_m), num(1e-3 * D), num(m.density_kg_m3), num(o.skin_over_D * D),
      hertz_mindlin_coefficients(m.youngs_modulus_pa, m, tsuji_e), hertz_mindlin_coefficients(wall_modulus, m, tsuji_e),
      num(st.floor_z_m), lid_id, num(st.area_m2), num(st.servo.gain_m_s_n), num(load), num(vmax));

  s += static_measures("bed");
  s += fmt::format(
      "variable        elastic_bound equal 0.4*c_pair_force_sum*(v_mean_contact_force/{})^(2/3)\n"
      "variable        ke_ratio equal c_skeleton_ke/(v_elastic_bound+1e-300)\n"
      "thermo_style    custom step time v_ke_ratio v_ufr v_lid_pressure v_lid_z c_contact_sum\n"
      "thermo_modify   lost error norm no\n\n",
      num(hertz_k));
  s += fmt::format("# Stage 1: compress to P = {} Pa and relax ({} in poresift{}).\n", num(st.pressure_pa),
                   packing::name(o.relaxation), o.relaxation == packing::Relaxation::fire ? "; damped dynamics here" : "");
  s += fmt::format("timestep        {}\nthermo          {}\n", num(dt), check);
  s += halted_run(1,
                  fmt::format("(v_ke_ratio<{})&&(v_ufr<{})&&(abs(v_lid_pressure/{}-1)<{})", num(c.kinetic_energy_ratio),
                              num(c.unbalanced_force_ratio), num(st.pressure_pa), num(c.pressure_tolerance)),
                  check, max_steps, c.max_time_s, ", lid pressure ${lid_pressure} Pa at z = ${lid_z} m");
  s += "# The bed (the lid's point left out): positions and radii, box bounds pp pp fm, SI units\n"
       "# (io::read_bed); every digit, since the contacts overlap by ~1e-4 D.\n"
       "write_dump      bed custom bed.dump id type x y z radius modify sort id units yes format float %.17g\n";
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
  if (particles != recipe.particles()) packing::set_particles(recipe, particles);
  LammpsDeckFiles files{dir / "in.bed", dir / "bed.data", dir / "bed.dump"};
  std::string data, deck;
  if (recipe.protocol == packing::BedProtocol::settling) {
    const packing::SettlingOptions& o = recipe.settling;
    const packing::LatticeBed lattice = packing::settling_release(o);  // validates the options
    // Room above the top layer: the box's top is shrink-wrapped ("m") anyway, this is its minimum.
    data = data_file(lattice.bed, 0.0, lattice.top_m + lattice.pitch_m, o.material.density_kg_m3, "the release lattice",
                     recipe);
    deck = settling_deck(o, lattice, recipe, dir);
  } else {
    const packing::CompressionOptions& o = recipe.compression;
    packing::validate(o);
    if (o.target_mean_overlap > 0.0)
      throw std::invalid_argument(
          "--export-lammps: a compression recipe with target_mean_overlap needs poresift's pressure search, which the "
          "deck does not carry out; give the pressure it found (compression.pressure; poresift bed's summary.json "
          "'pressure') instead");
    const std::optional<bed::Bed> file = read_recipe_packing(recipe);
    if (file && file->size() != o.particles)
      throw std::invalid_argument(fmt::format("the packing has {} spheres, the recipe {}", file->size(), o.particles));
    const packing::CompressionStart st =
        packing::compression_start(o, file ? *file : packing::grow_compression_packing(o));
    // The box's top is shrink-wrapped ("m"); its minimum must hold the lid's point at lid_z.
    data = data_file(st.bed, st.floor_z_m, st.lid_z_m + 0.1 * bed::reference_diameter(o.distribution), o.material.density_kg_m3,
                     file ? "the packing file, pre-compressed," : "the LS packing, pre-compressed,", recipe);
    deck = compression_deck(o, st, recipe, dir, file.has_value());
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot create directory '{}': {}", dir.string(), ec.message()));
  write_file_atomically(files.data, data);
  write_file_atomically(files.deck, deck);
  return files;
}

}  // namespace poresift::io
