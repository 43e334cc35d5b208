// The plan of `poresift reproduce` (study/paper_plan.hpp, io/paper_plan.hpp): the expression and
// condition language, reference checking, the TOML reader's errors, recipe derivation, and the
// shipped studies/paper.toml.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <string>

#include "poresift/io/bed_config.hpp"
#include "poresift/io/paper_plan.hpp"
#include "poresift/study/paper_plan.hpp"

namespace {

using namespace poresift;

study::QuantityLookup table(std::map<std::string, double> values) {
  return [values](std::string_view ref) -> std::optional<double> {
    const auto it = values.find(std::string(ref));
    if (it == values.end()) return std::nullopt;
    return it->second;
  };
}

TEST(PaperPlanExpression, ArithmeticPrecedenceFunctionsAndReferences) {
  const auto q = table({{"a:Pp(6)", 0.88}, {"b-w0.2:x", 2.0}});
  EXPECT_DOUBLE_EQ(study::evaluate_expression("1 + 2 * 3", q), 7.0);
  EXPECT_DOUBLE_EQ(study::evaluate_expression("(1 + 2) * 3 - -1", q), 10.0);
  EXPECT_DOUBLE_EQ(study::evaluate_expression("2 / 3", q), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(study::evaluate_expression("abs({a:Pp(6)} - 1)", q), 1.0 - 0.88);
  EXPECT_DOUBLE_EQ(study::evaluate_expression("max(1, {b-w0.2:x}, 1.5e0) + min(3, 4)", q), 5.0);
  EXPECT_DOUBLE_EQ(study::evaluate_expression("log10(1e3)", q), 3.0);
  EXPECT_TRUE(std::isinf(study::evaluate_expression("inf", q)));
  // A reference without a value is an error that names it.
  try {
    study::evaluate_expression("{c:y} + 1", q);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("{c:y}"), std::string::npos) << e.what();
  }
}

TEST(PaperPlanExpression, SyntaxErrorsSayWhereAndWhat) {
  const auto offset_of = [](const char* text) -> std::size_t {
    try {
      study::check_syntax(text, false);
    } catch (const study::ExpressionError& e) {
      return e.offset;
    }
    return 999;
  };
  EXPECT_EQ(offset_of("1 + sqrt(2)"), 4u);  // unknown function
  EXPECT_EQ(offset_of("{a:b"), 0u);         // unclosed reference
  EXPECT_EQ(offset_of("{ab}"), 0u);         // no CASE:QUANTITY
  EXPECT_EQ(offset_of("1 2"), 2u);          // trailing text
  EXPECT_EQ(offset_of("(1 + 2"), 6u);       // missing ')'
  EXPECT_EQ(offset_of("abs(1, 2)"), 0u);    // abs takes one argument
  EXPECT_EQ(offset_of("1 + {a:b}"), 999u);  // fine
  EXPECT_THROW(study::check_syntax("1 + 1", true), study::ExpressionError);  // no comparison
}

TEST(PaperPlanCondition, ChainsHoldPairwiseAndWriteTheirEvidence) {
  const auto q = table({{"r:t6", 0.9}, {"r:t7", 0.4}, {"r:t8", 0.1}});
  const auto holds = study::evaluate_condition("{r:t6} > {r:t7} > {r:t8} >= 0", q);
  EXPECT_TRUE(holds.holds);
  EXPECT_NE(holds.evidence.find("0.9 > 0.4 > 0.1 >= 0"), std::string::npos) << holds.evidence;
  EXPECT_NE(holds.evidence.find("r:t7 = 0.4"), std::string::npos) << holds.evidence;
  // One failing link fails the chain.
  EXPECT_FALSE(study::evaluate_condition("{r:t6} > {r:t8} > {r:t7}", q).holds);
  EXPECT_TRUE(study::evaluate_condition("{r:t6} == 0.9", q).holds);
  EXPECT_FALSE(study::evaluate_condition("{r:t6} < 0.9", q).holds);
  EXPECT_TRUE(study::evaluate_condition("{r:t6} <= 0.9", q).holds);
  EXPECT_TRUE(study::evaluate_condition("inf > 1e300", q).holds);
  EXPECT_EQ(study::references("{r:t6} > abs({r:t7} - {x:Pp(6.5)})"),
            (std::vector<std::string>{"r:t6", "r:t7", "x:Pp(6.5)"}));
}

const char* kPlan = R"(
[quick]
bed_particles = 300
[[bed]]
name = "ls-a"
recipe = "RECIPE"
[[bed]]
name = "ls-b"
recipe = "RECIPE"
packing_from = "ls-a"
set = { "compression.pressure" = 2e3, "bed.particles" = 500 }
[[fines]]
name = "f1"
bed = "ls-b"
R = 8
time = 1.25
[[section]]
id = "fig11"
title = "t"
[[section.figure]]
kind = "passing"
file = "f.png"
cases = ["ls-a", "ls-b"]
[[section.number]]
quantity = "q"
ours = "{ls-a:Pp(7)}"
paper = 0.9
tolerance = 0.1
[[section.claim]]
claim = "c"
holds = ["{f1:trapped_fraction} < 1", "{ls-a:Pp_maxdiff(ls-b)} < 0.05"]
)";

