#include "poresift/io/throat_study_output.hpp"

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "poresift/geometry/thresholds.hpp"
#include "json_support.hpp"
#include "poresift/io/csv.hpp"
#include "poresift/io/throats_csv.hpp"
#include "poresift/io/vtk.hpp"

namespace poresift::io {
namespace {

using detail::number_or_null;

}  // namespace

std::string throat_study_summary_json(const study::ThroatStudyRun& run, const ThroatStudyLabels& labels, int indent) {
  const study::ThroatStudy& s = run.result();
  const auto& a = s.analysis;
  const auto& options = run.config().analysis;
  nlohmann::json Pp_at = nlohmann::json::object();
  for (double r : labels.report_R) Pp_at[fmt::format("{:g}", r)] = s.Pp_at(r);
  nlohmann::json frequencies;
  for (auto c : throats::kConfigurations) {
    frequencies[std::string(throats::to_string(c))] = s.configuration_frequencies[static_cast<int>(c)];
  }
  nlohmann::json j{
      {"bed", labels.bed},
      {"n_spheres", s.n_spheres},
      {"n_throats", a.throats.size()},
      {"reference_diameter", a.reference_diameter_m},
      {"tessellation", a.tessellation == throats::Tessellation::weighted_delaunay ? "weighted_delaunay" : "delaunay"},
      {"region",
       {{"z_lo", a.z_lo}, {"z_hi", a.z_hi}, {"exclude_bottom_D", options.exclude_bottom_D}, {"exclude_top_D", options.exclude_top_D}}},
      {"packing_fraction", s.packing_fraction},
      {"coordination", number_or_null(s.coordination)},
      {"n_contacts", s.n_contacts},
      {"mean_overlap", s.mean_overlap_over_D},
      {"max_overlap", s.max_overlap_over_D},
      {"Rt_from_mean_overlap", number_or_null(thresholds::rt_of_overlap(s.mean_overlap_over_D))},
      {"closed_throats", s.closed_throats},
      {"full_passage_R", number_or_null(s.full_passage_R)},
      {"R_at_Pp_0999", number_or_null(s.R_at_Pp_0999)},
      {"R_at_Pp_09999", number_or_null(s.R_at_Pp_09999)},
      {"configuration_frequencies", frequencies},
      {"kinds", {{"apollonius", s.kinds[0]}, {"edge", s.kinds[1]}, {"clipped", s.kinds[2]}}},
      {"throats_in_contact", s.throats_in_contact},
      {"hidden_spheres", a.hidden_spheres},
      {"passing_probability", {{"R", s.R}, {"Pp", s.Pp}}},
  };
  if (!labels.report_R.empty()) j["Pp_at"] = Pp_at;
  return j.dump(indent);
}

void write_throat_study_outputs(const std::filesystem::path& dir, const study::ThroatStudyRun& run,
                                const ThroatStudyLabels& labels) {
  const study::ThroatStudy& s = run.result();
  const bed::Bed& bed = run.bed();
  write_throats_csv(dir / "throats.csv", bed, s.analysis);
  write_csv(dir / "passing_probability.csv", study::passing_probability_table(s),
            {fmt::format("passing probability P_p(R) of {}: fraction of {} throats with R_throat < R", labels.bed,
                         s.analysis.throats.size())});
  write_csv(dir / "throat_size_cdf.csv", study::throat_size_cdf_table(s),
            {fmt::format("throat-size CDF of {}: fraction of throats with d_p/D <= x (closed: d_p = 0)", labels.bed)});
  write_csv(dir / "overlap_pdf.csv", study::overlap_pdf_table(s),
            {fmt::format("PDF of contact overlaps delta/D of {} ({} overlapping contacts, mean {:.6g})", labels.bed,
                         s.overlaps_over_D.size(), s.mean_overlap_over_D)});
  write_spheres_vtp(dir / "bed.vtp", bed);
  std::vector<Vec3> centres;
  std::vector<double> radii, ratio, sealed, kind, configuration;
  for (const auto& t : s.analysis.throats) {
    centres.push_back(t.center);
    radii.push_back(t.radius_m);
    ratio.push_back(throats::size_ratio(t, s.analysis.reference_diameter_m));
    sealed.push_back(t.status == ThroatStatus::open ? 0.0 : 1.0);
    kind.push_back(static_cast<double>(t.kind));
    configuration.push_back(static_cast<double>(t.configuration));
  }
  write_points_vtp(dir / "throats.vtp", centres, radii,
                   {{"R_throat", ratio}, {"closed", sealed}, {"kind", kind}, {"configuration", configuration}});
  write_file_atomically(dir / "summary.json", throat_study_summary_json(run, labels, 2) + "\n");
}

}  // namespace poresift::io
