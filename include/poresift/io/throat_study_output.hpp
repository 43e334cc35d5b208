#pragma once
// The files and the summary of a throat study (study/throat_study.hpp), as `poresift throats`
// writes them:
//   summary.json              throat_study_summary_json
//   throats.csv               one row per throat (io/throats_csv.hpp)
//   passing_probability.csv   P_p(R) on the study's R grid
//   throat_size_cdf.csv       the fraction of throats with d_p/D <= x
//   overlap_pdf.csv           the PDF of the contacts' delta/D
//   bed.vtp, throats.vtp      for ParaView (throats: centre, radius, R_throat, closed, kind, configuration)
// The figures (plots/throats.py) read these files.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "poresift/bed/bed.hpp"
#include "poresift/study/throat_study.hpp"

namespace poresift::io {

struct ThroatStudyLabels {
  std::string bed;                 // where the bed came from, as the user named it
  std::vector<double> report_R;    // the size ratios whose P_p the summary names (Pp_at)
};

// The summary's JSON object; indent < 0: on one line.
std::string throat_study_summary_json(const study::ThroatStudyRun& run, const ThroatStudyLabels& labels, int indent);

void write_throat_study_outputs(const std::filesystem::path& dir, const study::ThroatStudyRun& run,
                                const ThroatStudyLabels& labels);

}  // namespace poresift::io
