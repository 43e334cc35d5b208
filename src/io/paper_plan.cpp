#include "poresift/io/paper_plan.hpp"

#include <cmath>
#include <set>
#include <sstream>
#include <string>

#include "toml_reader.hpp"

namespace poresift::io {
namespace {

using detail::TomlReader;

void read_quick(const TomlReader& rd, const toml::table& root, study::QuickSizes& q) {
  const toml::table* t = rd.table(root, "", "quick");
  if (t == nullptr) return;
  rd.check_keys(*t, "quick", {"bed_particles", "fines", "time_factor"});
  if (const auto n = rd.integer(*t, "quick", "bed_particles", 10)) q.bed_particles = static_cast<std::size_t>(*n);
  if (const auto n = rd.integer(*t, "quick", "fines", 1)) q.fines = static_cast<std::size_t>(*n);
  if (const auto f = rd.number_in(*t, "quick", "time_factor", 0.0, 1.0, true)) q.time_factor = *f;
}

// Names are used as directory names and inside {CASE:...}: keep them to a safe alphabet.
void check_name(const TomlReader& rd, const toml::table& t, const std::string& where, const std::string& name,
                std::set<std::string>& seen) {
  if (name.empty()) rd.fail(t.get("name"), where + ".name", "must not be empty");
  for (const char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.'))
      rd.fail(t.get("name"), where + ".name", fmt::format("'{}': use letters, digits, '-', '_' and '.' only", name));
  if (!seen.insert(name).second) rd.fail(t.get("name"), where + ".name", fmt::format("'{}' is used twice", name));
}

study::BedCase read_bed(const TomlReader& rd, const toml::table& t, const std::string& w, std::set<std::string>& names) {
  rd.check_keys(t, w, {"name", "recipe", "label", "packing_from", "set", "seeds"});
  study::BedCase b;
  b.name = rd.required_string(t, w, "name");
  check_name(rd, t, w, b.name, names);
  b.recipe = rd.required_string(t, w, "recipe");
  if (b.recipe.is_relative()) b.recipe = rd.file().parent_path() / b.recipe;
  b.label = rd.string(t, w, "label").value_or(b.name);
  b.packing_from = rd.string(t, w, "packing_from").value_or("");
  if (const auto n = rd.integer(t, w, "seeds", 1)) b.seeds = static_cast<std::size_t>(*n);
  if (const toml::table* set = rd.table(t, w, "set")) {
    for (auto&& [k, v] : *set) {
      const auto x = v.is_number() ? v.value<double>() : std::nullopt;
      if (!x || !std::isfinite(*x)) rd.fail(&v, w + ".set." + std::string(k.str()), "must be a finite number");
      b.overrides[std::string(k.str())] = *x;
    }
  }
  return b;
}

study::FinesCase read_fines(const TomlReader& rd, const toml::table& t, const std::string& w, std::set<std::string>& names) {
  rd.check_keys(t, w, {"name", "bed", "R", "time", "fines", "scheme", "label", "dt", "seeds", "trap_window", "trap_displacement",
                       "layer", "limit_force", "bed_youngs", "bed_poisson"});
  study::FinesCase f;
  f.name = rd.required_string(t, w, "name");
  check_name(rd, t, w, f.name, names);
  f.bed = rd.required_string(t, w, "bed");
  if (!rd.number(t, w, "R")) rd.missing(t, w, "R");
  f.R = *rd.number_in(t, w, "R", 1.0, 1e6, true);
  if (const auto v = rd.number_in(t, w, "time", 0.0, 1e3, true)) f.time_s = *v;
  if (const auto n = rd.integer(t, w, "fines", 1)) f.fines = static_cast<std::size_t>(*n);
  if (const auto s = rd.choice(t, w, "scheme", {"synchronized", "standard"})) f.scheme = *s == 0 ? "synchronized" : "standard";
  if (const auto v = rd.number_in(t, w, "dt", 0.0, 1.0, true)) f.dt_s = *v;
  if (const auto n = rd.integer(t, w, "seeds", 1)) f.seeds = static_cast<std::size_t>(*n);
  if (const auto v = rd.number_in(t, w, "trap_window", 0.0, 1e3, true)) f.trap_window_s = *v;
  if (const auto v = rd.number_in(t, w, "trap_displacement", 0.0, 1e3, true)) f.trap_displacement_over_D = *v;
  if (const auto v = rd.number_in(t, w, "layer", 0.0, 1e3, true)) f.layer_over_D = *v;
  if (const toml::node* lf = t.get("limit_force")) {
    if (!lf->is_boolean()) rd.fail(lf, w + ".limit_force", "must be true or false");
    f.limit_force = lf->value<bool>().value_or(true);
  }
  if (const auto v = rd.number_in(t, w, "bed_youngs", 0.0, 1e15, true)) f.bed_youngs_Pa = *v;
  if (const auto v = rd.number_in(t, w, "bed_poisson", 0.0, 0.5, false)) {
    // A material needs nu < 0.5 (contact/material.hpp): refused here, at its line, not when the run starts.
    if (*v >= 0.5) rd.fail(t.get("bed_poisson"), w + ".bed_poisson", "must be in [0, 0.5) (got 0.5)");
    f.bed_poisson = *v;
  }
  f.label = rd.string(t, w, "label").value_or(f.name);
  return f;
}

// An expression or condition, its syntax checked here so that the error has the line.
std::string read_expression(const TomlReader& rd, const toml::node& node, const std::string& key, bool condition) {
  const auto* s = node.as_string();
  if (s == nullptr) rd.fail(&node, key, "must be a string");
  try {
    study::check_syntax(s->get(), condition);
  } catch (const study::ExpressionError& e) {
    rd.fail(&node, key, fmt::format("'{}': {}", s->get(), e.what()));
  }
  return s->get();
}

// `check = true`: our own consistency check, counted apart from the paper's numbers and claims.
bool read_check(const TomlReader& rd, const toml::table& t, const std::string& w) {
  const toml::node* c = t.get("check");
  if (c == nullptr) return false;
  if (!c->is_boolean()) rd.fail(c, w + ".check", "must be true or false");
  return c->value<bool>().value_or(false);
}

study::FigureSpec read_figure(const TomlReader& rd, const toml::table& t, const std::string& w) {
  rd.check_keys(t, w, {"kind", "file", "cases", "dashed", "title"});
  study::FigureSpec f;
  const auto kind = rd.choice(t, w, "kind", {"passing", "overlaps", "configurations", "snapshots"});
  if (!kind) rd.missing(t, w, "kind");
  f.kind = static_cast<study::FigureKind>(*kind);
  f.file = rd.required_string(t, w, "file");
  if (f.file.find('/') != std::string::npos || f.file.size() < 5 || f.file.substr(f.file.size() - 4) != ".png")
    rd.fail(t.get("file"), w + ".file", fmt::format("'{}': a file name ending in .png, without a directory", f.file));
  f.cases = rd.strings(t, w, "cases");
  if (f.cases.empty()) rd.missing(t, w, "cases");
  f.dashed = rd.strings(t, w, "dashed");
  f.title = rd.string(t, w, "title").value_or("");
  return f;
}

study::SectionSpec read_section(const TomlReader& rd, const toml::table& t, const std::string& w, std::set<std::string>& ids) {
  rd.check_keys(t, w, {"id", "title", "discussion", "figure", "number", "claim"});
  study::SectionSpec s;
  s.id = rd.required_string(t, w, "id");
  if (!ids.insert(s.id).second) rd.fail(t.get("id"), w + ".id", fmt::format("'{}' is used twice", s.id));
  s.title = rd.required_string(t, w, "title");
  s.discussion = rd.string(t, w, "discussion").value_or("");
  const auto figures = rd.tables(t, w, "figure");
  for (std::size_t i = 0; i < figures.size(); ++i) s.figures.push_back(read_figure(rd, *figures[i], fmt::format("{}.figure[{}]", w, i)));
  const auto numbers = rd.tables(t, w, "number");
  for (std::size_t i = 0; i < numbers.size(); ++i) {
    const toml::table& n = *numbers[i];
    const std::string wn = fmt::format("{}.number[{}]", w, i);
    rd.check_keys(n, wn, {"quantity", "ours", "paper", "tolerance", "tolerance_reason", "unit", "note", "not_compared",
                          "check", "also"});
    study::NumberSpec spec;
    spec.quantity = rd.required_string(n, wn, "quantity");
    spec.not_compared = rd.string(n, wn, "not_compared").value_or("");
    spec.check = read_check(rd, n, wn);
    spec.paper = rd.required_number(n, wn, "paper");
    spec.unit = rd.string(n, wn, "unit").value_or("");
    spec.note = rd.string(n, wn, "note").value_or("");
    if (!spec.not_compared.empty()) {
      // A number of the paper that cannot be compared: the row says why, nothing is computed.
      if (n.get("ours") != nullptr) rd.fail(n.get("ours"), wn + ".ours", "a number with not_compared has no 'ours'");
      s.numbers.push_back(std::move(spec));
      continue;
    }
    if (n.get("ours") == nullptr) rd.missing(n, wn, "ours");
    spec.expression = read_expression(rd, *n.get("ours"), wn + ".ours", false);
    if (!rd.number(n, wn, "tolerance")) rd.missing(n, wn, "tolerance");
    spec.tolerance = *rd.number_in(n, wn, "tolerance", 0.0, INFINITY, false);
    spec.tolerance_reason = rd.string(n, wn, "tolerance_reason").value_or("");
    if (const toml::table* also = rd.table(n, wn, "also"))
      for (auto&& [label, e] : *also)
        spec.alternatives.push_back({std::string(label.str()), read_expression(rd, e, wn + ".also." + std::string(label.str()), false)});
    s.numbers.push_back(std::move(spec));
  }
  const auto claims = rd.tables(t, w, "claim");
  for (std::size_t i = 0; i < claims.size(); ++i) {
    const toml::table& c = *claims[i];
    const std::string wc = fmt::format("{}.claim[{}]", w, i);
    rd.check_keys(c, wc, {"claim", "holds", "check"});
    study::ClaimSpec spec;
    spec.claim = rd.required_string(c, wc, "claim");
    spec.check = read_check(rd, c, wc);
    const toml::node* holds = c.get("holds");
    if (holds == nullptr) rd.missing(c, wc, "holds");
    if (holds->is_string()) {
      spec.conditions.push_back(read_expression(rd, *holds, wc + ".holds", true));
    } else if (const auto* a = holds->as_array(); a != nullptr && !a->empty()) {
      for (const auto& e : *a) spec.conditions.push_back(read_expression(rd, e, wc + ".holds", true));
    } else {
      rd.fail(holds, wc + ".holds", "must be a condition or a non-empty array of conditions");
    }
    s.claims.push_back(std::move(spec));
  }
  return s;
}

// Every reference must name a case of the plan and a quantity of its kind; every case a figure
// or fines run names must exist. Checked after the whole file is read (cases may come later).
void check_references(const TomlReader& rd, const toml::table& root, const study::PaperPlan& plan) {
  const auto beds = rd.tables(root, "", "bed");
  for (std::size_t i = 0; i < plan.beds.size(); ++i) {
    const auto& b = plan.beds[i];
    if (!b.packing_from.empty()) {
      const study::BedCase* from = plan.bed(b.packing_from);
      if (from == nullptr || from == &b || !from->packing_from.empty())
        rd.fail(beds[i]->get("packing_from"), fmt::format("bed[{}].packing_from", i),
                fmt::format("'{}' must be another bed case that grows its own packing", b.packing_from));
    }
  }
  const auto fines = rd.tables(root, "", "fines");
  for (std::size_t i = 0; i < plan.fines.size(); ++i)
    if (plan.bed(plan.fines[i].bed) == nullptr)
      rd.fail(fines[i]->get("bed"), fmt::format("fines[{}].bed", i), fmt::format("no [[bed]] is named '{}'", plan.fines[i].bed));
  const auto sections = rd.tables(root, "", "section");
  for (std::size_t s = 0; s < plan.sections.size(); ++s) {
    const auto& sec = plan.sections[s];
    const toml::table& st = *sections[s];
    const auto figures = rd.tables(st, "", "figure");
    for (std::size_t f = 0; f < sec.figures.size(); ++f) {
      const bool snapshots = sec.figures[f].kind == study::FigureKind::snapshots;
      for (const auto& c : sec.figures[f].cases)
        if (snapshots ? plan.fines_case(c) == nullptr : plan.bed(c) == nullptr)
          rd.fail(figures[f]->get("cases"), fmt::format("section[{}].figure[{}].cases", s, f),
                  fmt::format("no {} case is named '{}'", snapshots ? "[[fines]]" : "[[bed]]", c));
    }
    const auto check = [&](const toml::node* node, const std::string& key, const std::string& text) {
      for (const auto& ref : study::references(text))
        if (const std::string why = study::check_reference(plan, ref); !why.empty())
          rd.fail(node, key, fmt::format("{{{}}}: {}", ref, why));
    };
    const auto numbers = rd.tables(st, "", "number");
    for (std::size_t n = 0; n < sec.numbers.size(); ++n) {
      if (!sec.numbers[n].not_compared.empty()) continue;
      check(numbers[n]->get("ours"), fmt::format("section[{}].number[{}].ours", s, n), sec.numbers[n].expression);
      for (const auto& a : sec.numbers[n].alternatives)
        check(numbers[n]->get("also"), fmt::format("section[{}].number[{}].also.{}", s, n, a.label), a.expression);
    }
    const auto claims = rd.tables(st, "", "claim");
    for (std::size_t c = 0; c < sec.claims.size(); ++c)
      for (const auto& cond : sec.claims[c].conditions)
        check(claims[c]->get("holds"), fmt::format("section[{}].claim[{}].holds", s, c), cond);
  }
}

study::PaperPlan read(const toml::table& root, const std::filesystem::path& source) {
  const TomlReader rd(source);
  rd.check_keys(root, "", {"quick", "bed", "fines", "section"});
  study::PaperPlan plan;
  plan.source = source;
  read_quick(rd, root, plan.quick);
  std::set<std::string> names;
  const auto beds = rd.tables(root, "", "bed");
  for (std::size_t i = 0; i < beds.size(); ++i) plan.beds.push_back(read_bed(rd, *beds[i], fmt::format("bed[{}]", i), names));
  const auto fines = rd.tables(root, "", "fines");
  for (std::size_t i = 0; i < fines.size(); ++i) plan.fines.push_back(read_fines(rd, *fines[i], fmt::format("fines[{}]", i), names));
  std::set<std::string> ids;
  const auto sections = rd.tables(root, "", "section");
  for (std::size_t i = 0; i < sections.size(); ++i)
    plan.sections.push_back(read_section(rd, *sections[i], fmt::format("section[{}]", i), ids));
  if (plan.sections.empty()) throw InputError(source, 0, "no [[section]]: a plan needs at least one");
  check_references(rd, root, plan);
  return plan;
}

}  // namespace

std::string derived_bed_recipe(const study::BedCase& bed, const std::filesystem::path& packing, std::uint64_t seed_offset) {
  toml::table recipe = detail::parse_toml_file(bed.recipe);
  for (const auto& [key, value] : bed.overrides) {
    toml::table* t = &recipe;
    std::string_view rest = key;
    for (std::size_t dot = rest.find('.'); dot != std::string_view::npos; dot = rest.find('.')) {
      const std::string part(rest.substr(0, dot));
      toml::table* next = t->get_as<toml::table>(part);
      if (next == nullptr)
        throw InputError(bed.recipe, 0, fmt::format("bed case '{}' sets '{}', but the recipe has no [{}]", bed.name, key, part));
      t = next;
      rest.remove_prefix(dot + 1);
    }
    // Integers stay integers (particles = 800), so that the recipe reader accepts them.
    const toml::node* old = t->get(rest);
    if (old != nullptr && old->is_integer() && value == std::floor(value))
      t->insert_or_assign(std::string(rest), static_cast<std::int64_t>(value));
    else
      t->insert_or_assign(std::string(rest), value);
  }
  if (seed_offset > 0) {
    toml::table* b = recipe.get_as<toml::table>("bed");
    const toml::value<std::int64_t>* seed = b == nullptr ? nullptr : b->get_as<std::int64_t>("seed");
    if (seed == nullptr)
      throw InputError(bed.recipe, 0, fmt::format("bed case '{}' has seeds = {}, but the recipe has no integer [bed] seed", bed.name, bed.seeds));
    const std::int64_t next = seed->get() + static_cast<std::int64_t>(seed_offset);
    b->insert_or_assign("seed", next);
  }
  if (!packing.empty()) {
    toml::table* c = recipe.get_as<toml::table>("compression");
    if (c == nullptr)
      throw InputError(bed.recipe, 0, fmt::format("bed case '{}' takes a packing, but the recipe has no [compression]", bed.name));
    c->insert_or_assign("packing", packing.string());
  }
  std::ostringstream os;
  os << recipe << "\n";
  return os.str();
}

study::PaperPlan read_paper_plan(const std::filesystem::path& path) { return read(detail::parse_toml_file(path), path); }

study::PaperPlan parse_paper_plan(std::string_view text, const std::filesystem::path& source) {
  return read(detail::parse_toml_text(text, source), source);
}

}  // namespace poresift::io
