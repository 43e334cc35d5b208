#pragma once
// What `poresift threshold` prints, for each of its answers (study/threshold_tables.hpp): one
// JSON object on a line (threshold_json: the command's --json contract, keys sorted; R_t null
// where sealed or undefined) or the table a person reads (threshold_table, lines ending in "\n";
// R_t "sealed" or "-"). Neither ends with the newline after the JSON.
#include <string>

#include "poresift/study/threshold_tables.hpp"

namespace poresift::io {

std::string threshold_json(const study::ExtremeTriadThresholds& answer);
std::string threshold_table(const study::ExtremeTriadThresholds& answer);

std::string threshold_json(const study::PressedExtremeTriads& answer);
std::string threshold_table(const study::PressedExtremeTriads& answer);

std::string threshold_json(const study::OverlapThreshold& answer);
std::string threshold_table(const study::OverlapThreshold& answer);

std::string threshold_json(const study::ForceThreshold& answer);
std::string threshold_table(const study::ForceThreshold& answer);

std::string threshold_json(const study::TargetLimits& answer);
std::string threshold_table(const study::TargetLimits& answer);

std::string threshold_json(const study::GeneralTriadThreshold& answer);
std::string threshold_table(const study::GeneralTriadThreshold& answer);

// No options: the paper's closed-form numbers beside poresift's (the JSON holds the comparisons;
// the table also Figs. 2, 8, 9 in a few rows and how many numbers agree).
std::string threshold_json(const study::PaperThresholdTables& tables);
std::string threshold_table(const study::PaperThresholdTables& tables);

}  // namespace poresift::io
