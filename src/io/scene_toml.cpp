#include "poresift/io/scene_toml.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <span>
#include <unordered_map>
#include <utility>
#include <variant>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "poresift/io/bed_file.hpp"
#include "toml_reader.hpp"

namespace poresift::io {

using packing::SceneConfig;
using packing::SeriesQuantity;

namespace {

// The shared readers (toml_reader.hpp) and what scenes add: a table given as a node, required
// positive numbers and choices with a default, and 3-vectors.
class Reader : public detail::TomlReader {
 public:
  using detail::TomlReader::TomlReader;
  using detail::TomlReader::table;

  const toml::table& table(const toml::node& n, const std::string& key) const {
    const auto* t = n.as_table();
    if (t == nullptr) fail(&n, key, "must be a table");
    return *t;
  }

  double positive(const toml::table& t, const std::string& where, std::string_view key) const {
    const double v = required_number(t, where, key);
    if (!(v > 0.0)) fail(t.get(key), detail::dotted(where, key), fmt::format("must be > 0 (got {:g})", v));
    return v;
  }

  // One of `allowed`; returns its index (the fallback when absent, else it is required).
  std::size_t choice(const toml::table& t, const std::string& where, std::string_view key,
                     std::initializer_list<std::string_view> allowed, std::optional<std::size_t> fallback) const {
    return choice(t, where, key, detail::as_span(allowed), fallback);
  }
  std::size_t choice(const toml::table& t, const std::string& where, std::string_view key,
                     std::span<const std::string_view> allowed, std::optional<std::size_t> fallback) const {
    if (t.get(key) == nullptr) {
      if (fallback) return *fallback;
      missing(t, where, key);
    }
    return *detail::TomlReader::choice(t, where, key, allowed);
  }

  std::optional<Vec3> vec3(const toml::table& t, const std::string& where, std::string_view key) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) return std::nullopt;
    const auto* a = n->as_array();
    if (a == nullptr || a->size() != 3) fail(n, detail::dotted(where, key), "must be an array of 3 finite numbers [x, y, z]");
    double c[3];
    for (std::size_t i = 0; i < 3; ++i) {
      const auto v = (*a)[i].is_number() ? (*a)[i].value<double>() : std::nullopt;
      if (!v || !std::isfinite(*v)) fail(n, detail::dotted(where, key), "must be an array of 3 finite numbers [x, y, z]");
      c[i] = *v;
    }
    return Vec3{c[0], c[1], c[2]};
  }
  Vec3 required_vec3(const toml::table& t, const std::string& where, std::string_view key) const {
    const auto v = vec3(t, where, key);
    if (!v) missing(t, where, key);
    return *v;
  }
};

struct Names {
  std::vector<std::string> materials;
  std::vector<std::string> groups;
};

std::uint32_t lookup(const Reader& rd, const toml::table& t, const std::string& where, std::string_view key,
                     const std::vector<std::string>& names, std::string_view kind, bool required) {
  const auto s = rd.string(t, where, key);
  if (!s) {
    if (required) rd.missing(t, where, key);
    return 0;
  }
  const auto it = std::find(names.begin(), names.end(), *s);
  if (it == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    rd.fail(t.get(key), detail::dotted(where, key), fmt::format("no {} named '{}'; defined: {}", kind, *s, list));
  }
  return static_cast<std::uint32_t>(it - names.begin());
}

