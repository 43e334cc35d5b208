#include "poresift/study/throat_study.hpp"

#include <algorithm>
#include <cmath>

#include <stdexcept>

#include <fmt/format.h>

#include "poresift/bed/contacts.hpp"

namespace poresift::study {

ThroatStudyRun::ThroatStudyRun(bed::Bed bed, ThroatStudyOptions options)
    : bed_(std::move(bed)), options_(std::move(options)) {
  if (bed_.size() < 4)
    throw std::invalid_argument(fmt::format("the bed has {} spheres; a tessellation needs at least 4", bed_.size()));
  if (!bed_.box.periodic[2]) {
    const double height = (bed::bed_top(bed_) - bed::bed_bottom(bed_)) / bed_.reference_diameter();
    const auto& a = options_.analysis;
    if (height <= a.exclude_bottom_D + a.exclude_top_D)
      throw std::invalid_argument(fmt::format(
          "the excluded bands ({} D at the bottom, {} D at the top) leave nothing of a bed {:.3g} D high",
          a.exclude_bottom_D, a.exclude_top_D, height));
  }
}

run::Outcome ThroatStudyRun::run(const run::ProgressCallback& progress, const run::StopToken& stop) {
  if (finished()) return run::Outcome::finished;
  if (stop.requested()) return run::Outcome::stopped;
  if (progress) progress({0.0, fmt::format("{} spheres; tessellating", bed_.size())});
  result_ = run_throat_study(bed_, options_);
  if (progress) progress({1.0, fmt::format("{} throats analysed", result_.analysis.throats.size())});
  return run::Outcome::finished;
}

ThroatStudy run_throat_study(const bed::Bed& bed, const ThroatStudyOptions& options) {
  ThroatStudy s;
  s.n_spheres = bed.size();
  s.analysis = throats::analyze_throats(bed, options.analysis);
  const auto& a = s.analysis;
  const double D = a.reference_diameter_m;

  s.packing_fraction = bed.box.periodic[2] ? bed::packing_fraction(bed) : bed::packing_fraction(bed, a.z_lo, a.z_hi);

  const auto contacts = bed::find_contacts(bed, options.analysis.contact_tolerance_D * D);
  s.coordination = bed::coordination(bed, contacts, a.z_lo, a.z_hi).mean;
  for (const auto& c : contacts) {
    const double z_mid = bed.position[c.i].z + 0.5 * c.branch.z;
    if (!bed.box.periodic[2] && (z_mid < a.z_lo || z_mid > a.z_hi)) continue;
    ++s.n_contacts;
    if (c.overlap_m > 0.0) s.overlaps_over_D.push_back(c.overlap_m / D);
  }
  if (!s.overlaps_over_D.empty()) {
    double sum = 0.0;
    for (double d : s.overlaps_over_D) sum += d;
    s.mean_overlap_over_D = sum / static_cast<double>(s.overlaps_over_D.size());
    s.max_overlap_over_D = *std::max_element(s.overlaps_over_D.begin(), s.overlaps_over_D.end());
  }
  const double pdf_max = options.overlap_pdf_max > 0.0 ? options.overlap_pdf_max : std::max(1e-3, s.max_overlap_over_D);
  s.overlap_pdf = bed::histogram(s.overlaps_over_D, options.overlap_pdf_bins, 0.0, pdf_max);

  s.passing = throats::PassingProbability(a);
  const throats::PassingProbability& pp = s.passing;
  s.R = options.R_grid;
  s.Pp = pp.at(s.R);
  s.full_passage_R = pp.full_passage_R();
  s.R_at_Pp_0999 = pp.R_at(0.999);
  s.R_at_Pp_09999 = pp.R_at(0.9999);
  s.closed_throats = pp.closed();
  s.configuration_frequencies = throats::configuration_frequencies(a);
  for (const auto& t : a.throats) {
    ++s.kinds[static_cast<int>(t.kind)];
    s.throats_in_contact += t.in_contact ? 1 : 0;
  }
  return s;
}

Table passing_probability_table(const ThroatStudy& s) {
  Table t{{"R", "Pp"}, {}};
  for (std::size_t i = 0; i < s.R.size(); ++i) t.rows.push_back({s.R[i], s.Pp[i]});
  return t;
}

Table overlap_pdf_table(const ThroatStudy& s) {
  Table t{{"overlap_over_D", "pdf", "count"}, {}};
  const auto& h = s.overlap_pdf;
  const double width = (h.hi - h.lo) / static_cast<double>(h.density.size());
  for (std::size_t i = 0; i < h.density.size(); ++i) {
    t.rows.push_back({h.lo + (static_cast<double>(i) + 0.5) * width, h.density[i], static_cast<double>(h.counts[i])});
  }
  return t;
}

Table throat_size_cdf_table(const ThroatStudy& s) {
  // d_p/D = 1/R_throat: the open throats' values in ascending order are the reversed R list.
  std::vector<double> dp;
  const auto& ratios = s.passing.sorted_size_ratios();
  dp.reserve(ratios.size());
  for (auto it = ratios.rbegin(); it != ratios.rend(); ++it) dp.push_back(1.0 / *it);
  const double total = static_cast<double>(s.analysis.throats.size());
  Table t{{"dp_over_D", "cdf"}, {}};
  for (int i = 0; i <= 600; ++i) {
    const double x = 0.001 * i;
    const auto open_below = std::upper_bound(dp.begin(), dp.end(), x) - dp.begin();
    t.rows.push_back({x, total > 0 ? (static_cast<double>(open_below) + static_cast<double>(s.closed_throats)) / total : 0.0});
  }
  return t;
}

}  // namespace poresift::study
