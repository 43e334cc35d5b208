// io::parse_bed_config: the paper's recipes (studies/beds/) parse into what they say; every refusal
// names the key, the file and the line, and says what is allowed.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "poresift/io/bed_config.hpp"

using namespace poresift;

namespace {

const std::string kSettle = R"([bed]
protocol = "settling"
particles = 2000
seed = 7

[size_distribution]
kind = "uniform"
diameter = 0.005
half_width = 0.2

[material]
density = 2500
restitution = 0.5
friction = 0.1

[settling]
side = 20

[[settling.stage]]
stiffness = 1e4

[[settling.stage]]
stiffness = 1e6
relaxation = "fire"
unbalanced_force_ratio = 2e-4
)";

const std::string kCompress = R"([bed]
protocol = "compression"
particles = 1000

[material]
density = 2500
youngs_modulus = 1e9
poisson_ratio = 0.3
restitution = 0.8
friction = 0.5

[compression]
side = 16
pressure = 1e3
)";

io::InputError refusal(const std::string& text) {
  try {
    (void)io::parse_bed_config(text, "bed.toml");
  } catch (const io::InputError& e) {
    return e;
  }
  ADD_FAILURE() << "not refused:\n" << text;
  return io::InputError("bed.toml", 0, "");
}

std::string edit(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

std::size_t line_of(const std::string& text, const std::string& what) {
  const auto at = text.find(what);
  EXPECT_NE(at, std::string::npos) << what;
  return static_cast<std::size_t>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n')) + 1;
}

}  // namespace

TEST(BedConfig, SettlingParses) {
  const packing::BedRecipe c = io::parse_bed_config(kSettle, "bed.toml");
  EXPECT_EQ(c.protocol, packing::BedProtocol::settling);
  EXPECT_EQ(c.particles(), 2000u);
  EXPECT_EQ(c.seed(), 7u);
  const auto& o = c.settling;
  EXPECT_EQ(o.distribution.kind, bed::SizeDistributionKind::uniform);
  EXPECT_EQ(o.distribution.half_width, 0.2);
  EXPECT_EQ(o.material.friction, 0.1);
  ASSERT_EQ(o.stages.size(), 2u);
  EXPECT_EQ(o.stages[0].normal_stiffness_n_m, 1e4);
  EXPECT_EQ(o.stages[0].relaxation, packing::Relaxation::damped);  // the first stage's default
  EXPECT_EQ(o.stages[1].relaxation, packing::Relaxation::fire);
  EXPECT_EQ(o.stages[1].criteria.unbalanced_force_ratio, 2e-4);
  // Unset criteria keep the defaults of their position.
  EXPECT_EQ(o.stages[1].criteria.check_interval_s, packing::SettlingOptions::default_settling_stages()[1].criteria.check_interval_s);
  EXPECT_EQ(o.stages[0].time_step_fraction, 0.1);  // the default
  EXPECT_EQ(o.stages[1].time_step_fraction, 0.1);
  EXPECT_TRUE(c.output.vtk);
}

TEST(BedConfig, TimeStepFractionForEveryStageAndPerStage) {
  const std::string every = edit(kSettle, "side = 20\n", "side = 20\ntime_step_fraction = 0.12\n");
  const auto a = io::parse_bed_config(every, "bed.toml").settling;
  EXPECT_EQ(a.stages[0].time_step_fraction, 0.12);
  EXPECT_EQ(a.stages[1].time_step_fraction, 0.12);
  const std::string one = edit(every, "stiffness = 1e6\n", "stiffness = 1e6\ntime_step_fraction = 0.05\n");
  const auto b = io::parse_bed_config(one, "bed.toml").settling;
  EXPECT_EQ(b.stages[0].time_step_fraction, 0.12);
  EXPECT_EQ(b.stages[1].time_step_fraction, 0.05);
  try {
    io::parse_bed_config(edit(kSettle, "stiffness = 1e6\n", "stiffness = 1e6\ntime_step_fraction = 0.4\n"), "bed.toml");
    ADD_FAILURE() << "a fraction above 0.3 was taken";
  } catch (const io::InputError& e) {
    EXPECT_NE(e.message.find("settling.stage[1].time_step_fraction"), std::string::npos) << e.message;
    EXPECT_NE(e.message.find("(0, 0.3]"), std::string::npos) << e.message;
  }
}