void read_box(const Reader& rd, const toml::table& root, SceneConfig& s) {
  const toml::node* n = root.get("box");
  if (n == nullptr) rd.fail(nullptr, "box", "required table [box] missing");
  const auto& t = rd.table(*n, "box");
  rd.check_keys(t, "box", {"lo", "hi", "periodic"});
  s.box.lo = rd.required_vec3(t, "box", "lo");
  s.box.hi = rd.required_vec3(t, "box", "hi");
  for (int a = 0; a < 3; ++a)
    if (!(bed::coordinate(s.box.hi, a) > bed::coordinate(s.box.lo, a)))
      rd.fail(t.get("hi"), "box.hi", "must exceed box.lo on every axis");
  const std::string p = rd.string(t, "box", "periodic").value_or("none");
  s.box.periodic = {false, false, false};
  if (p != "none") {
    for (char c : p) {
      if (c < 'x' || c > 'z' || s.box.periodic[static_cast<std::size_t>(c - 'x')] || p.empty())
        rd.fail(t.get("periodic"), "box.periodic", fmt::format("'{}' is not a set of axes; allowed: a combination of x, y, z, or \"none\"", p));
      s.box.periodic[static_cast<std::size_t>(c - 'x')] = true;
    }
    if (p.empty()) rd.fail(t.get("periodic"), "box.periodic", "empty; allowed: a combination of x, y, z, or \"none\"");
  }
}

void read_materials(const Reader& rd, const toml::table& root, SceneConfig& s) {
  const toml::node* n = root.get("materials");
  if (n == nullptr) rd.fail(nullptr, "materials", "no [materials.NAME] table; at least one material is required");
  const auto& t = rd.table(*n, "materials");
  for (auto&& [k, v] : t) {
    const std::string where = "materials." + std::string(k.str());
    const auto& m = rd.table(v, where);
    rd.check_keys(m, where, {"youngs_modulus", "poisson_ratio", "restitution", "friction", "density", "rolling_friction"});
    contact::Material mat{rd.required_number(m, where, "youngs_modulus"), rd.required_number(m, where, "poisson_ratio"),
                          rd.required_number(m, where, "restitution"), rd.required_number(m, where, "friction"),
                          rd.required_number(m, where, "density"), rd.number(m, where, "rolling_friction").value_or(0.0)};
    if (const std::string problem = contact::validate_material(mat); !problem.empty()) rd.fail(&m, where, problem);
    s.material_names.emplace_back(k.str());
    s.materials.push_back(mat);
  }
  if (s.materials.empty()) rd.fail(n, "materials", "no [materials.NAME] table; at least one material is required");
}

void read_groups(const Reader& rd, const toml::table& root, SceneConfig& s, Names& names) {
  names.groups = {"all"};
  const toml::node* n = root.get("groups");
  if (n == nullptr) return;
  const auto& t = rd.table(*n, "groups");
  // Two passes: first every group, so that `exclude` may name a group defined later.
  for (auto&& [k, v] : t) {
    const std::string where = "groups." + std::string(k.str());
    const auto& g = rd.table(v, where);
    rd.check_keys(g, where, {"frozen", "exclude"});
    const bool frozen = rd.boolean(g, where, "frozen").value_or(false);
    if (k.str() == "all") {
      if (frozen) rd.fail(&g, where, "the default group 'all' cannot be frozen; define a group of your own");
      continue;
    }
    s.particles.groups.add({std::string(k.str()), frozen});
    names.groups.emplace_back(k.str());
  }
  for (auto&& [k, v] : t) {
    const std::string where = "groups." + std::string(k.str());
    const auto& g = *v.as_table();
    const toml::node* ex = g.get("exclude");
    if (ex == nullptr) continue;
    const auto* a = ex->as_array();
    if (a == nullptr) rd.fail(ex, where + ".exclude", "must be an array of group names");
    const auto self = static_cast<std::uint32_t>(std::find(names.groups.begin(), names.groups.end(), k.str()) - names.groups.begin());
    for (const auto& e : *a) {
      const auto* name = e.as_string();
      if (name == nullptr) rd.fail(ex, where + ".exclude", "must be an array of group names");
      const auto it = std::find(names.groups.begin(), names.groups.end(), name->get());
      if (it == names.groups.end()) rd.fail(ex, where + ".exclude", fmt::format("no group named '{}'", name->get()));
      s.particles.groups.exclude(self, static_cast<std::uint32_t>(it - names.groups.begin()));
    }
  }
}

