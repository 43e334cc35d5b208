#pragma once
// Everything `poresift throats` reports about a bed, composed from the throat analysis and the
// bed's statistics: the study that Figs. 4, 5, 6, 11, 12 and 14 of the paper are made of.
#include <array>
#include <vector>

#include "poresift/bed/bed.hpp"
#include "poresift/bed/statistics.hpp"
#include "poresift/run/control.hpp"
#include "poresift/study/table.hpp"
#include "poresift/throats/analysis.hpp"
#include "poresift/throats/passing.hpp"

namespace poresift::study {

struct ThroatStudyOptions {
  throats::AnalysisOptions analysis;
  std::vector<double> R_grid = throats::R_grid();
  // Contacts: pairs with overlap delta > -gap tolerance (the analysis's contact_tolerance_D).
  // The overlap PDF is of delta/D over [0, overlap_pdf_max] in overlap_pdf_bins bins.
  double overlap_pdf_max = 0.0;  // 0: the largest overlap found (at least 1e-3)
  std::size_t overlap_pdf_bins = 50;
};

struct ThroatStudy {
  std::size_t n_spheres = 0;
  throats::ThroatAnalysis analysis;
  double packing_fraction = 0.0;  // in the analysed slab
  double coordination = 0.0;      // mean contacts per sphere centred in the slab
  std::size_t n_contacts = 0;     // contacts of spheres... with midpoint in the slab
  double mean_overlap_over_D = 0.0;  // over contacts with delta > 0 in the slab
  double max_overlap_over_D = 0.0;
  std::vector<double> overlaps_over_D;  // delta/D > 0 of the contacts in the slab
  bed::Histogram overlap_pdf;
  std::vector<double> R;
  std::vector<double> Pp;
  double full_passage_R = 0.0;  // P_p = 1 for R above it; +inf when any throat is closed
  double R_at_Pp_0999 = 0.0;
  double R_at_Pp_09999 = 0.0;  // beside the strict maximum: the narrowest throat of ~1e5 grows with the sample
  std::size_t closed_throats = 0;
  std::array<double, 4> configuration_frequencies{};  // LLL, SLL, SSL, SSS
  std::array<std::size_t, 3> kinds{};                  // apollonius, edge, clipped
  std::size_t throats_in_contact = 0;
  // Kept for queries at any R.
  throats::PassingProbability passing;

  double Pp_at(double size_ratio) const noexcept { return passing.at(size_ratio); }
};

ThroatStudy run_throat_study(const bed::Bed& bed, const ThroatStudyOptions& options = {});

// The throat study in the shape of the library's runs (run/control.hpp). It cannot be stopped
// inside the tessellation (CGAL's), only before it; it takes seconds for 10^5 spheres, and keeps
// no state worth a checkpoint.
class ThroatStudyRun {
 public:
  // Refuses (std::invalid_argument, saying why) a bed of fewer than 4 spheres, or one whose
  // excluded bands at the floor and the free surface leave nothing to analyse.
  ThroatStudyRun(bed::Bed bed, ThroatStudyOptions options);
  // progress: "tessellating", then "analysed" with the throat count.
  run::Outcome run(const run::ProgressCallback& progress = {}, const run::StopToken& stop = {});
  bool finished() const noexcept { return result_.n_spheres > 0; }
  const ThroatStudy& result() const noexcept { return result_; }
  const ThroatStudyOptions& config() const noexcept { return options_; }
  const bed::Bed& bed() const noexcept { return bed_; }

 private:
  bed::Bed bed_;
  ThroatStudyOptions options_;
  ThroatStudy result_;
};

// Tables for writers and plots.
Table passing_probability_table(const ThroatStudy& s);  // R, Pp
Table overlap_pdf_table(const ThroatStudy& s);          // overlap_over_D (bin centre), pdf, count
// The throat-size CDF: the fraction of throats with d_p/D <= x, on x = 0, 0.001, ..., 0.6
// (closed throats have d_p = 0).
Table throat_size_cdf_table(const ThroatStudy& s);      // dp_over_D, cdf

}  // namespace poresift::study
