// poresift bed: generates a packed bed from a recipe (io/bed_config.hpp): gravity settling from a
// lattice (bed/settling.hpp) or the overburden compression of a Lubachevsky-Stillinger packing
// (bed/compression.hpp). Writes bed.csv (poresift's bed format), bed.vtp, overlap_pdf.csv and
// summary.json (printed with --json).
//
// Interruption: SIGINT and SIGTERM only set a flag; the protocol stops after the step in
// progress, a checkpoint is written (checkpoint.json: stage, steps, walls, FIRE state, the LS
// packer's state while it grows; checkpoint.csv: the particles with velocities;
// checkpoint_dem.txt: forces and tangential springs, io/dem_state.hpp; checkpoint_reference.csv:
// the positions of the last static check) and the command exits with 128 + the signal number.
// Running the same command again (same --out) continues from DIR/checkpoint.json, as does
// `--resume DIR/checkpoint.json` (same recipe; --particles and --seed are taken from the
// checkpoint); the resumed run gives the bed of an uninterrupted one, bit for bit. A finished run
// removes its checkpoint files, so that the next run in that directory starts afresh.
#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>

#include <fmt/format.h>

#include "cli_support.hpp"
#include "commands.hpp"
#include "poresift/bed/statistics.hpp"
#include "poresift/io/bed_config.hpp"
#include "poresift/io/bed_csv.hpp"
#include "poresift/io/bed_file.hpp"
#include "poresift/io/csv.hpp"
#include "poresift/io/dem_state.hpp"
#include "poresift/io/vtk.hpp"
#include "poresift/study/throat_study.hpp"

