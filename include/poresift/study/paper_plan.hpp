#pragma once
// The plan of `poresift reproduce`: which beds and fines runs the paper needs, which figures are
// drawn from them, every number the paper states about each figure with the expression that
// computes ours, and the paper's qualitative claims as conditions on our results. The plan is
// data (studies/paper.toml, read by io/paper_plan.hpp), so that a number, a tolerance or a claim
// is changed without touching code, and a user can write a plan of their own.
//
// Quantities are named by references {CASE:QUANTITY} or {CASE:QUANTITY(ARG)}, e.g.
// {settled-w0:packing_fraction}, {settled-w0:Pp(6)}, {settled-w0-R6:trapped_fraction}; the
// runner (apps/poresift/cmd_reproduce.cpp) says what each quantity is. An expression combines
// them with numbers, + - * /, parentheses and abs/min/max/log10; a condition compares
// expressions with < <= > >= ==, chained like a < b < c (each neighbouring pair must hold).
// `inf` is +infinity (a P_p that never reaches 1 has its full-passage R at inf).
#include <cstddef>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace poresift::study {

// A bed recipe (studies/beds/*.toml) with optional overrides of its keys (dotted TOML paths,
// e.g. "compression.target_mean_overlap"), and optionally the Lubachevsky-Stillinger packing of
// another case to compress instead of growing one (the packing does not depend on E or P).
struct BedCase {
  std::string name;
  std::string label;  // for legends, e.g. "w = 0.2"
  std::filesystem::path recipe;
  std::map<std::string, double> overrides;
  std::string packing_from;  // a BedCase name, or empty
  // Realisations: seed k = 1..seeds of the recipe's [bed] seed (the first is the recipe's own).
  // A quantity of the case is the mean over them; the report lists each. A case with
  // packing_from takes the packing of the realisation with the same index.
  std::size_t seeds = 1;
};

// Fines released above a case's bed (`poresift percolate`).
struct FinesCase {
  std::string name;
  std::string label;
  std::string bed;  // a BedCase name
  double R = 7.0;
  double time_s = 1.5;
  std::size_t fines = 5000;
  std::string scheme = "synchronized";  // or "standard"
  double dt_s = 0.0;                    // 0: percolate's default (the paper's 5e-6 s)
  // Release seeds 1..seeds on every realisation of the bed: seeds x bed seeds runs, pooled.
  std::size_t seeds = 1;
  // What the sensitivity study varies (0 / unset: percolate's defaults).
  double trap_window_s = 0.0;
  double trap_displacement_over_D = 0.0;
  double layer_over_D = 0.0;
  bool limit_force = true;
  // The bed's own material in the fine-bed pairs (0: the fines' material, as in Sec. 2).
  double bed_youngs_Pa = 0.0;
  double bed_poisson = -1.0;  // < 0: the fines'
};

enum class FigureKind {
  passing,         // P_p(R) of beds, one curve each, R_t0 marked (Figs. 4, 6, 11, 14a)
  overlaps,        // overlap PDFs of beds (Figs. 12, 14b)
  configurations,  // LLL/SLL/SSL/SSS frequencies of beds, grouped bars (Fig. 5)
  snapshots,       // fines runs side by side: red dots and the depth curve (Figs. 3, 7, 13)
};

struct FigureSpec {
  FigureKind kind = FigureKind::passing;
  std::string file;                // PNG name inside the section's directory
  std::vector<std::string> cases;  // beds (passing, overlaps, configurations) or fines runs
  std::vector<std::string> dashed; // cases drawn dashed (passing)
  std::string title;
};

struct AlternativeSpec {
  std::string label;
  std::string expression;
};

struct NumberSpec {
  std::string quantity;
  std::string expression;  // ours; empty with `not_compared`
  double paper = 0.0;
  double tolerance = 0.0;
  std::string tolerance_reason;
  std::string unit;
  std::string note;
  std::string not_compared;  // why the paper's number has no counterpart here (then no expression)
  bool check = false;        // our own consistency check, not a number of the paper
  std::vector<AlternativeSpec> alternatives;  // other readings, shown beside ours
};

struct ClaimSpec {
  std::string claim;
  std::vector<std::string> conditions;  // all must hold
  bool check = false;  // our own consistency check, not a claim of the paper
};

