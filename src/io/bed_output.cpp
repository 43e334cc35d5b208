#include "poresift/io/bed_output.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "poresift/io/bed_csv.hpp"
#include "poresift/io/csv.hpp"
#include "poresift/io/dem_state.hpp"
#include "poresift/io/input_error.hpp"
#include "json_support.hpp"
#include "poresift/io/vtk.hpp"
#include "poresift/study/table.hpp"

namespace poresift::io {
namespace {

using detail::number_or_null;


const char* protocol_name(packing::BedProtocol p) {
  return p == packing::BedProtocol::settling ? "settling" : "compression";
}

nlohmann::json vec_json(const Vec3& v) { return nlohmann::json::array({v.x, v.y, v.z}); }
Vec3 json_vec(const nlohmann::json& j) { return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()}; }

nlohmann::json wall_json(const dem::Wall& w) {
  return {{"axis", w.axis},
          {"normal_positive", w.normal_positive},
          {"position", w.position_m},
          {"material", w.material},
          {"motion", static_cast<int>(w.motion)},
          {"velocity", w.velocity_m_s},
          {"servo",
           {{"pressure", w.servo.target_pressure_pa},
            {"gain", w.servo.gain_m_s_n},
            {"max_speed", w.servo.max_speed_m_s},
            {"area", w.servo.area_m2}}}};
}
dem::Wall json_wall(const nlohmann::json& j) {
  dem::Wall w;
  w.axis = j.at("axis").get<int>();
  w.normal_positive = j.at("normal_positive").get<bool>();
  w.position_m = j.at("position").get<double>();
  w.material = j.at("material").get<std::uint32_t>();
  w.motion = static_cast<dem::WallMotion>(j.at("motion").get<int>());
  w.velocity_m_s = j.at("velocity").get<double>();
  const auto& s = j.at("servo");
  w.servo = {s.at("pressure").get<double>(), s.at("gain").get<double>(), s.at("max_speed").get<double>(),
             s.at("area").get<double>()};
  return w;
}

bool same_file(const std::filesystem::path& a, const std::filesystem::path& b) {
  std::error_code ea, eb;
  const auto ca = std::filesystem::weakly_canonical(a, ea), cb = std::filesystem::weakly_canonical(b, eb);
  return !ea && !eb && ca == cb;
}

nlohmann::json tensor_json(const dem::Tensor3& t) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& row : t) a.push_back(nlohmann::json::array({row[0], row[1], row[2]}));
  return a;
}

nlohmann::json stages_json(const std::vector<packing::StageReport>& stages) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& s : stages)
    a.push_back({{"name", s.name},
                 {"steps", s.steps},
                 {"time_step", s.time_step_s},
                 {"simulated_time", s.simulated_time_s},
                 {"wall_time", s.wall_time_s},
                 {"kinetic_energy_ratio", number_or_null(s.final_check.kinetic_energy_ratio)},
                 {"unbalanced_force_ratio", number_or_null(s.final_check.measures.unbalanced_force_ratio)},
                 {"rattlers", s.final_check.measures.rattlers},
                 {"neighbor_builds", s.neighbor_builds}});
  return a;
}

nlohmann::json throat_json(const study::ThroatStudy& s) {
  nlohmann::json pp = nlohmann::json::object();
  for (double r : {6.0, 6.5, 7.0, 7.5, 8.0, 9.0, 10.0}) pp[fmt::format("{:g}", r)] = s.Pp_at(r);
  nlohmann::json freq = nlohmann::json::object();
  for (auto c : throats::kConfigurations)
    freq[std::string(throats::to_string(c))] = s.configuration_frequencies[static_cast<int>(c)];
  return {{"n_throats", s.analysis.throats.size()},
          {"packing_fraction", s.packing_fraction},
          {"coordination", number_or_null(s.coordination)},
          {"full_passage_R", number_or_null(s.full_passage_R)},
          {"R_at_Pp_0999", number_or_null(s.R_at_Pp_0999)},
          {"R_at_Pp_09999", number_or_null(s.R_at_Pp_09999)},
          {"closed_throats", s.closed_throats},
          {"Pp_at", pp},
          {"configuration_frequencies", freq}};
}

}  // namespace