TEST(BedConfig, CompressionParses) {
  const packing::BedRecipe c = io::parse_bed_config(kCompress, "bed.toml");
  EXPECT_EQ(c.protocol, packing::BedProtocol::compression);
  const auto& o = c.compression;
  EXPECT_EQ(o.particles, 1000u);
  EXPECT_EQ(o.material.youngs_modulus_pa, 1e9);
  EXPECT_EQ(o.pressure_pa, 1e3);
  EXPECT_EQ(o.target_mean_overlap, 0.0);
  EXPECT_EQ(o.distribution.diameter_m, 4e-3);  // the compression default: the paper's 4 mm
  EXPECT_EQ(o.relaxation, packing::Relaxation::fire);
  const packing::BedRecipe t = io::parse_bed_config(edit(kCompress, "pressure = 1e3", "target_mean_overlap = 0.01"), "bed.toml");
  EXPECT_EQ(t.compression.target_mean_overlap, 0.01);
  EXPECT_EQ(t.compression.pressure_pa, 0.0);  // found by the protocol
}

TEST(BedConfig, EveryPaperRecipeParses) {
  std::size_t n = 0;
  for (const auto& f : std::filesystem::directory_iterator(PORESIFT_SOURCE_DIR "/studies/beds")) {
    if (f.path().extension() != ".toml") continue;
    ++n;
    SCOPED_TRACE(f.path().string());
    const packing::BedRecipe c = io::read_bed_config(f.path());
    const std::string stem = f.path().stem().string();
    if (stem.rfind("ls-", 0) == 0) {
      EXPECT_EQ(c.protocol, packing::BedProtocol::compression);
      EXPECT_EQ(c.compression.particles, 10000u);
      EXPECT_EQ(c.compression.side_over_D, 16.0);
      EXPECT_EQ(c.compression.distribution.diameter_m, 4e-3);
    } else {
      EXPECT_EQ(c.protocol, packing::BedProtocol::settling);
      // The polydisperse beds have the paper's 15,000 spheres; the bidisperse ones its 32 D height
      // (N follows from c_s: more small spheres, more of them).
      if (stem.rfind("bidisperse-", 0) == 0) {
        EXPECT_GT(c.settling.particles, 10000u);
        EXPECT_LT(c.settling.particles, 28000u);
      } else {
        EXPECT_EQ(c.settling.particles, 15000u);
      }
      EXPECT_EQ(c.settling.side_x_over_D, 20.0);
      EXPECT_EQ(c.settling.distribution.diameter_m, 5e-3);
    }
  }
  EXPECT_GE(n, 6u + 5u + 8u + 1u);
  const packing::BedRecipe w = io::read_bed_config(PORESIFT_SOURCE_DIR "/studies/beds/settled-w0.5.toml");
  EXPECT_EQ(w.settling.distribution.half_width, 0.5);
  const packing::BedRecipe b = io::read_bed_config(PORESIFT_SOURCE_DIR "/studies/beds/bidisperse-cs0.25.toml");
  EXPECT_EQ(b.settling.distribution.kind, bed::SizeDistributionKind::bidisperse);
  EXPECT_EQ(b.settling.distribution.small_fraction, 0.25);
  const packing::BedRecipe e = io::read_bed_config(PORESIFT_SOURCE_DIR "/studies/beds/ls-E5e8-P1e4.toml");
  EXPECT_EQ(e.compression.material.youngs_modulus_pa, 5e8);
  EXPECT_EQ(e.compression.pressure_pa, 1e4);
}

TEST(BedConfig, PackingPathIsRelativeToTheRecipe) {
  const packing::BedRecipe c =
      io::parse_bed_config(edit(kCompress, "side = 16", "packing = \"grown/packing.csv\"\nside = 16"), "/data/beds/ls.toml");
  EXPECT_EQ(c.packing, std::filesystem::path("/data/beds/grown/packing.csv"));
  EXPECT_TRUE(io::parse_bed_config(kCompress, "bed.toml").packing.empty());
  const std::string bad = edit(kCompress, "side = 16", "packing = 3\nside = 16");
  EXPECT_EQ(refusal(bad).line, line_of(bad, "packing = 3"));
}

TEST(BedConfig, SetParticlesScalesTheBox) {
  packing::BedRecipe c = io::parse_bed_config(kSettle, "bed.toml");
  packing::set_particles(c, 250);  // 2000 / 8
  EXPECT_EQ(c.particles(), 250u);
  EXPECT_NEAR(c.settling.side_x_over_D, 10.0, 1e-12);
  packing::set_seed(c, 11);
  EXPECT_EQ(c.seed(), 11u);
}

TEST(BedConfig, UnknownKeyNamesItsLine) {
  const std::string text = edit(kSettle, "side = 20", "side = 20\nsid = 3");
  const io::InputError e = refusal(text);
  EXPECT_EQ(e.file, "bed.toml");
  EXPECT_EQ(e.line, line_of(text, "sid = 3"));
  EXPECT_NE(e.message.find("settling.sid"), std::string::npos) << e.message;
  EXPECT_NE(e.message.find("allowed"), std::string::npos);
  EXPECT_NE(std::string(e.what()).find("bed.toml:" + std::to_string(e.line)), std::string::npos) << e.what();
}

