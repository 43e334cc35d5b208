// io::parse_scene_toml: the example scene parses into what it says; every refusal names the key,
// the file and the line, and says what is allowed.
#include <gtest/gtest.h>

#include <string>
#include <variant>

#include "poresift/io/scene_toml.hpp"
#include "poresift/packing/insertion.hpp"
#include "poresift/packing/scene_particles.hpp"

using namespace poresift;

namespace {

const std::string kBase = R"([simulation]
dt = 5e-6
steps = 100
gravity = [0, 0, -9.81]
[box]
lo = [0, 0, 0]
hi = [0.05, 0.05, 0.1]
periodic = "xy"
[materials.paper]
youngs_modulus = 5e7
poisson_ratio = 0.4
restitution = 0.8
friction = 0.5
density = 2500
[groups.bed]
frozen = true
[groups.fines]
exclude = ["fines"]
[[walls]]
axis = "z"
side = "lo"
position = 0.0
material = "paper"
[[particles.sphere]]
position = [0.01, 0.01, 0.01]
radius = 0.0025
material = "paper"
group = "bed"
[[particles.sphere]]
position = [0.01, 0.01, 0.02]
velocity = [0, 0, -1]
radius = 0.001
material = "paper"
group = "fines"
)";

// The message of the InputError that parsing `text` throws ("" if none).
io::InputError refusal(const std::string& text) {
  try {
    (void)io::parse_scene_toml(text, "scene.toml");
  } catch (const io::InputError& e) {
    return e;
  }
  ADD_FAILURE() << "not refused:\n" << text;
  return io::InputError("scene.toml", 0, "");
}

// Replaces the first occurrence of `from` in the base scene.
std::string edit(const std::string& from, const std::string& to) {
  std::string s = kBase;
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

}  // namespace

TEST(SceneToml, ExampleParses) {
  const packing::SceneConfig s = packing::place_particles(io::read_scene_toml(PORESIFT_SOURCE_DIR "/studies/dem/settle-small.toml"));
  EXPECT_EQ(s.particles.size(), 320u);
  EXPECT_EQ(s.materials.size(), 1u);
  EXPECT_EQ(s.material_names[0], "paper");
  EXPECT_EQ(s.materials[0].youngs_modulus_pa, 5e7);
  EXPECT_EQ(s.materials[0].poisson_ratio, 0.4);
  EXPECT_EQ(s.materials[0].restitution, 0.8);
  EXPECT_EQ(s.materials[0].friction, 0.5);
  EXPECT_EQ(s.materials[0].density_kg_m3, 2500.0);
  EXPECT_EQ(s.config.dt_s, 5e-6);
  EXPECT_EQ(s.steps, 80000u);
  EXPECT_EQ(s.config.gravity_m_s2, (Vec3{0, 0, -9.81}));
  EXPECT_EQ(s.box.periodic, (std::array<bool, 3>{true, true, false}));
  ASSERT_EQ(s.walls.size(), 1u);
  EXPECT_EQ(s.walls[0].axis, 2);
  EXPECT_TRUE(s.walls[0].normal_positive);
  EXPECT_EQ(s.output.vtk_every, 20000u);
  // Jittered lattice: no two spheres overlap (spacing 1.25 D, jitter at most half the gap).
  for (std::size_t i = 0; i < s.particles.size(); ++i)
    for (std::size_t j = i + 1; j < s.particles.size(); ++j)
      EXPECT_GE(norm(s.particles.position_m[i] - s.particles.position_m[j]), 0.005) << i << " " << j;
  // And it builds a simulation (time-step guard, box against the cutoff).
  dem::Simulation sim = io::build_simulation(s);
  sim.run(10);
  EXPECT_EQ(sim.step_count(), 10u);
}

TEST(SceneToml, BaseParsesGroupsAndExplicitSpheres) {
  const packing::SceneConfig s = packing::place_particles(io::parse_scene_toml(kBase, "scene.toml"));
  ASSERT_EQ(s.particles.size(), 2u);
  EXPECT_EQ(s.particles.groups.size(), 3u);  // all, bed, fines
  EXPECT_TRUE(s.particles.frozen(0));
  EXPECT_FALSE(s.particles.frozen(1));
  EXPECT_TRUE(s.particles.groups.excluded(2, 2));
  EXPECT_EQ(s.particles.velocity_m_s[1], (Vec3{0, 0, -1}));
  EXPECT_EQ(s.config.skin_m, 0.4 * 0.0025);  // default: 0.2 x the largest diameter
}