namespace poresift::cli {
namespace {

struct BedOptions {
  std::string config;
  std::string out;
  std::size_t particles = 0;
  std::uint64_t seed = 0;
  int threads = 0;
  bool json = false;
  bool quiet = false;
  std::string resume;
  CLI::Option* particles_opt = nullptr;
  CLI::Option* seed_opt = nullptr;
};

// ---- checkpoint files ----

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

void write_checkpoint(const std::filesystem::path& dir, const BedOptions& o, const io::BedConfig& config,
                      const packing::ProtocolCheckpoint& c) {
  nlohmann::json j{{"poresift_bed_checkpoint", 1},
                   {"config", std::filesystem::absolute(o.config).string()},
                   {"protocol", config.protocol == io::BedProtocol::settling ? "settling" : "compression"},
                   {"particles", c.n_particles},
                   {"seed", c.seed},
                   {"stage", c.stage},
                   {"stage_steps", c.stage_steps},
                   {"fire", {{"alpha", c.fire.alpha}, {"positive_steps", c.fire.positive_steps}, {"quenches", c.fire.quenches}}},
                   {"pressure", c.pressure_pa},
                   {"overlap_search_step", c.overlap_search_step},
                   {"previous_pressure", c.previous_pressure_pa},
                   {"previous_mean_overlap", c.previous_mean_overlap},
                   {"note", "tangential spring histories are not saved; they restart at zero on resume"}};
  nlohmann::json walls = nlohmann::json::array();
  for (const auto& w : c.walls) walls.push_back(wall_json(w));
  j["walls"] = walls;
  if (c.state.size() > 0) {
    io::write_bed_csv(dir / "checkpoint.csv", c.state);
    j["state"] = "checkpoint.csv";
  } else {
    j["state"] = nullptr;
  }
  if (c.dynamics) {
    io::write_dem_state(dir / "checkpoint_dem.txt", *c.dynamics);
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
    io::write_bed_csv(dir / "checkpoint_reference.csv", reference);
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
  io::write_file_atomically(dir / "checkpoint.json", j.dump() + "\n");
}

bool same_file(const std::filesystem::path& a, const std::filesystem::path& b) {
  std::error_code ea, eb;
  const auto ca = std::filesystem::weakly_canonical(a, ea), cb = std::filesystem::weakly_canonical(b, eb);
  return !ea && !eb && ca == cb;
}

packing::ProtocolCheckpoint read_checkpoint(const std::string& path, const io::BedConfig& config,
                                        const std::string& config_path) {
  const nlohmann::json j = read_checkpoint_json(path);
  if (!j.contains("poresift_bed_checkpoint"))
    throw UsageError(fmt::format("--resume: '{}' is not a poresift bed checkpoint", path));
  const std::string protocol = config.protocol == io::BedProtocol::settling ? "settling" : "compression";
  packing::ProtocolCheckpoint c;
  try {
    // The checkpoint belongs to one recipe: continuing it with another would mix two beds.
    if (!same_file(j.at("config").get<std::string>(), config_path))
      throw UsageError(fmt::format("--resume: '{}' is a checkpoint of the recipe '{}', not of '{}' (remove it or choose "
                                   "another --out)",
                                   path, j.at("config").get<std::string>(), config_path));
    if (j.at("protocol").get<std::string>() != protocol)
      throw UsageError(fmt::format("--resume: the checkpoint is of a {} run, the recipe is {}",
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
    const auto here = std::filesystem::path(path).parent_path();
    try {
      if (!j.at("state").is_null()) c.state = io::read_bed_csv(here / j.at("state").get<std::string>());
      if (!j.at("dynamics").is_null()) c.dynamics = io::read_dem_state(here / j.at("dynamics").get<std::string>());
      if (!j.at("check_reference").is_null())
        c.check_reference = io::read_bed_csv(here / j.at("check_reference").get<std::string>()).position;
    } catch (const io::InputError& e) {
      throw UsageError(std::string("--resume: ") + e.what());
    }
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
    throw UsageError(fmt::format("--resume: '{}' is damaged or of another version ({})", path, e.what()));
  }
  return c;
}

// ---- output ----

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
          {"closed_throats", s.closed_throats},
          {"Pp_at", pp},
          {"configuration_frequencies", freq}};
}

int run(BedOptions& o) {
  if (!std::filesystem::exists(o.config)) throw UsageError(fmt::format("--config: no such file '{}'", o.config));
  io::BedConfig config;
  try {
    config = io::read_bed_config(o.config);
  } catch (const io::InputError& e) {
    throw UsageError(e.what());
  }
  if (o.out.empty()) o.out = std::filesystem::path(o.config).stem().string() + "-bed";
  // A checkpoint left in the output directory by an interrupted run: the same command continues it.
  const std::filesystem::path left_checkpoint = std::filesystem::path(o.out) / "checkpoint.json";
  if (o.resume.empty() && std::filesystem::is_regular_file(left_checkpoint)) {
    o.resume = left_checkpoint.string();
    if (!o.quiet) std::cerr << fmt::format("poresift bed: resuming from {}\n", o.resume);
  }
  std::optional<packing::ProtocolCheckpoint> checkpoint;
  if (!o.resume.empty()) {
    checkpoint = read_checkpoint(o.resume, config, o.config);
    if (o.particles_opt->count() > 0 && o.particles != checkpoint->n_particles)
      throw UsageError(fmt::format("--particles {} differs from the checkpoint's {}", o.particles, checkpoint->n_particles));
    if (o.seed_opt->count() > 0 && o.seed != checkpoint->seed)
      throw UsageError(fmt::format("--seed {} differs from the checkpoint's {}", o.seed, checkpoint->seed));
    o.particles = checkpoint->n_particles;
    o.seed = checkpoint->seed;
    if (o.particles != config.particles()) io::set_particles(config, o.particles);
    io::set_seed(config, o.seed);
  } else {
    if (o.particles_opt->count() > 0) {
      if (o.particles < 2) throw UsageError("--particles must be >= 2");
      io::set_particles(config, o.particles);
    }
    if (o.seed_opt->count() > 0) io::set_seed(config, o.seed);
  }
  config.settling.threads = config.compression.threads = o.threads;
  try {
    if (config.protocol == io::BedProtocol::settling) packing::validate(config.settling);
    else packing::validate(config.compression);
  } catch (const std::invalid_argument& e) {
    throw UsageError(fmt::format("{} (after --particles/--seed)", e.what()));
  }
  const std::filesystem::path dir = prepare_output_directory(o.out);

  InterruptGuard interrupt;
  ProgressBar bar(o.quiet);
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  double first_fraction = -1.0;  // where this call started (a resumed run starts part-way)
  const auto progress = [&](const packing::ProtocolProgress& p) {
    if (bar.enabled()) {
      const double f = std::clamp(p.fraction, 0.0, 1.0);
      if (first_fraction < 0) first_fraction = f;
      const double elapsed = std::chrono::duration<double>(clock::now() - t0).count();
      const double rate = elapsed > 0 && f > first_fraction ? (f - first_fraction) / elapsed : 0.0;
      const std::string state = std::isfinite(p.reduced_pressure)
                                    ? fmt::format("phi {:.4f} p {:.2g}", p.packing_fraction, p.reduced_pressure)
                                    : fmt::format("t {:.3g} s UFR {:.2g}", p.simulated_time_s, p.unbalanced_force_ratio);
      bar.update(f, rate, fmt::format("{}/{} {}  {}", p.stage_index + 1, p.stage_count, p.stage, state));
    }
    return interrupt.signal() == 0;
  };

  packing::ProtocolResult result;
  std::optional<packing::CompressionResult> compression;
  const packing::ProtocolCheckpoint* resume = checkpoint ? &*checkpoint : nullptr;
  if (config.protocol == io::BedProtocol::settling) {
    result = packing::settle_bed(config.settling, progress, resume);
  } else {
    std::optional<bed::Bed> packing;
    if (!config.packing.empty()) {
      try {
        packing = io::read_bed(config.packing);
      } catch (const io::InputError& e) {
        throw UsageError(std::string("compression.packing: ") + e.what());
      }
      if (packing->size() != config.compression.particles)
        throw UsageError(fmt::format("compression.packing: '{}' has {} spheres, the recipe {} (drop --particles?)",
                                     config.packing.string(), packing->size(), config.compression.particles));
    }
    compression = packing::compress_bed(config.compression, progress, resume, packing ? &*packing : nullptr);
    result = compression->protocol;
  }
  bar.finish();

  if (!result.completed) {
    const int signo = interrupt.signal() != 0 ? interrupt.signal() : SIGINT;
    write_checkpoint(dir, o, config, result.checkpoint);
    std::cerr << fmt::format("poresift bed: interrupted by signal {} in stage {}; checkpoint written to {}; continue with "
                             "the same command (or --resume {})\n",
                             signo, result.checkpoint.stage + 1, (dir / "checkpoint.json").string(),
                             (dir / "checkpoint.json").string());
    return 128 + signo;
  }
  // Done: the checkpoint is spent (the next run in this directory starts afresh).
  for (const char* name : {"checkpoint.json", "checkpoint.csv", "checkpoint_dem.txt", "checkpoint_reference.csv"})
    std::filesystem::remove(dir / name);

  const packing::BedSummary& s = result.summary;
  io::write_bed_csv(dir / "bed.csv", result.bed);
  if (compression && compression->packing.size() > 0) io::write_bed_csv(dir / "packing.csv", compression->packing);
  if (config.output.vtk) io::write_spheres_vtp(dir / "bed.vtp", result.bed);
  // The overlap distribution (pair contacts, delta/D).
  std::vector<double> overlaps;
  if (compression) {
    overlaps = compression->overlaps_over_D;
  } else {
    for (const auto& c : bed::find_contacts(result.bed, 0.0))
      if (c.overlap_m > 0.0) overlaps.push_back(c.overlap_m / s.reference_diameter_m);
  }
  const double hi = std::max(1e-6, s.max_overlap_over_D);
  const bed::Histogram h = bed::histogram(overlaps, 50, 0.0, hi);
  study::Table pdf{{"overlap_over_D", "pdf", "count"}, {}};
  for (std::size_t b = 0; b < h.counts.size(); ++b)
    pdf.rows.push_back({(static_cast<double>(b) + 0.5) * hi / 50.0, h.density[b], static_cast<double>(h.counts[b])});
  io::write_csv(dir / "overlap_pdf.csv", pdf, {"poresift bed: PDF of the pair overlaps delta/D of " + o.config});

  nlohmann::json j{
      {"config", o.config},
      {"out", o.out},
      {"protocol", result.protocol},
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
      {"stages", stages_json(result.stages)},
      {"wall_time", result.wall_time_s},
      {"threads", o.threads},
      {"resumed", checkpoint.has_value()},
  };
  if (compression) {
    const auto& m = config.compression.material;
    j["pressure"] = compression->pressure_pa;
    j["youngs_modulus"] = m.youngs_modulus_pa;
    j["poisson_ratio"] = m.poisson_ratio;
    j["E_over_P"] = m.youngs_modulus_pa / compression->pressure_pa;
    j["target_mean_overlap"] = config.compression.target_mean_overlap > 0.0 ? nlohmann::json(config.compression.target_mean_overlap)
                                                                             : nlohmann::json(nullptr);
    j["overlap_iterations"] = compression->overlap_iterations;
    j["ls_packing_fraction"] = number_or_null(compression->ls_packing_fraction);
    j["force_balance_overlap"] = compression->force_balance_overlap_over_D;
    j["force_balance_overlap_trace"] = compression->force_balance_overlap_trace_over_D;
    j["packing"] = config.packing.empty() ? nlohmann::json("grown (packing.csv)") : nlohmann::json(config.packing.string());
  } else {
    j["pressure"] = nullptr;
  }
  if (config.output.throats) {
    const study::ThroatStudy ts = study::run_throat_study(result.bed);
    j["throats"] = throat_json(ts);
    io::write_csv(dir / "passing.csv", study::passing_probability_table(ts), {"poresift bed: P_p(R) of " + o.config});
  }
  io::write_file_atomically(dir / "summary.json", j.dump(2) + "\n");
  if (o.json) {
    print_json(j);
  } else {
    std::cout << fmt::format("poresift bed {}: {} spheres, {} in {:.3g} s\n", o.config, s.n_particles, result.protocol,
                             result.wall_time_s)
              << fmt::format("  bulk packing fraction {:.4f}, height {:.2f} D, coordination {:.3f}\n", s.packing_fraction,
                             s.height_over_D, s.coordination)
              << fmt::format("  overlap delta/D mean {:.3e} max {:.3e} ({} contacts); sigma_zz {:.4g} Pa", s.mean_overlap_over_D,
                             s.max_overlap_over_D, s.contacts, s.stress_pa[2][2]);
    if (std::isfinite(s.wall_pressure_pa)) std::cout << fmt::format(", wall pressure {:.4g} Pa", s.wall_pressure_pa);
    std::cout << fmt::format("\n  wrote {}/ (bed.csv, {}overlap_pdf.csv, summary.json)\n", o.out,
                             config.output.vtk ? "bed.vtp, " : "");
  }
  return 0;
}

}  // namespace

Subcommand add_bed_command(CLI::App& root) {
  auto o = std::make_shared<BedOptions>();
  CLI::App* app = root.add_subcommand("bed",
                                      "Generate a packed bed from a recipe (TOML; format in include/poresift/io/bed_config.hpp):\n"
                                      "gravity settling from a lattice or overburden compression of an LS packing. Writes\n"
                                      "bed.csv (for 'poresift throats'), bed.vtp, overlap_pdf.csv, summary.json");
  app->add_option("--config", o->config, "Bed recipe (TOML); studies/beds/ has the paper's")->required();
  app->add_option("--out", o->out, "Output directory (default: the recipe's stem + '-bed')");
  o->particles_opt = app->add_option("--particles", o->particles,
                                     "Number of spheres (scales the recipe's box, keeping its aspect ratio and sizes)")
                         ->check(positive_finite());
  o->seed_opt = app->add_option("--seed", o->seed, "Random seed (overrides the recipe's)")->check(nonnegative_finite());
  add_long_run_options(app, o->threads, o->resume, o->json, o->quiet, "Print one JSON object (the summary)");
  return {app, [o] { return run(*o); }};
}

}  // namespace poresift::cli
