#pragma once
// The report of `poresift reproduce`: for each figure of the paper, our pictures, every number the
// paper states about it beside ours with the difference and a verdict against a stated
// tolerance, the qualitative claims checked, and a short explanation wherever we differ. Plain
// data; io/report.hpp writes it as Markdown, HTML and JSON.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace poresift::study {

enum class Verdict { agrees, differs, not_compared };

// Whose statement a row checks. The headline counts the paper's numbers and claims only; our own
// consistency checks (the servo held P, force balance, what a scheme or a criterion changes, a
// hypothesis about the paper's setup) are counted apart, so that they cannot pad the tally.
enum class Origin { paper, check };

// A 95 % interval of ours: binomial (Wilson) for a fraction of fines or of throats, the range
// over seeds for other replicated quantities. lo/hi NaN: none.
struct Interval {
  double lo = std::numeric_limits<double>::quiet_NaN();
  double hi = std::numeric_limits<double>::quiet_NaN();
  std::string basis;  // e.g. "binomial 95 %, n = 30000"
  bool present() const noexcept { return !std::isnan(lo) && !std::isnan(hi); }
};

// Wilson's 95 % interval of a binomial fraction observed in n trials (the normal approximation
// fails near 0 and 1, where the paper's trapped fractions lie). `what` names the trials.
inline Interval wilson_interval(double fraction, double n, const std::string& what) {
  Interval i;
  if (!(n > 0.0) || !std::isfinite(fraction)) return i;
  constexpr double z = 1.959963984540054;
  const double z2n = z * z / n;
  const double centre = (fraction + 0.5 * z2n) / (1.0 + z2n);
  const double half = z * std::sqrt(fraction * (1.0 - fraction) / n + 0.25 * z2n / n) / (1.0 + z2n);
  i.lo = std::max(0.0, centre - half);
  i.hi = std::min(1.0, centre + half);
  i.basis = "binomial 95 %, n = " + std::to_string(static_cast<long long>(n)) + " " + what;
  return i;
}

// The same quantity under another reading of the paper or another estimator (e.g. the servo
// force reading of Sec. 3, or the strict maximum beside R at P_p = 0.999), shown beside ours and
// judged with the same tolerance, never counted in the tally.
struct Alternative {
  std::string label;
  double value = std::numeric_limits<double>::quiet_NaN();
  Interval interval;
};

// One number the paper states, and ours. paper or ours NaN: not compared (a number the paper
// gives without a counterpart here, or one this run did not compute, e.g. in --quick).
struct ReportNumber {
  std::string quantity;  // what it is, e.g. "P_p(R = 6), w = 0 bed"
  double paper = std::numeric_limits<double>::quiet_NaN();
  double ours = std::numeric_limits<double>::quiet_NaN();
  double tolerance = 0.0;  // |ours - paper| allowed for "agrees"
  std::string unit;        // "" for dimensionless
  std::string note;        // why they differ, where they do
  std::string tolerance_reason;  // why the tolerance is what it is
  Origin origin = Origin::paper;
  Interval interval;               // of ours
  std::vector<double> replicates;  // ours per seed (bed seed x release seed), when replicated
  std::vector<Alternative> alternatives;

  Verdict verdict() const noexcept {
    if (std::isnan(paper) || std::isnan(ours)) return Verdict::not_compared;
    return std::abs(ours - paper) <= tolerance ? Verdict::agrees : Verdict::differs;
  }
};

// A qualitative statement of the paper (or a trend it implies), checked on our results.
struct ReportClaim {
  std::string claim;     // e.g. "P_p(R = 6) < 1 = P_p(R = 7) in a monodisperse bed"
  bool holds = false;
  std::string evidence;  // the numbers that decide it
  Origin origin = Origin::paper;
};

struct ReportSection {
  std::string id;     // "fig02", stable, for machines
  std::string title;  // "Fig. 2: R_t vs size half-width w"
  std::vector<std::string> figures;  // PNG paths relative to the report's directory
  std::vector<std::string> data;     // CSV paths relative to the report's directory
  std::vector<ReportNumber> numbers;
  std::vector<ReportClaim> claims;
  std::string discussion;  // where and why we differ, in a few sentences
  double wall_time_s = 0.0;
  bool cached = false;     // reused from an earlier run
};

struct Report {
  std::string title;
  bool quick = false;
  std::string machine;  // a line about where it ran
  std::vector<ReportSection> sections;
  double wall_time_s = 0.0;
};

// The paper's numbers and claims (the headline), and our own checks apart.
struct ReportTotals {
  int numbers_agree = 0, numbers_differ = 0, numbers_not_compared = 0;
  int claims_hold = 0, claims_fail = 0;
  int checks_hold = 0, checks_fail = 0, checks_not_compared = 0;  // check numbers and check claims together
};

inline ReportTotals totals(const Report& r) noexcept {
  ReportTotals t;
  for (const auto& s : r.sections) {
    for (const auto& n : s.numbers) {
      const bool paper = n.origin == Origin::paper;
      switch (n.verdict()) {
        case Verdict::agrees: ++(paper ? t.numbers_agree : t.checks_hold); break;
        case Verdict::differs: ++(paper ? t.numbers_differ : t.checks_fail); break;
        case Verdict::not_compared: ++(paper ? t.numbers_not_compared : t.checks_not_compared); break;
      }
    }
    for (const auto& c : s.claims) {
      if (c.origin == Origin::paper) (c.holds ? t.claims_hold : t.claims_fail)++;
      else (c.holds ? t.checks_hold : t.checks_fail)++;
    }
  }
  return t;
}

}  // namespace poresift::study