TEST(BedConfig, BadValuesNameTheirLine) {
  {
    const std::string text = edit(kSettle, "half_width = 0.2", "half_width = 1.5");
    const io::InputError e = refusal(text);
    EXPECT_EQ(e.line, line_of(text, "half_width = 1.5"));
    EXPECT_NE(e.message.find("size_distribution.half_width"), std::string::npos) << e.message;
  }
  {
    const std::string text = edit(kSettle, "protocol = \"settling\"", "protocol = \"pouring\"");
    const io::InputError e = refusal(text);
    EXPECT_EQ(e.line, 2u);
    EXPECT_NE(e.message.find("allowed: settling, compression"), std::string::npos) << e.message;
  }
  {
    const std::string text = edit(kSettle, "stiffness = 1e6\n", "stiffness = \"stiff\"\n");
    const io::InputError e = refusal(text);
    EXPECT_EQ(e.line, line_of(text, "stiffness = \"stiff\""));
    EXPECT_NE(e.message.find("settling.stage[1].stiffness"), std::string::npos) << e.message;
  }
  {
    const std::string text = edit(kSettle, "relaxation = \"fire\"", "relaxation = \"quench\"");
    const io::InputError e = refusal(text);
    EXPECT_EQ(e.line, line_of(text, "relaxation = \"quench\""));
    EXPECT_NE(e.message.find("allowed: damped, fire"), std::string::npos) << e.message;
  }
  {
    const std::string text = edit(kSettle, "particles = 2000", "particles = 1");
    const io::InputError e = refusal(text);
    EXPECT_EQ(e.line, 3u);
    EXPECT_NE(e.message.find(">= 2"), std::string::npos) << e.message;
  }
  {
    const std::string text = edit(kSettle, "friction = 0.1", "friction = -0.1");
    EXPECT_EQ(refusal(text).line, line_of(text, "friction = -0.1"));
  }
}

TEST(BedConfig, MissingPiecesAreNamed) {
  EXPECT_NE(refusal("[material]\ndensity = 2500\n").message.find("[bed]"), std::string::npos);
  EXPECT_NE(refusal("[bed]\nparticles = 10\n").message.find("bed.protocol"), std::string::npos);
  {
    const std::string text = edit(kSettle, "[[settling.stage]]\nstiffness = 1e4\n", "[[settling.stage]]\nrelaxation = \"damped\"\n");
    const io::InputError e = refusal(text);
    EXPECT_NE(e.message.find("settling.stage[0].stiffness"), std::string::npos) << e.message;
    EXPECT_GT(e.line, 0u);
  }
  // Compression: E is required (Hertz), and the load.
  {
    const io::InputError e = refusal(edit(kCompress, "youngs_modulus = 1e9\n", ""));
    EXPECT_NE(e.message.find("material.youngs_modulus"), std::string::npos) << e.message;
  }
  {
    const io::InputError e = refusal(edit(kCompress, "pressure = 1e3\n", ""));
    EXPECT_NE(e.message.find("give pressure (Pa) or target_mean_overlap"), std::string::npos) << e.message;
  }
  {
    const std::string text = edit(kCompress, "pressure = 1e3", "pressure = 1e3\ntarget_mean_overlap = 0.01");
    const io::InputError e = refusal(text);
    EXPECT_EQ(e.line, line_of(text, "target_mean_overlap"));
    EXPECT_NE(e.message.find("not both"), std::string::npos) << e.message;
  }
}

TEST(BedConfig, SectionsOfTheOtherProtocolAreRefused) {
  const std::string text = kSettle + "\n[compression]\npressure = 1e3\n";
  const io::InputError e = refusal(text);
  EXPECT_EQ(e.line, line_of(text, "[compression]"));
  EXPECT_NE(e.message.find("only for protocol = \"compression\""), std::string::npos) << e.message;
}

TEST(BedConfig, TableDistribution) {
  const std::string text = edit(kSettle, "kind = \"uniform\"\ndiameter = 0.005\nhalf_width = 0.2",
                                "kind = \"table\"\ntable = [[0.004, 0.3], [0.006, 0.7]]");
  const packing::BedRecipe c = io::parse_bed_config(text, "bed.toml");
  ASSERT_EQ(c.settling.distribution.table.size(), 2u);
  EXPECT_EQ(c.settling.distribution.table[1].diameter_m, 0.006);
  const std::string bad = edit(text, "[0.006, 0.7]", "[0.006]");
  EXPECT_EQ(refusal(bad).line, line_of(bad, "table = "));
}

TEST(BedConfig, NotTomlNamesTheLine) {
  const io::InputError e = refusal("[bed]\nprotocol = \"settling\"\nparticles = = 3\n");
  EXPECT_EQ(e.line, 3u);
  EXPECT_NE(e.message.find("not valid TOML"), std::string::npos);
}