void read_walls(const Reader& rd, const toml::table& root, SceneConfig& s, const Names& names) {
  const toml::node* n = root.get("walls");
  if (n == nullptr) return;
  const auto* a = n->as_array();
  if (a == nullptr || !a->is_array_of_tables()) rd.fail(n, "walls", "must be an array of tables ([[walls]])");
  for (std::size_t i = 0; i < a->size(); ++i) {
    const std::string where = fmt::format("walls[{}]", i);
    const auto& t = *(*a)[i].as_table();
    rd.check_keys(t, where, {"axis", "side", "position", "material", "motion", "velocity", "pressure", "gain", "max_speed", "area"});
    dem::Wall w;
    w.axis = static_cast<int>(rd.choice(t, where, "axis", {"x", "y", "z"}, std::nullopt));
    w.normal_positive = rd.choice(t, where, "side", {"lo", "hi"}, std::nullopt) == 0;
    w.position_m = rd.required_number(t, where, "position");
    w.material = lookup(rd, t, where, "material", names.materials, "material", true);
    const std::size_t motion = rd.choice(t, where, "motion", {"fixed", "velocity", "servo"}, 0);
    const auto forbid = [&](std::initializer_list<std::string_view> keys, std::string_view why) {
      for (auto k : keys)
        if (t.get(k) != nullptr) rd.fail(t.get(k), detail::dotted(where, k), std::string(why));
    };
    if (motion == 0) {
      w.motion = dem::WallMotion::fixed;
      forbid({"velocity", "pressure", "gain", "max_speed", "area"}, "only for motion = \"velocity\" or \"servo\"");
    } else if (motion == 1) {
      w.motion = dem::WallMotion::constant_velocity;
      w.velocity_m_s = rd.required_number(t, where, "velocity");
      forbid({"pressure", "gain", "max_speed", "area"}, "only for motion = \"servo\"");
    } else {
      w.motion = dem::WallMotion::servo;
      forbid({"velocity"}, "only for motion = \"velocity\"");
      w.servo.target_pressure_pa = rd.positive(t, where, "pressure");
      w.servo.gain_m_s_n = rd.positive(t, where, "gain");
      w.servo.max_speed_m_s = rd.positive(t, where, "max_speed");
      w.servo.area_m2 = rd.number(t, where, "area").value_or(0.0);
    }
    if (const std::string problem = dem::validate_wall(w, s.box, s.materials.size()); !problem.empty())
      rd.fail(&t, where, problem);
    s.walls.push_back(w);
  }
}

// The common keys of a particle block: material (required), group, velocity, angular_velocity.
packing::BlockProperties read_common(const Reader& rd, const toml::table& t, const std::string& where, const Names& names) {
  packing::BlockProperties c;
  c.material = lookup(rd, t, where, "material", names.materials, "material", true);
  c.group = lookup(rd, t, where, "group", names.groups, "group", false);
  c.velocity_m_s = rd.vec3(t, where, "velocity").value_or(Vec3{});
  c.angular_velocity_rad_s = rd.vec3(t, where, "angular_velocity").value_or(Vec3{});
  return c;
}

void check_inside(const Reader& rd, const toml::table& t, const std::string& where, std::string_view key,
                  const bed::Box& box, const Vec3& p) {
  for (int a = 0; a < 3; ++a) {
    const double x = bed::coordinate(p, a);
    if (!box.periodic[a] && !(x >= bed::coordinate(box.lo, a) && x <= bed::coordinate(box.hi, a)))
      rd.fail(t.get(key), detail::dotted(where, key),
              fmt::format("lies outside the box on the bounded axis {} ({:g} not in [{:g}, {:g}])", "xyz"[a], x,
                          bed::coordinate(box.lo, a), bed::coordinate(box.hi, a)));
  }
}

std::size_t line_of(const toml::node* n) { return n != nullptr ? n->source().begin.line : 0; }