TEST(SceneToml, RandomInsertionIsNonOverlappingAndSeeded) {
  std::string t = kBase + "[[particles.random]]\ncount = 200\nradius = 0.002\nlo = [0, 0, 0.03]\nhi = [0.05, 0.05, 0.1]\n"
                          "material = \"paper\"\n";
  const packing::SceneConfig a = packing::place_particles(io::parse_scene_toml(t, "scene.toml"));
  const packing::SceneConfig b = packing::place_particles(io::parse_scene_toml(t, "scene.toml"));
  ASSERT_EQ(a.particles.size(), 202u);
  EXPECT_EQ(a.particles.position_m, b.particles.position_m);
  for (std::size_t i = 0; i < a.particles.size(); ++i)
    for (std::size_t j = i + 1; j < a.particles.size(); ++j) {
      Vec3 d = a.particles.position_m[i] - a.particles.position_m[j];
      d.x -= 0.05 * std::round(d.x / 0.05);
      d.y -= 0.05 * std::round(d.y / 0.05);
      EXPECT_GE(norm(d), a.particles.radius_m[i] + a.particles.radius_m[j]) << i << " " << j;
    }
}

// The reader returns the blocks as typed specs with their lines and places nothing; packing
// places them with one generator seeded by the scene's seed, lattice jitter and random insertion
// drawing in the order written: the same centres as the generators called directly.
TEST(SceneToml, BlocksAreReadThenPlacedByPacking) {
  const std::string t = kBase +
                        "[[particles.lattice]]\nlo = [0, 0, 0.03]\nhi = [0.05, 0.05, 0.05]\nspacing = 0.006\nradius = 0.002\n"
                        "jitter = 0.5\ncount = 30\nmaterial = \"paper\"\n"
                        "[[particles.random]]\ncount = 20\nradius = 0.002\nlo = [0, 0, 0.06]\nhi = [0.05, 0.05, 0.1]\n"
                        "material = \"paper\"\nvelocity = [0, 0, -0.5]\n";
  const packing::SceneConfig read = io::parse_scene_toml(t, "scene.toml");
  EXPECT_EQ(read.particles.size(), 0u);  // nothing placed by io
  ASSERT_EQ(read.blocks.size(), 4u);
  const auto* lattice = std::get_if<packing::LatticeBlock>(&read.blocks[2]);
  ASSERT_NE(lattice, nullptr);
  EXPECT_EQ(lattice->source.file, "scene.toml");
  EXPECT_EQ(lattice->source.line, 35u);  // kBase has 34 lines
  EXPECT_EQ(lattice->source.where, "particles.lattice[0]");
  EXPECT_EQ(lattice->fill.count, std::optional<std::size_t>(30));
  ASSERT_NE(std::get_if<packing::RandomBlock>(&read.blocks[3]), nullptr);

  const packing::SceneConfig placed = packing::place_particles(read);
  EXPECT_TRUE(placed.blocks.empty());
  ASSERT_EQ(placed.particles.size(), 52u);
  // The generators directly, from the same seed, in the same order.
  std::mt19937_64 rng(read.seed);
  std::vector<Vec3> centres{{0.01, 0.01, 0.01}, {0.01, 0.01, 0.02}};
  std::vector<double> radii{0.0025, 0.001};
  for (const Vec3& x : packing::fill_lattice(lattice->fill, rng)) centres.push_back(x), radii.push_back(0.002);
  const auto random = packing::insert_random(read.box, centres, radii,
                                             std::get<packing::RandomBlock>(read.blocks[3]).insertion, rng);
  ASSERT_TRUE(random.complete);
  centres.insert(centres.end(), random.centres.begin(), random.centres.end());
  EXPECT_EQ(placed.particles.position_m, centres);
  EXPECT_EQ(placed.particles.velocity_m_s.back(), (Vec3{0, 0, -0.5}));
  EXPECT_EQ(placed.particles.mass_kg[2], dem::sphere_mass(0.002, 2500.0));
  // place_scene_particles is pure: the same generator state, the same particles.
  std::mt19937_64 again(read.seed);
  EXPECT_EQ(packing::place_scene_particles(read, again).position_m, centres);
}