std::filesystem::path recipe() { return std::filesystem::path(PORESIFT_SOURCE_DIR) / "studies/beds/ls-E1e9-P1e3.toml"; }

std::string plan_text(std::string text) {
  for (std::size_t at; (at = text.find("RECIPE")) != std::string::npos;) text.replace(at, 6, recipe().string());
  return text;
}

io::InputError plan_error(const std::string& text) {
  try {
    io::parse_paper_plan(text, "plan.toml");
  } catch (const io::InputError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return io::InputError("plan.toml", 0, "");
}

std::size_t line_of(const std::string& text, const std::string& needle) {
  const std::size_t at = text.find(needle);
  return static_cast<std::size_t>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n')) + 1;
}

std::string edit(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(PaperPlanToml, ReadsCasesSectionsAndOverrides) {
  const study::PaperPlan p = io::parse_paper_plan(plan_text(kPlan), "plan.toml");
  EXPECT_EQ(p.quick.bed_particles, 300u);
  ASSERT_EQ(p.beds.size(), 2u);
  EXPECT_EQ(p.beds[1].packing_from, "ls-a");
  EXPECT_DOUBLE_EQ(p.beds[1].overrides.at("compression.pressure"), 2e3);
  ASSERT_EQ(p.fines.size(), 1u);
  EXPECT_DOUBLE_EQ(p.fines[0].R, 8.0);
  EXPECT_DOUBLE_EQ(p.fines[0].time_s, 1.25);
  ASSERT_EQ(p.sections.size(), 1u);
  EXPECT_EQ(p.sections[0].figures[0].cases.size(), 2u);
  EXPECT_EQ(p.sections[0].claims[0].conditions.size(), 2u);
}

TEST(PaperPlanToml, RefusesWhatIsWrongAtItsLine) {
  const std::string good = plan_text(kPlan);
  struct Case {
    std::string from, to, needle, message;
  };
  const std::vector<Case> cases{
      {"bed_particles = 300", "bed_particle = 300", "bed_particle ", "unknown key 'quick.bed_particle'"},
      {"ours = \"{ls-a:Pp(7)}\"", "ours = \"{ls-c:Pp(7)}\"", "ours = ", "no bed or fines case is named 'ls-c'"},
      {"ours = \"{ls-a:Pp(7)}\"", "ours = \"{ls-a:trapped_fraction}\"", "ours = ", "not a quantity of a bed case"},
      {"ours = \"{ls-a:Pp(7)}\"", "ours = \"{ls-a:Pp}\"", "ours = ", "Pp needs an argument"},
      {"ours = \"{ls-a:Pp(7)}\"", "ours = \"{ls-a:Pp(7)\"", "ours = ", "without its '}'"},
      {"{ls-a:Pp_maxdiff(ls-b)}", "{ls-a:Pp_maxdiff(f1)}", "holds = ", "no bed case is named 'f1'"},
      {"name = \"ls-b\"", "name = \"ls-a\"", "name = \"ls-a\"\nrecipe = \"" + recipe().string() + "\"\npacking_from", "is used twice"},
      {"packing_from = \"ls-a\"", "packing_from = \"ls-b\"", "packing_from", "another bed case that grows its own packing"},
      {"bed = \"ls-b\"", "bed = \"nope\"", "bed = \"nope\"", "no [[bed]] is named 'nope'"},
      {"cases = [\"ls-a\", \"ls-b\"]", "cases = [\"ls-a\", \"f1\"]", "cases = ", "no [[bed]] case is named 'f1'"},
      {"file = \"f.png\"", "file = \"dir/f.png\"", "file = ", "without a directory"},
      {"kind = \"passing\"", "kind = \"pie\"", "kind = ", "'pie' is not allowed"},
      {"tolerance = 0.1", "tolerance = -0.1", "tolerance = ", "must be >= 0"},
      {"R = 8", "R = 0.5", "R = 0.5", "must be in (1, 1e+06]"},
  };
  for (const auto& c : cases) {
    const std::string text = edit(good, c.from, c.to);
    const io::InputError e = plan_error(text);
    EXPECT_NE(e.message.find(c.message), std::string::npos) << c.to << " -> " << e.message;
    EXPECT_EQ(e.line, line_of(text, c.needle)) << c.to << " -> " << e.message;
  }
  EXPECT_NE(plan_error("[quick]\n").message.find("no [[section]]"), std::string::npos);
  EXPECT_GT(plan_error("[[bed]\n").line, 0u);  // TOML syntax: with its line
}

TEST(PaperPlanToml, DerivedRecipeCarriesOverridesAndThePacking) {
  const study::PaperPlan p = io::parse_paper_plan(plan_text(kPlan), "plan.toml");
  const std::string text = io::derived_bed_recipe(p.beds[1], "../ls-a-0123/packing.csv");
  const packing::BedRecipe c = io::parse_bed_config(text, "/cache/ls-b/recipe.toml");
  EXPECT_DOUBLE_EQ(c.compression.pressure_pa, 2e3);
  EXPECT_EQ(c.compression.particles, 500u);  // an integer key stays an integer
  EXPECT_EQ(c.packing, std::filesystem::path("/cache/ls-b/../ls-a-0123/packing.csv"));
  // Everything else is the recipe's.
  const packing::BedRecipe original = io::read_bed_config(recipe());
  EXPECT_DOUBLE_EQ(c.compression.side_over_D, original.compression.side_over_D);
  EXPECT_DOUBLE_EQ(c.compression.material.youngs_modulus_pa, original.compression.material.youngs_modulus_pa);
  study::BedCase bad = p.beds[1];
  bad.overrides["nosuch.key"] = 1.0;
  EXPECT_THROW(io::derived_bed_recipe(bad, ""), io::InputError);
}

// Realisations, our own checks, other readings, and a paper number that cannot be compared.
TEST(PaperPlanToml, ReadsSeedsChecksReadingsAndUncomparableNumbers) {
  std::string text = plan_text(kPlan);
  text = edit(text, "packing_from = \"ls-a\"", "packing_from = \"ls-a\"\nseeds = 2");
  text = edit(text, "time = 1.25", "time = 1.25\nseeds = 3\ntrap_window = 0.2\nlimit_force = false\nbed_youngs = 1e9\nbed_poisson = 0.3");
  text = edit(text, "tolerance = 0.1", "tolerance = 0.1\ntolerance_reason = \"why\"\ncheck = true\n"
                                       "also = { \"servo force\" = \"{ls-b:Pp(7)}\" }\n"
                                       "[[section.number]]\nquantity = \"u\"\npaper = 3\nnot_compared = \"no counterpart\"");
  text = edit(text, "claim = \"c\"", "claim = \"c\"\ncheck = true");
  const study::PaperPlan p = io::parse_paper_plan(text, "plan.toml");
  EXPECT_EQ(p.beds[0].seeds, 1u);
  EXPECT_EQ(p.beds[1].seeds, 2u);
  EXPECT_EQ(p.fines[0].seeds, 3u);
  EXPECT_DOUBLE_EQ(p.fines[0].trap_window_s, 0.2);
  EXPECT_FALSE(p.fines[0].limit_force);
  EXPECT_DOUBLE_EQ(p.fines[0].bed_youngs_Pa, 1e9);
  EXPECT_DOUBLE_EQ(p.fines[0].bed_poisson, 0.3);
  const auto& numbers = p.sections[0].numbers;
  ASSERT_EQ(numbers.size(), 2u);
  EXPECT_TRUE(numbers[0].check);
  EXPECT_EQ(numbers[0].tolerance_reason, "why");
  ASSERT_EQ(numbers[0].alternatives.size(), 1u);
  EXPECT_EQ(numbers[0].alternatives[0].label, "servo force");
  EXPECT_EQ(numbers[1].not_compared, "no counterpart");
  EXPECT_TRUE(numbers[1].expression.empty());
  EXPECT_TRUE(p.sections[0].claims[0].check);
  // A reading is checked like ours; a number that cannot be compared has nothing to compute.
  EXPECT_NE(plan_error(edit(text, "{ls-b:Pp(7)}", "{ls-z:Pp(7)}")).message.find("no bed or fines case is named 'ls-z'"),
            std::string::npos);
  EXPECT_NE(plan_error(edit(text, "not_compared = \"no counterpart\"", "not_compared = \"x\"\nours = \"1\"")).message.find(
                "has no 'ours'"),
            std::string::npos);
  EXPECT_NE(plan_error(edit(text, "limit_force = false", "limit_force = 0")).message.find("true or false"), std::string::npos);
  EXPECT_NE(plan_error(edit(text, "bed_poisson = 0.3", "bed_poisson = 0.5")).message.find("[0, 0.5)"), std::string::npos);
  // A further realisation of a bed: its seed is the recipe's plus the offset.
  const packing::BedRecipe second = io::parse_bed_config(io::derived_bed_recipe(p.beds[1], "p.csv", 1), "/cache/r.toml");
  const packing::BedRecipe first = io::parse_bed_config(io::derived_bed_recipe(p.beds[1], "p.csv"), "/cache/r.toml");
  EXPECT_EQ(second.seed(), first.seed() + 1);
}

TEST(PaperPlanToml, TheShippedPlanIsValid) {
  const study::PaperPlan p = io::read_paper_plan(std::filesystem::path(PORESIFT_SOURCE_DIR) / "studies/paper.toml");
  EXPECT_GE(p.beds.size(), 21u);
  EXPECT_GE(p.fines.size(), 16u);
  // Every figure of the paper that needs a bed has its section.
  for (const char* id : {"fig03", "fig04", "fig05", "fig06", "fig07", "fig11", "fig12", "fig13", "fig14"}) {
    bool found = false;
    for (const auto& s : p.sections) found = found || s.id == id;
    EXPECT_TRUE(found) << id;
  }
  for (const auto& b : p.beds) {
    EXPECT_TRUE(std::filesystem::exists(b.recipe)) << b.recipe;
    EXPECT_NO_THROW(io::parse_bed_config(io::derived_bed_recipe(b, b.packing_from.empty() ? "" : "p.csv"), b.recipe)) << b.name;
  }
}

}  // namespace
