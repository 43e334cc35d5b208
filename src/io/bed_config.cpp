#include "poresift/io/bed_config.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <optional>
#include <stdexcept>
#include <string>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "poresift/io/bed_file.hpp"
#include "toml_reader.hpp"

namespace poresift::io {
namespace {

// The shared typed reader (toml_reader.hpp: file, line, dotted key and what is allowed in every
// message) plus what the bed recipes need on top: intervals open at either end, written straight
// into the option they set.
class Reader : public detail::TomlReader {
 public:
  using detail::TomlReader::TomlReader;

  // A number in an interval; lo_open / hi_open exclude the end (hi = inf: no upper bound). Absent:
  // `out` keeps its default.
  void number_in(const toml::table& t, const std::string& where, std::string_view key, double& out, double lo, double hi,
                 bool lo_open, bool hi_open) const {
    const auto v = number(t, where, key);
    if (!v) return;
    const bool ok = (lo_open ? *v > lo : *v >= lo) && (hi_open ? *v < hi : *v <= hi);
    if (!ok) {
      const std::string interval = std::isinf(hi) ? fmt::format("{} {:g}", lo_open ? ">" : ">=", lo)
                                                  : fmt::format("in {}{:g}, {:g}{}", lo_open ? '(' : '[', lo, hi, hi_open ? ')' : ']');
      fail(t.get(key), detail::dotted(where, key), fmt::format("must be {} (got {:g})", interval, *v));
    }
    out = *v;
  }
  void positive(const toml::table& t, const std::string& where, std::string_view key, double& out) const {
    number_in(t, where, key, out, 0.0, INFINITY, true, false);
  }
};

void read_distribution(const Reader& rd, const toml::table& root, bed::SizeDistribution& d) {
  const std::string w = "size_distribution";
  const toml::table* t = rd.table(root, "", w);
  if (t == nullptr) return;
  rd.check_keys(*t, w, {"kind", "diameter", "half_width", "small_fraction", "basis", "class_increment", "sigma",
                        "log_sigma", "truncation_sigmas", "table"});
  if (const auto k = rd.choice(*t, w, "kind", {"monodisperse", "uniform", "bidisperse", "normal", "log_normal", "table"}))
    d.kind = static_cast<bed::SizeDistributionKind>(*k);
  if (const auto b = rd.choice(*t, w, "basis", {"volume", "number"})) d.basis = *b == 0 ? bed::FractionBasis::volume : bed::FractionBasis::number;
  rd.positive(*t, w, "diameter", d.diameter_m);
  rd.number_in(*t, w, "half_width", d.half_width, 0.0, 1.0, false, true);
  rd.number_in(*t, w, "small_fraction", d.small_fraction, 0.0, 1.0, false, false);
  rd.positive(*t, w, "class_increment", d.class_increment_over_D);
  rd.positive(*t, w, "sigma", d.sigma_m);
  rd.positive(*t, w, "log_sigma", d.log_sigma);
  rd.positive(*t, w, "truncation_sigmas", d.truncation_sigmas);
  if (const toml::node* n = t->get("table")) {
    const auto* a = n->as_array();
    const std::string msg = "must be an array of [diameter (m, > 0), fraction (>= 0)] pairs";
    if (a == nullptr || a->empty()) rd.fail(n, w + ".table", msg);
    d.table.clear();
    for (const auto& row : *a) {
      const auto* pair = row.as_array();
      if (pair == nullptr || pair->size() != 2 || !(*pair)[0].is_number() || !(*pair)[1].is_number()) rd.fail(&row, w + ".table", msg);
      const double dia = *(*pair)[0].value<double>(), frac = *(*pair)[1].value<double>();
      if (!(dia > 0.0 && std::isfinite(dia)) || !(frac >= 0.0 && std::isfinite(frac))) rd.fail(&row, w + ".table", msg);
      d.table.push_back({dia, frac});
    }
    if (d.kind != bed::SizeDistributionKind::table) rd.fail(n, w + ".table", "only for kind = \"table\"");
  } else if (d.kind == bed::SizeDistributionKind::table) {
    rd.fail(t, w, "kind = \"table\" needs table = [[diameter, fraction], ...]");
  }
  try {
    bed::validate(d);
  } catch (const std::invalid_argument& e) {
    rd.fail(t, w, e.what());
  }
}

void read_material(const Reader& rd, const toml::table& root, contact::Material& m, bool needs_modulus) {
  const std::string w = "material";
  const toml::table* t = rd.table(root, "", w);
  if (t == nullptr) {
    if (needs_modulus) rd.fail(nullptr, w, "required table [material] missing (youngs_modulus is required for compression)");
    return;
  }
  rd.check_keys(*t, w, {"density", "restitution", "friction", "youngs_modulus", "poisson_ratio", "rolling_friction"});
  rd.positive(*t, w, "density", m.density_kg_m3);
  rd.number_in(*t, w, "restitution", m.restitution, 0.0, 1.0, true, false);
  rd.number_in(*t, w, "friction", m.friction, 0.0, INFINITY, false, false);
  if (needs_modulus && t->get("youngs_modulus") == nullptr) rd.fail(t, w + ".youngs_modulus", "required key missing in [material] (Hertz contacts)");
  rd.positive(*t, w, "youngs_modulus", m.youngs_modulus_pa);
  rd.number_in(*t, w, "poisson_ratio", m.poisson_ratio, -1.0, 0.5, true, true);
  rd.number_in(*t, w, "rolling_friction", m.rolling_friction, 0.0, INFINITY, false, false);
}

// The static criteria keys of a table, over the given defaults.
void read_criteria(const Reader& rd, const toml::table& t, const std::string& w, packing::StaticCriteria& c) {
  rd.positive(t, w, "kinetic_energy_ratio", c.kinetic_energy_ratio);
  rd.positive(t, w, "unbalanced_force_ratio", c.unbalanced_force_ratio);
  if (const auto d = rd.number(t, w, "displacement")) c.displacement_over_D = *d;
  if (const auto d = rd.number(t, w, "pressure_tolerance")) c.pressure_tolerance = *d;
  rd.positive(t, w, "check_interval", c.check_interval_s);
  rd.positive(t, w, "max_time", c.max_time_s);
}

void read_fire(const Reader& rd, const toml::table& root, packing::FireOptions& f) {
  const std::string w = "fire";
  const toml::table* t = rd.table(root, "", w);
  if (t == nullptr) return;
  rd.check_keys(*t, w, {"alpha_start", "alpha_decay", "delay_steps"});
  rd.number_in(*t, w, "alpha_start", f.alpha_start, 0.0, 1.0, true, true);
  rd.number_in(*t, w, "alpha_decay", f.alpha_decay, 0.0, 1.0, true, false);
  if (const auto n = rd.integer(*t, w, "delay_steps", 0)) f.delay_steps = static_cast<std::size_t>(*n);
}

packing::Relaxation relaxation(std::size_t index) { return index == 0 ? packing::Relaxation::damped : packing::Relaxation::fire; }

void read_settling(const Reader& rd, const toml::table& root, packing::SettlingOptions& o) {
  const std::string w = "settling";
  const toml::table* t = rd.table(root, "", w);
  if (root.get("compression") != nullptr) rd.fail(root.get("compression"), "compression", "only for protocol = \"compression\"");
  if (t == nullptr) return;
  rd.check_keys(*t, w, {"side", "side_x", "side_y", "gravity", "lattice_gap", "lattice_jitter", "time_step_fraction", "skin", "stage"});
  if (t->get("side") != nullptr && (t->get("side_x") != nullptr || t->get("side_y") != nullptr))
    rd.fail(t->get("side"), w + ".side", "give side, or side_x and side_y, not both");
  double side = o.side_x_over_D;
  rd.positive(*t, w, "side", side);
  o.side_x_over_D = o.side_y_over_D = side;
  rd.positive(*t, w, "side_x", o.side_x_over_D);
  rd.positive(*t, w, "side_y", o.side_y_over_D);
  rd.positive(*t, w, "gravity", o.gravity_m_s2);
  rd.number_in(*t, w, "lattice_gap", o.lattice_gap, 0.0, INFINITY, false, false);
  rd.number_in(*t, w, "lattice_jitter", o.lattice_jitter, 0.0, 1.0, false, false);
  // A fraction for every stage; a stage's own key overrides it.
  std::optional<double> every_stage_fraction;
  if (t->get("time_step_fraction") != nullptr) {
    double f = 0.0;
    rd.number_in(*t, w, "time_step_fraction", f, 0.0, 0.3, true, false);
    every_stage_fraction = f;
    for (packing::SettlingStage& s : o.stages) s.time_step_fraction = f;
  }
  rd.positive(*t, w, "skin", o.skin_over_D);
  if (const toml::node* n = t->get("stage")) {
    const auto* a = n->as_array();
    if (a == nullptr || !a->is_array_of_tables() || a->empty()) rd.fail(n, w + ".stage", "must be an array of tables ([[settling.stage]])");
    const auto defaults = packing::SettlingOptions::default_settling_stages();
    o.stages.clear();
    for (std::size_t i = 0; i < a->size(); ++i) {
      const std::string ws = fmt::format("settling.stage[{}]", i);
      const auto& st = *(*a)[i].as_table();
      rd.check_keys(st, ws, {"stiffness", "relaxation", "kinetic_energy_ratio", "unbalanced_force_ratio", "displacement",
                             "check_interval", "max_time", "time_step_fraction"});
      packing::SettlingStage s = defaults[std::min<std::size_t>(i, 1)];
      if (st.get("stiffness") == nullptr) rd.fail(&st, ws + ".stiffness", "required key missing (linear k_n, N/m)");
      rd.positive(st, ws, "stiffness", s.normal_stiffness_n_m);
      if (const auto r = rd.choice(st, ws, "relaxation", {"damped", "fire"})) s.relaxation = relaxation(*r);
      else s.relaxation = i == 0 ? packing::Relaxation::damped : packing::Relaxation::fire;
      read_criteria(rd, st, ws, s.criteria);
      if (every_stage_fraction) s.time_step_fraction = *every_stage_fraction;
      rd.number_in(st, ws, "time_step_fraction", s.time_step_fraction, 0.0, 0.3, true, false);
      o.stages.push_back(s);
    }
  }
}

void read_compression(const Reader& rd, const toml::table& root, packing::CompressionOptions& o, std::filesystem::path& packing) {
  const std::string w = "compression";
  if (root.get("settling") != nullptr) rd.fail(root.get("settling"), "settling", "only for protocol = \"settling\"");
  const toml::table* t = rd.table(root, "", w);
  if (t == nullptr) rd.fail(nullptr, w, "required table [compression] missing (it needs pressure or target_mean_overlap)");
  rd.check_keys(*t, w, {"packing", "side", "growth_rate", "box_packing_fraction", "jamming_pressure", "pressure", "target_mean_overlap",
                        "overlap_tolerance", "max_overlap_iterations", "relaxation", "time_step_fraction", "servo_crossings",
                        "skin", "kinetic_energy_ratio", "unbalanced_force_ratio", "pressure_tolerance", "check_interval",
                        "max_time"});
  if (const toml::node* n = t->get("packing")) {
    const auto* str = n->as_string();
    if (str == nullptr || str->get().empty()) rd.fail(n, w + ".packing", "must be the path of a bed file (relative to the recipe)");
    packing = str->get();
    if (packing.is_relative()) packing = rd.file().parent_path() / packing;
  }
  rd.positive(*t, w, "side", o.side_over_D);
  rd.positive(*t, w, "growth_rate", o.ls_growth_rate);
  rd.number_in(*t, w, "box_packing_fraction", o.ls_box_packing_fraction, 0.0, 0.74, true, true);
  rd.positive(*t, w, "jamming_pressure", o.ls_jamming_pressure);
  const toml::node* p = t->get("pressure");
  const toml::node* target = t->get("target_mean_overlap");
  if (p != nullptr && target != nullptr) rd.fail(target, w + ".target_mean_overlap", "give pressure or target_mean_overlap, not both");
  if (p == nullptr && target == nullptr) rd.fail(t, w, "the load is missing: give pressure (Pa) or target_mean_overlap (delta/D)");
  rd.positive(*t, w, "pressure", o.pressure_pa);
  if (target != nullptr) {
    o.pressure_pa = 0.0;
    rd.number_in(*t, w, "target_mean_overlap", o.target_mean_overlap, 0.0, 0.134, true, true);
  }
  rd.positive(*t, w, "overlap_tolerance", o.overlap_tolerance);
  if (const auto n = rd.integer(*t, w, "max_overlap_iterations", 1)) o.max_overlap_iterations = static_cast<std::size_t>(*n);
  if (const auto r = rd.choice(*t, w, "relaxation", {"damped", "fire"})) o.relaxation = relaxation(*r);
  rd.number_in(*t, w, "time_step_fraction", o.time_step_fraction, 0.0, 0.3, true, false);
  rd.positive(*t, w, "servo_crossings", o.servo_time_crossings);
  rd.positive(*t, w, "skin", o.skin_over_D);
  read_criteria(rd, *t, w, o.criteria);
}

void read_output(const Reader& rd, const toml::table& root, packing::BedOutput& out) {
  const toml::table* t = rd.table(root, "", "output");
  if (t == nullptr) return;
  rd.check_keys(*t, "output", {"vtk", "throats"});
  out.vtk = rd.boolean(*t, "output", "vtk").value_or(out.vtk);
  out.throats = rd.boolean(*t, "output", "throats").value_or(out.throats);
}

}  // namespace

packing::BedRecipe parse_bed_config(std::string_view text, const std::filesystem::path& source) {
  const toml::table root = detail::parse_toml_text(text, source);
  const Reader rd(source);
  rd.check_keys(root, "", {"bed", "size_distribution", "material", "settling", "compression", "fire", "output"});
  packing::BedRecipe c;
  c.source = source;
  const toml::table* b = rd.table(root, "", "bed");
  if (b == nullptr) rd.fail(nullptr, "bed", "required table [bed] missing (it needs protocol = \"settling\" or \"compression\")");
  rd.check_keys(*b, "bed", {"protocol", "particles", "seed"});
  const auto protocol = rd.choice(*b, "bed", "protocol", {"settling", "compression"});
  if (!protocol) rd.fail(b, "bed.protocol", "required key missing in [bed]; allowed: settling, compression");
  c.protocol = *protocol == 0 ? packing::BedProtocol::settling : packing::BedProtocol::compression;
  const auto particles = rd.integer(*b, "bed", "particles", 2);
  const auto seed = rd.integer(*b, "bed", "seed", 0);

  const toml::table* section = nullptr;
  try {
    if (c.protocol == packing::BedProtocol::settling) {
      auto& o = c.settling;
      if (particles) o.particles = static_cast<std::size_t>(*particles);
      if (seed) o.seed = static_cast<std::uint64_t>(*seed);
      read_distribution(rd, root, o.distribution);
      read_material(rd, root, o.material, false);
      read_settling(rd, root, o);
      read_fire(rd, root, o.fire);
      section = rd.table(root, "", "settling");
      packing::validate(o);
    } else {
      auto& o = c.compression;
      if (particles) o.particles = static_cast<std::size_t>(*particles);
      if (seed) o.seed = static_cast<std::uint64_t>(*seed);
      read_distribution(rd, root, o.distribution);
      read_material(rd, root, o.material, true);
      read_compression(rd, root, o, c.packing);
      read_fire(rd, root, o.fire);
      section = rd.table(root, "", "compression");
      packing::validate(o);
    }
  } catch (const std::invalid_argument& e) {
    // What only the whole recipe shows (a stage's criteria, the box against the sizes).
    rd.fail(section != nullptr ? static_cast<const toml::node*>(section) : b, "", e.what());
  }
  read_output(rd, root, c.output);
  return c;
}

packing::BedRecipe read_bed_config(const std::filesystem::path& path) {
  const detail::FileText file(path);
  return parse_bed_config(file.text(), path);
}

std::optional<bed::Bed> read_recipe_packing(const packing::BedRecipe& recipe) {
  if (recipe.protocol != packing::BedProtocol::compression || recipe.packing.empty()) return std::nullopt;
  return read_bed(recipe.packing);
}

}  // namespace poresift::io