// A block that does not fit is refused naming the scene file and the block's line: a lattice by
// the reader (the geometry decides), random insertion when placed (PlacementError, which the CLI
// prints as the reader's InputError).
TEST(SceneToml, BlockThatDoesNotFitNamesFileAndLine) {
  const std::string lattice = kBase + "[[particles.lattice]]\nlo = [0, 0, 0.03]\nhi = [0.05, 0.05, 0.04]\nspacing = 0.006\n"
                                      "radius = 0.002\ncount = 500\nmaterial = \"paper\"\n";
  const io::InputError e = refusal(lattice);
  EXPECT_EQ(e.line, 40u) << e.what();  // the count key
  EXPECT_EQ(e.message, "particles.lattice[0].count: the lattice has only 64 sites");
  const io::InputError none = refusal(edit("[[walls]]", "[[particles.lattice]]\nlo = [0, 0, 0.03]\nhi = [0.05, 0.05, 0.032]\n"
                                                        "spacing = 0.006\nradius = 0.002\nmaterial = \"paper\"\n[[walls]]"));
  EXPECT_EQ(none.line, 19u) << none.what();
  EXPECT_NE(none.message.find("particles.lattice[0]: the region [lo, hi] holds no lattice site"), std::string::npos);

  const std::string crowded = kBase + "[[particles.random]]\ncount = 5000\nradius = 0.004\nlo = [0, 0, 0.03]\n"
                                      "hi = [0.05, 0.05, 0.1]\nmax_attempts = 20000\nmaterial = \"paper\"\n";
  const packing::SceneConfig read = io::parse_scene_toml(crowded, "scene.toml");  // reading accepts it
  try {
    (void)packing::place_particles(read);
    ADD_FAILURE() << "5000 spheres of 8 mm fitted";
  } catch (const packing::PlacementError& p) {
    EXPECT_EQ(p.file, "scene.toml");
    EXPECT_EQ(p.line, 35u);
    EXPECT_EQ(p.message.rfind("particles.random[0]: placed only ", 0), 0u) << p.what();
    EXPECT_NE(p.message.find("of 5000 spheres in 20000 attempts; enlarge the region or lower count"), std::string::npos);
    EXPECT_EQ(std::string(p.what()), "scene.toml:35: " + p.message);
  }
  EXPECT_THROW(packing::SceneRun{read}, packing::PlacementError);
  EXPECT_THROW((void)io::build_simulation(read), std::logic_error);  // io places nothing
}

struct Refusal {
  std::string from, to;  // edit of the base scene
  std::size_t line;      // expected line
  std::string key;       // expected to appear in the message
  std::string allowed;   // expected to appear too (what is allowed)
};

TEST(SceneToml, RefusalsNameKeyAndLine) {
  const std::vector<Refusal> cases{
      {"dt = 5e-6", "dt = -1", 2, "simulation.dt", "> 0"},
      {"dt = 5e-6", "dtt = 5e-6", 2, "simulation.dtt", "allowed in [simulation]: dt"},
      {"steps = 100", "steps = 1.5", 3, "simulation.steps", "integer"},
      {"steps = 100", "steps = 100\ntime = 1", 4, "simulation.time", "not both"},
      {"gravity = [0, 0, -9.81]", "gravity = [0, -9.81]", 4, "simulation.gravity", "3 finite numbers"},
      {"periodic = \"xy\"", "periodic = \"xw\"", 8, "box.periodic", "x, y, z"},
      {"hi = [0.05, 0.05, 0.1]", "hi = [0.05, 0.05, -0.1]", 7, "box.hi", "exceed"},
      {"poisson_ratio = 0.4", "poisson_ratio = 0.6", 9, "materials.paper", "(-1, 0.5)"},
      {"density = 2500", "density = 2500\ncolour = 1", 15, "materials.paper.colour", "allowed in [materials.paper]"},
      {"frozen = true", "frozen = 1", 16, "groups.bed.frozen", "true or false"},
      {"exclude = [\"fines\"]", "exclude = [\"ghosts\"]", 18, "groups.fines.exclude", "no group named 'ghosts'"},
      {"axis = \"z\"", "axis = \"w\"", 20, "walls[0].axis", "x, y, z"},
      {"side = \"lo\"", "side = \"below\"", 21, "walls[0].side", "lo, hi"},
      {"axis = \"z\"", "axis = \"x\"", 19, "walls[0]", "periodic"},
      {"material = \"paper\"\n[[particles", "material = \"stone\"\n[[particles", 23, "walls[0].material", "defined: paper"},
      {"radius = 0.0025", "radius = 0", 26, "particles.sphere[0].radius", "> 0"},
      {"group = \"bed\"", "group = \"bedd\"", 28, "particles.sphere[0].group", "defined: all, bed, fines"},
      {"velocity = [0, 0, -1]", "speed = 1", 31, "particles.sphere[1].speed", "allowed in [particles.sphere[1]]"},
      {"position = [0.01, 0.01, 0.02]", "position = [0.01, 0.01, 0.2]", 30, "particles.sphere[1].position", "outside the box"},
      {"[box]", "[boxx]", 5, "boxx", "allowed at the top level"},
      {"dt = 5e-6", "dt = 5e-6 oops", 2, "not valid TOML", ""},
      {"dt = 5e-6", "dt = 5e-6\nmax_time_step_fraction = 1.5", 3, "simulation.max_time_step_fraction", "(0, 1]"},
  };
  for (const auto& c : cases) {
    const io::InputError e = refusal(edit(c.from, c.to));
    EXPECT_EQ(e.file, "scene.toml");
    EXPECT_EQ(e.line, c.line) << e.what();
    EXPECT_NE(e.message.find(c.key), std::string::npos) << e.what();
    EXPECT_NE(e.message.find(c.allowed), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("scene.toml:" + std::to_string(c.line) + ":", 0), 0u) << e.what();
  }
}