// The particle blocks, typed, in the order written (so that random insertion avoids every sphere
// written before it); packing::place_scene_particles places them. Returns how many spheres they give.
std::size_t read_particles(const Reader& rd, const toml::table& root, SceneConfig& s, const Names& names) {
  const toml::node* n = root.get("particles");
  if (n == nullptr) rd.fail(nullptr, "particles", "no particles: add [[particles.sphere]], [[particles.file]], "
                                                  "[[particles.lattice]] or [[particles.random]] blocks");
  const auto& pt = rd.table(*n, "particles");
  rd.check_keys(pt, "particles", {"sphere", "file", "lattice", "random"});
  struct Block {
    std::string kind;
    std::size_t index;
    const toml::table* table;
  };
  std::vector<Block> blocks;
  for (auto&& [k, v] : pt) {
    const std::string where = "particles." + std::string(k.str());
    const auto* a = v.as_array();
    if (a == nullptr || !a->is_array_of_tables()) rd.fail(&v, where, "must be an array of tables ([[" + where + "]])");
    for (std::size_t i = 0; i < a->size(); ++i) blocks.push_back({std::string(k.str()), i, (*a)[i].as_table()});
  }
  std::sort(blocks.begin(), blocks.end(), [](const Block& x, const Block& y) {
    return x.table->source().begin.line < y.table->source().begin.line;
  });
  std::size_t count = 0;
  for (const auto& b : blocks) {
    const auto& t = *b.table;
    const std::string where = fmt::format("particles.{}[{}]", b.kind, b.index);
    const packing::BlockSource source{rd.file(), line_of(&t), where};
    packing::ParticleBlock block;
    if (b.kind == "sphere") {
      rd.check_keys(t, where, {"position", "radius", "velocity", "angular_velocity", "material", "group"});
      const packing::BlockProperties c = read_common(rd, t, where, names);
      const Vec3 x = rd.required_vec3(t, where, "position");
      check_inside(rd, t, where, "position", s.box, x);
      block = packing::GivenSpheres{c.material, c.group, {x}, {rd.positive(t, where, "radius")}, {c.velocity_m_s},
                                    {c.angular_velocity_rad_s}};
    } else if (b.kind == "file") {
      rd.check_keys(t, where, {"path", "format", "material", "group"});
      const packing::BlockProperties c = read_common(rd, t, where, names);
      std::filesystem::path path = rd.required_string(t, where, "path");
      if (path.is_relative()) path = rd.file().parent_path() / path;
      const std::string fmt_name = rd.string(t, where, "format").value_or("auto");
      const auto format = parse_bed_format(fmt_name);
      if (!format) rd.fail(t.get("format"), where + ".format", fmt::format("'{}' is not allowed; allowed: auto, csv, dump, data", fmt_name));
      ReadOptions options;
      options.data_periodic = s.box.periodic;
      const bed::Bed bed = read_bed(path, *format, options);  // its own InputError names that file
      packing::GivenSpheres g{c.material, c.group, bed.position, bed.radius, bed.velocity, bed.angular_velocity};
      for (const Vec3& x : g.position_m) check_inside(rd, t, where, "path", s.box, x);
      if (g.velocity_m_s.empty()) g.velocity_m_s.assign(bed.size(), Vec3{});
      if (g.angular_velocity_rad_s.empty()) g.angular_velocity_rad_s.assign(bed.size(), Vec3{});
      block = std::move(g);
    } else if (b.kind == "lattice") {
      rd.check_keys(t, where, {"lo", "hi", "spacing", "radius", "count", "jitter", "velocity", "material", "group"});
      const packing::BlockProperties c = read_common(rd, t, where, names);
      const Vec3 lo = rd.required_vec3(t, where, "lo"), hi = rd.required_vec3(t, where, "hi");
      check_inside(rd, t, where, "lo", s.box, lo);
      check_inside(rd, t, where, "hi", s.box, hi);
      const double spacing = rd.positive(t, where, "spacing"), r = rd.positive(t, where, "radius");
      if (!(spacing >= 2.0 * r)) rd.fail(t.get("spacing"), where + ".spacing", "must be >= 2 radius (spheres would overlap)");
      const double jitter = rd.number(t, where, "jitter").value_or(0.0);
      if (!(jitter >= 0.0 && jitter <= 1.0)) rd.fail(t.get("jitter"), where + ".jitter", "must lie in [0, 1]");
      const auto limit = rd.integer(t, where, "count", 1);
      packing::LatticeFill fill{lo, hi, spacing, r, jitter, std::nullopt};
      if (limit) fill.count = static_cast<std::size_t>(*limit);
      block = packing::LatticeBlock{fill, c, source, line_of(t.get("count"))};
    } else {  // random
      rd.check_keys(t, where, {"lo", "hi", "count", "radius", "max_attempts", "velocity", "material", "group"});
      const packing::BlockProperties c = read_common(rd, t, where, names);
      const Vec3 lo = rd.required_vec3(t, where, "lo"), hi = rd.required_vec3(t, where, "hi");
      check_inside(rd, t, where, "lo", s.box, lo);
      check_inside(rd, t, where, "hi", s.box, hi);
      const double r = rd.positive(t, where, "radius");
      const auto n_count = rd.integer(t, where, "count", 1);
      if (!n_count) rd.missing(t, where, "count");
      for (int a = 0; a < 3; ++a)
        if (!(bed::coordinate(hi, a) - bed::coordinate(lo, a) >= 2.0 * r))
          rd.fail(t.get("hi"), where + ".hi", "the region must be at least one diameter wide on every axis");
      const auto spheres = static_cast<std::size_t>(*n_count);
      const auto max_attempts = static_cast<std::size_t>(rd.integer(t, where, "max_attempts", 1).value_or(
          static_cast<std::int64_t>(1000 * spheres)));
      block = packing::RandomBlock{{lo, hi, r, spheres, max_attempts}, c, source};
    }
    try {
      count += packing::block_size(block);  // a lattice that cannot fit is refused here, at its line
    } catch (const packing::PlacementError& e) {
      throw InputError(e.file, e.line, e.message);
    }
    s.blocks.push_back(std::move(block));
  }
  if (count == 0) rd.fail(n, "particles", "the blocks give no particles");
  return count;
}