std::string bed_summary_json(const study::BedRecipeRun& run, const BedOutputLabels& labels, int indent) {
  const packing::BedRecipe& config = run.recipe();
  const study::BedRecipeResult& r = run.result();
  const packing::BedSummary& s = r.protocol.summary;
  nlohmann::json j{
      {"config", labels.recipe},
      {"out", labels.out},
      {"protocol", r.protocol.protocol},
      {"seed", config.seed()},
      {"n_particles", s.n_particles},
      {"reference_diameter", s.reference_diameter_m},
      {"packing_fraction", number_or_null(s.packing_fraction)},
      {"bulk_region", {{"z_lo", s.bulk_z_lo_m}, {"z_hi", s.bulk_z_hi_m}}},
      {"height", s.height_over_D},
      {"contacts", s.contacts},
      {"wall_contacts", s.wall_contacts},
      {"mean_overlap", s.mean_overlap_over_D},
      {"max_overlap", s.max_overlap_over_D},
      {"coordination", number_or_null(s.coordination)},
      {"stress", tensor_json(s.stress_pa)},
      {"wall_pressure", number_or_null(s.wall_pressure_pa)},
      {"kinetic_energy", s.kinetic_energy_j},
      {"unbalanced_force_ratio", number_or_null(s.unbalanced_force_ratio)},
      {"stages", stages_json(r.protocol.stages)},
      {"wall_time", r.protocol.wall_time_s},
      {"threads", config.protocol == packing::BedProtocol::settling ? config.settling.threads : config.compression.threads},
      {"resumed", r.resumed},
  };
  if (r.compression) {
    const auto& m = config.compression.material;
    j["pressure"] = r.compression->pressure_pa;
    j["youngs_modulus"] = m.youngs_modulus_pa;
    j["poisson_ratio"] = m.poisson_ratio;
    j["E_over_P"] = m.youngs_modulus_pa / r.compression->pressure_pa;
    j["target_mean_overlap"] = config.compression.target_mean_overlap > 0.0 ? nlohmann::json(config.compression.target_mean_overlap)
                                                                             : nlohmann::json(nullptr);
    j["overlap_iterations"] = r.compression->overlap_iterations;
    j["ls_packing_fraction"] = number_or_null(r.compression->ls_packing_fraction);
    j["force_balance_overlap"] = r.compression->force_balance_overlap_over_D;
    j["force_balance_overlap_trace"] = r.compression->force_balance_overlap_trace_over_D;
    j["packing"] = config.packing.empty() ? nlohmann::json("grown (packing.csv)") : nlohmann::json(config.packing.string());
  } else {
    j["pressure"] = nullptr;
  }
  if (r.throats) j["throats"] = throat_json(*r.throats);
  return j.dump(indent);
}

void write_bed_outputs(const std::filesystem::path& dir, const study::BedRecipeRun& run, const BedOutputLabels& labels) {
  const study::BedRecipeResult& r = run.result();
  write_bed_csv(dir / "bed.csv", r.protocol.bed);
  if (r.compression && r.compression->packing.size() > 0) write_bed_csv(dir / "packing.csv", r.compression->packing);
  if (run.recipe().output.vtk) write_spheres_vtp(dir / "bed.vtp", r.protocol.bed);
  const bed::Histogram& h = r.overlap_pdf;
  const std::size_t bins = h.counts.size();
  study::Table pdf{{"overlap_over_D", "pdf", "count"}, {}};
  for (std::size_t b = 0; b < bins; ++b)
    pdf.rows.push_back({(static_cast<double>(b) + 0.5) * h.hi / static_cast<double>(bins), h.density[b], static_cast<double>(h.counts[b])});
  write_csv(dir / "overlap_pdf.csv", pdf, {"poresift bed: PDF of the pair overlaps delta/D of " + labels.recipe});
  if (r.throats)
    write_csv(dir / "passing.csv", study::passing_probability_table(*r.throats), {"poresift bed: P_p(R) of " + labels.recipe});
  write_file_atomically(dir / "summary.json", bed_summary_json(run, labels, 2) + "\n");
}

void write_bed_checkpoint(const std::filesystem::path& dir, const study::BedRecipeRun& run) {
  const packing::BedRecipe& config = run.recipe();
  const packing::ProtocolCheckpoint& c = run.checkpoint();
  nlohmann::json j{{"poresift_bed_checkpoint", 1},
                   {"config", std::filesystem::absolute(config.source).string()},
                   {"protocol", protocol_name(config.protocol)},
                   {"particles", c.n_particles},
                   {"seed", c.seed},
                   {"stage", c.stage},
                   {"stage_steps", c.stage_steps},
                   {"fire", {{"alpha", c.fire.alpha}, {"positive_steps", c.fire.positive_steps}, {"quenches", c.fire.quenches}}},
                   {"pressure", c.pressure_pa},
                   {"overlap_search_step", c.overlap_search_step},
                   {"previous_pressure", c.previous_pressure_pa},
                   {"previous_mean_overlap", c.previous_mean_overlap}};
  nlohmann::json walls = nlohmann::json::array();
  for (const auto& w : c.walls) walls.push_back(wall_json(w));
  j["walls"] = walls;
  if (c.state.size() > 0) {
    write_bed_csv(dir / "checkpoint.csv", c.state);
    j["state"] = "checkpoint.csv";
  } else {
    j["state"] = nullptr;
  }
  if (c.dynamics) {
    write_dem_state(dir / "checkpoint_dem.txt", *c.dynamics);
    j["dynamics"] = "checkpoint_dem.txt";
  } else {
    j["dynamics"] = nullptr;
  }
  if (!c.check_reference.empty() && c.check_reference.size() == c.state.size()) {
    bed::Bed reference = c.state;
    reference.position = c.check_reference;
    reference.velocity.clear();
    reference.angular_velocity.clear();
    // The bed format wants the centres inside the box on bounded axes.
    for (const Vec3& x : reference.position) {
      reference.box.lo.z = std::min(reference.box.lo.z, x.z);
      reference.box.hi.z = std::max(reference.box.hi.z, x.z);
    }
    write_bed_csv(dir / "checkpoint_reference.csv", reference);
    j["check_reference"] = "checkpoint_reference.csv";
  } else {
    j["check_reference"] = nullptr;
  }
  if (c.packing) {
    const auto& s = *c.packing;
    nlohmann::json pos = nlohmann::json::array(), vel = nlohmann::json::array();
    for (const auto& x : s.position) pos.push_back(vec_json(x));
    for (const auto& v : s.velocity) vel.push_back(vec_json(v));
    j["packing"] = {{"length_unit", s.length_unit_m}, {"scale", s.scale},     {"time", s.time},
                    {"reduced_pressure", s.reduced_pressure}, {"events", s.events}, {"collisions", s.collisions},
                    {"windows", s.windows}, {"position", pos},    {"velocity", vel}};
  } else {
    j["packing"] = nullptr;
  }
  write_file_atomically(dir / "checkpoint.json", j.dump() + "\n");
}