TEST(SceneToml, MissingPiecesAreNamed) {
  EXPECT_NE(refusal(edit("steps = 100\n", "")).message.find("steps"), std::string::npos);
  EXPECT_NE(refusal(edit("[box]\nlo = [0, 0, 0]\n", "[box]\n")).message.find("box.lo"), std::string::npos);
  EXPECT_NE(refusal(edit("friction = 0.5\n", "")).message.find("materials.paper.friction"), std::string::npos);
  // The engine's own checks (here the time-step guard) name the scene file.
  const packing::SceneConfig s = io::parse_scene_toml(edit("dt = 5e-6", "dt = 1e-3"), "scene.toml");
  try {
    (void)io::build_simulation(packing::place_particles(s));
    ADD_FAILURE() << "dt = 1e-3 accepted";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.file, "scene.toml");
  }
}

// contact_model is any law registered in contact/laws.hpp, with the keys that law declares.
TEST(SceneToml, ContactModelIsARegisteredLawWithItsKeys) {
  const auto parsed = [](const std::string& keys) {
    return io::parse_scene_toml(edit("gravity = [0, 0, -9.81]", "gravity = [0, 0, -9.81]\n" + keys), "scene.toml");
  };
  EXPECT_EQ(contact::law_name(parsed("").config.law), "hertz_mindlin");
  const auto linear = parsed("contact_model = \"linear\"\nk_n = 1e4");
  ASSERT_EQ(contact::law_name(linear.config.law), "linear");
  EXPECT_EQ(std::get<contact::LinearLaw::Parameters>(linear.config.law).normal_stiffness_n_m, 1e4);
  EXPECT_EQ(std::get<contact::LinearLaw::Parameters>(linear.config.law).tangential_stiffness_n_m, -1.0);
  const auto hooke = parsed("contact_model = \"hooke_viscous\"\nk_n = 2e4\ngamma_n = 0.05\nk_t = 5000");
  ASSERT_EQ(contact::law_name(hooke.config.law), "hooke_viscous");
  const auto& q = std::get<contact::HookeViscousLaw::Parameters>(hooke.config.law);
  EXPECT_EQ(q.normal_stiffness_n_m, 2e4);
  EXPECT_EQ(q.normal_damping_n_s_m, 0.05);
  EXPECT_EQ(q.tangential_stiffness_n_m, 5000.0);

  const auto message = [](const std::string& keys) {
    try {
      (void)io::parse_scene_toml(edit("gravity = [0, 0, -9.81]", "gravity = [0, 0, -9.81]\n" + keys), "scene.toml");
    } catch (const io::InputError& e) {
      return std::string(e.what());
    }
    return std::string("not refused");
  };
  EXPECT_NE(message("k_n = 1e4").find("simulation.k_n: only for contact_model = \"linear\" or \"hooke_viscous\""),
            std::string::npos)
      << message("k_n = 1e4");
  EXPECT_NE(message("contact_model = \"linear\"\nk_n = 1e4\ngamma_n = 1").find("only for contact_model = \"hooke_viscous\""),
            std::string::npos);
  EXPECT_NE(message("contact_model = \"hooke_viscous\"\nk_n = 1e4").find("simulation.gamma_n: required key missing"),
            std::string::npos);
  EXPECT_NE(message("contact_model = \"hooke\"").find("allowed: hertz_mindlin, linear, hooke_viscous"),
            std::string::npos);
}