// The largest radius of the scene's spheres, given or to be placed.
double largest_radius(const SceneConfig& s) {
  double r_max = 0.0;
  for (double r : s.particles.radius_m) r_max = std::max(r_max, r);
  for (const auto& block : s.blocks) {
    if (const auto* g = std::get_if<packing::GivenSpheres>(&block))
      for (double r : g->radius_m) r_max = std::max(r_max, r);
    else if (const auto* l = std::get_if<packing::LatticeBlock>(&block)) r_max = std::max(r_max, l->fill.radius_m);
    else r_max = std::max(r_max, std::get<packing::RandomBlock>(block).insertion.radius_m);
  }
  return r_max;
}

// Calls f.template operator()<Law>() for every registered law, in registration order.
template <class F>
void for_each_law(F&& f) {
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    (f.template operator()<typename std::variant_alternative_t<I, contact::PairTables>::law>(), ...);
  }(std::make_index_sequence<contact::ContactLaws::size>{});
}

// contact_model (default: the first registered law) and the chosen law's parameters; a key of
// another law's is refused, naming the laws it belongs to.
contact::LawParameters read_law(const Reader& rd, const toml::table& t, const std::string& w) {
  const auto& names = contact::ContactLaws::names;
  const std::size_t chosen = rd.choice(t, w, "contact_model", std::span<const std::string_view>(names), 0);
  contact::LawParameters out;
  std::size_t index = 0;
  for_each_law([&]<class Law>() {
    if (index++ != chosen) return;
    typename Law::Parameters q{};
    for (const auto& p : Law::parameter_keys) {
      if (p.required) q.*p.member = rd.positive(t, w, p.key);
      else if (t.get(p.key) != nullptr) q.*p.member = rd.positive(t, w, p.key);
    }
    if (const std::string problem = Law::validate(q); !problem.empty()) rd.fail(t.get("contact_model"), w, problem);
    out = q;
  });
  // Keys of the other laws that the chosen one does not take.
  for_each_law([&]<class Law>() {
    for (const auto& p : Law::parameter_keys) {
      const toml::node* n = t.get(p.key);
      if (n == nullptr) continue;
      bool taken = false;
      std::string owners;
      std::size_t i = 0;
      for_each_law([&]<class Other>() {
        for (const auto& o : Other::parameter_keys) {
          if (o.key != p.key) continue;
          if (i == chosen) taken = true;
          owners += (owners.empty() ? "" : " or ") + fmt::format("\"{}\"", Other::name);
        }
        ++i;
      });
      if (!taken) rd.fail(n, detail::dotted(w, p.key), "only for contact_model = " + owners);
    }
  });
  return out;
}