packing::ProtocolCheckpoint read_bed_checkpoint(const std::filesystem::path& path, const packing::BedRecipe& config) {
  const nlohmann::json j = detail::read_json_file(path);
  if (!j.is_object() || !j.contains("poresift_bed_checkpoint")) throw InputError(path, 0, "not a poresift bed checkpoint");
  const std::string protocol = protocol_name(config.protocol);
  packing::ProtocolCheckpoint c;
  try {
    // The checkpoint belongs to one recipe: continuing it with another would mix two beds.
    if (!same_file(j.at("config").get<std::string>(), config.source))
      throw InputError(path, 0, fmt::format("a checkpoint of the recipe '{}', not of '{}' (remove it or choose another --out)",
                                            j.at("config").get<std::string>(), config.source.string()));
    if (j.at("protocol").get<std::string>() != protocol)
      throw InputError(path, 0, fmt::format("the checkpoint is of a {} run, the recipe is {}",
                                            j.at("protocol").get<std::string>(), protocol));
    c.n_particles = j.at("particles").get<std::size_t>();
    c.seed = j.at("seed").get<std::uint64_t>();
    c.stage = j.at("stage").get<std::size_t>();
    c.stage_steps = j.at("stage_steps").get<std::size_t>();
    c.fire.alpha = j.at("fire").at("alpha").get<double>();
    c.fire.positive_steps = j.at("fire").at("positive_steps").get<std::size_t>();
    c.fire.quenches = j.at("fire").at("quenches").get<std::size_t>();
    c.pressure_pa = j.at("pressure").get<double>();
    c.overlap_search_step = j.at("overlap_search_step").get<std::size_t>();
    c.previous_pressure_pa = j.at("previous_pressure").get<double>();
    c.previous_mean_overlap = j.at("previous_mean_overlap").get<double>();
    for (const auto& w : j.at("walls")) c.walls.push_back(json_wall(w));
    const auto here = path.parent_path();
    if (!j.at("state").is_null()) c.state = read_bed_csv(here / j.at("state").get<std::string>());
    if (!j.at("dynamics").is_null()) c.dynamics = read_dem_state(here / j.at("dynamics").get<std::string>());
    if (!j.at("check_reference").is_null())
      c.check_reference = read_bed_csv(here / j.at("check_reference").get<std::string>()).position;
    if (!j.at("packing").is_null()) {
      const auto& p = j.at("packing");
      packing::LsState s;
      s.length_unit_m = p.at("length_unit").get<double>();
      s.scale = p.at("scale").get<double>();
      s.time = p.at("time").get<double>();
      s.reduced_pressure = p.at("reduced_pressure").get<double>();
      s.events = p.at("events").get<std::uint64_t>();
      s.collisions = p.at("collisions").get<std::uint64_t>();
      s.windows = p.at("windows").get<std::uint64_t>();
      for (const auto& x : p.at("position")) s.position.push_back(json_vec(x));
      for (const auto& v : p.at("velocity")) s.velocity.push_back(json_vec(v));
      c.packing = std::move(s);
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, 0, fmt::format("damaged or of another version ({})", e.what()));
  }
  return c;
}

void remove_bed_checkpoint(const std::filesystem::path& dir) {
  for (const char* name : {"checkpoint.json", "checkpoint.csv", "checkpoint_dem.txt", "checkpoint_reference.csv"})
    std::filesystem::remove(dir / name);
}

}  // namespace poresift::io