struct SectionSpec {
  std::string id;  // "fig04"
  std::string title;
  std::vector<FigureSpec> figures;
  std::vector<NumberSpec> numbers;
  std::vector<ClaimSpec> claims;
  std::string discussion;
};

// --quick: every bed recipe at this many spheres (same box aspect and distribution), fines runs
// with this many fines, for time x time_factor.
struct QuickSizes {
  std::size_t bed_particles = 800;
  std::size_t fines = 500;
  double time_factor = 1.0;
};

struct PaperPlan {
  std::filesystem::path source;
  QuickSizes quick;
  std::vector<BedCase> beds;
  std::vector<FinesCase> fines;
  std::vector<SectionSpec> sections;

  const BedCase* bed(std::string_view name) const noexcept;
  const FinesCase* fines_case(std::string_view name) const noexcept;
};

// The quantities a reference may name (the runner computes them; docs/reproduce.md defines them).
// A bed case: packing_fraction, height (D), mean_overlap, max_overlap, median_overlap (delta/D of
// pair contacts), coordination, wall_pressure, stress_zz (Pa), pressure (applied, Pa),
// full_passage_R, R_at_Pp_0999, R_at_Pp_09999, n_throats, Rt_mean_overlap (Eq. 7 at the mean
// overlap), overlap_cv (std/mean of the pair overlaps), freq_LLL, freq_SLL, freq_SSL, freq_SSS, n_particles,
// force_balance_overlap, force_balance_overlap_trace (compressed beds: the estimates of
// packing/compression.hpp with the wall's P and with the measured mean stress tr(sigma)/3), and with an
// argument: Pp(R), overlap_fraction_above(delta/D), Pp_maxdiff(OTHER BED CASE) (the largest
// |P_p - P_p'| over R in [2, 16]).
// A fines case: trapped_fraction, passed_fraction, mean_depth (D below the free surface),
// mean_percolation_velocity, mean_descent_velocity (m/s), at_rest_fraction, slow_fraction, normal_preferred (1 when the depth
// distribution fits a normal better than a log-normal, else 0), fine_steps_per_second, n_fines.
inline constexpr std::string_view kBedQuantities[] = {
    "packing_fraction", "height", "mean_overlap", "max_overlap", "median_overlap", "coordination", "wall_pressure",
    "stress_zz", "pressure", "full_passage_R", "R_at_Pp_0999", "R_at_Pp_09999", "n_throats", "Rt_mean_overlap",
    "overlap_cv", "freq_LLL", "freq_SLL", "freq_SSL", "freq_SSS",
    "n_particles", "force_balance_overlap", "force_balance_overlap_trace", "Pp", "overlap_fraction_above", "Pp_maxdiff"};
inline constexpr std::string_view kFinesQuantities[] = {
    "trapped_fraction", "passed_fraction", "mean_depth", "mean_percolation_velocity", "mean_descent_velocity",
    "normal_preferred", "fine_steps_per_second", "n_fines", "at_rest_fraction", "slow_fraction"};

// A reference split: CASE, QUANTITY and the argument inside (...) (empty without one).
struct Reference {
  std::string case_name;
  std::string quantity;
  std::string argument;
};
// Throws std::invalid_argument saying what is wrong.
Reference split_reference(std::string_view reference);
// Empty when the reference names a case of the plan and a quantity of its kind with the right
// argument; otherwise what is wrong.
std::string check_reference(const PaperPlan& plan, std::string_view reference);

// A syntax error in an expression or condition: what is wrong and the offset in the text.
struct ExpressionError : std::runtime_error {
  ExpressionError(std::string message, std::size_t offset);
  std::size_t offset = 0;
};

// A reference's value; nullopt when it cannot be had (std::runtime_error from the evaluation,
// naming the reference).
using QuantityLookup = std::function<std::optional<double>(std::string_view reference)>;

// The references {...} of an expression or condition, in order (ExpressionError on bad syntax).
std::vector<std::string> references(std::string_view text);

double evaluate_expression(std::string_view expression, const QuantityLookup& lookup);

struct ConditionResult {
  bool holds = false;
  std::string evidence;  // the condition with every value written in, e.g. "0.87 < 1 (P_p...)"
};
ConditionResult evaluate_condition(std::string_view condition, const QuantityLookup& lookup);

// Checks the syntax of every expression and condition without evaluating (lookups return 1).
void check_syntax(std::string_view text, bool condition);

}  // namespace poresift::study