void read_simulation(const Reader& rd, const toml::table& root, SceneConfig& s) {
  const toml::node* n = root.get("simulation");
  if (n == nullptr) rd.fail(nullptr, "simulation", "required table [simulation] missing (it needs at least dt and steps or time)");
  const auto& t = rd.table(*n, "simulation");
  const std::string w = "simulation";
  // The keys of [simulation]: the engine's, then every registered law's parameters (contact/laws.hpp).
  std::vector<std::string_view> keys{"dt", "steps", "time", "gravity", "contact_model", "tangential_scheme", "skin", "seed",
                                     "max_time_step_fraction"};
  for_each_law([&]<class Law>() {
    for (const auto& p : Law::parameter_keys)
      if (std::find(keys.begin(), keys.end(), p.key) == keys.end()) keys.push_back(p.key);
  });
  rd.check_keys(t, w, keys);
  auto& c = s.config;
  c.dt_s = rd.positive(t, w, "dt");
  const auto steps = rd.integer(t, w, "steps", 0);
  const auto time = rd.number(t, w, "time");
  if (steps && time) rd.fail(t.get("time"), "simulation.time", "give steps or time, not both");
  if (!steps && !time) rd.fail(&t, "simulation", "the run length is missing: give steps (an integer) or time (seconds)");
  if (time && !(*time >= 0.0)) rd.fail(t.get("time"), "simulation.time", "must be >= 0");
  s.steps = steps ? static_cast<std::size_t>(*steps) : static_cast<std::size_t>(std::llround(*time / c.dt_s));
  c.gravity_m_s2 = rd.vec3(t, w, "gravity").value_or(Vec3{});
  c.law = read_law(rd, t, w);
  c.scheme = rd.choice(t, w, "tangential_scheme", {"synchronized", "standard"}, 0) == 0
                 ? contact::TangentialScheme::synchronized
                 : contact::TangentialScheme::standard;
  if (t.get("skin") != nullptr) c.skin_m = rd.positive(t, w, "skin");  // else set once the radii are known
  if (t.get("max_time_step_fraction") != nullptr) {
    c.max_time_step_fraction = rd.positive(t, w, "max_time_step_fraction");
    if (c.max_time_step_fraction > 1.0)
      rd.fail(t.get("max_time_step_fraction"), "simulation.max_time_step_fraction",
              "must be in (0, 1]: a time step above the Rayleigh time is never stable");
  }
  s.seed = static_cast<std::uint64_t>(rd.integer(t, w, "seed", 0).value_or(1));
}

void read_output(const Reader& rd, const toml::table& root, SceneConfig& s, std::size_t particles) {
  const toml::node* n = root.get("output");
  if (n == nullptr) return;
  const auto& t = rd.table(*n, "output");
  rd.check_keys(t, "output", {"timeseries_every", "timeseries", "vtk_every", "track"});
  s.output.timeseries_every = static_cast<std::size_t>(rd.integer(t, "output", "timeseries_every", 0).value_or(1000));
  s.output.vtk_every = static_cast<std::size_t>(rd.integer(t, "output", "vtk_every", 0).value_or(0));
  if (const toml::node* q = t.get("timeseries")) {
    const auto* a = q->as_array();
    const std::initializer_list<std::string_view> allowed{"time", "kinetic_energy", "contacts", "overlap", "walls", "stress"};
    if (a == nullptr) rd.fail(q, "output.timeseries", "must be an array of names; allowed: " + detail::join_allowed(allowed));
    s.output.timeseries.clear();
    for (const auto& e : *a) {
      const auto* name = e.as_string();
      const auto it = name == nullptr ? allowed.end() : std::find(allowed.begin(), allowed.end(), name->get());
      if (it == allowed.end())
        rd.fail(&e, "output.timeseries", fmt::format("{} is not a quantity; allowed: {}",
                                                     name ? "'" + name->get() + "'" : std::string("a non-string"), detail::join_allowed(allowed)));
      s.output.timeseries.push_back(static_cast<SeriesQuantity>(it - allowed.begin()));
    }
  }
  if (const toml::node* q = t.get("track")) {
    const auto* a = q->as_array();
    if (a == nullptr) rd.fail(q, "output.track", "must be an array of particle indices (0-based, in the order the particles are defined)");
    for (const auto& e : *a) {
      const auto* v = e.as_integer();
      if (v == nullptr || v->get() < 0 || static_cast<std::size_t>(v->get()) >= particles)
        rd.fail(&e, "output.track", fmt::format("each entry must be a particle index in 0 ... {} (the scene has {} particles)",
                                                particles == 0 ? 0 : particles - 1, particles));
      s.output.track.push_back(static_cast<std::size_t>(v->get()));
    }
  }
}

}  // namespace

SceneConfig parse_scene_toml(std::string_view text, const std::filesystem::path& source) {
  const toml::table root = detail::parse_toml_text(text, source);
  const Reader rd(source);
  rd.check_keys(root, "", {"simulation", "box", "materials", "groups", "walls", "particles", "output"});
  SceneConfig s;
  s.source = source;
  Names names;
  read_simulation(rd, root, s);
  read_box(rd, root, s);
  read_materials(rd, root, s);
  names.materials = s.material_names;
  read_groups(rd, root, s, names);
  read_walls(rd, root, s, names);
  const std::size_t particles = read_particles(rd, root, s, names);
  read_output(rd, root, s, particles);
  // LIGGGHTS's bed deck uses 0.2 D: few rebuilds at settling speeds, a short pair list.
  if (s.config.skin_m == 0.0) s.config.skin_m = 0.4 * largest_radius(s);
  return s;
}

SceneConfig read_scene_toml(const std::filesystem::path& path) {
  const detail::FileText file(path);
  return parse_scene_toml(file.text(), path);
}

dem::Simulation build_simulation(const SceneConfig& scene) {
  if (!scene.blocks.empty())
    throw std::logic_error("io::build_simulation: the scene's particle blocks are not placed (packing::place_particles)");
  try {
    return dem::Simulation(scene.particles, scene.materials, scene.walls, scene.box, scene.config);
  } catch (const std::invalid_argument& e) {
    throw InputError(scene.source, 0, e.what());
  }
}

bed::Bed particles_as_bed(const dem::Particles& p, const bed::Box& box) {
  bed::Bed b;
  b.box = box;
  b.reserve(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    b.add(static_cast<std::int64_t>(i + 1), static_cast<std::int32_t>(p.group[i] + 1), p.position_m[i], p.radius_m[i]);
  b.velocity = p.velocity_m_s;
  b.angular_velocity = p.angular_velocity_rad_s;
  return b;
}

}  // namespace poresift::io
