#pragma once
// studies/paper.toml: the plan of `poresift reproduce` (study/paper_plan.hpp) as TOML. Every key
// is optional unless marked (required); any other key is refused. Errors are io::InputError with
// the file and line. Paths are relative to the plan file.
//
//   [quick]                        # --quick sizes
//   bed_particles = 800            # every bed recipe scaled to this N (same aspect ratio)
//   fines = 500
//   time_factor = 1.0              # fines runs for time x this
//
//   [[bed]]                        # a bed: `poresift bed --config recipe`
//   name = "settled-w0"            # (required) unique; what references call it
//   recipe = "beds/settled-w0.toml"  # (required)
//   label = "w = 0"                # legends (default: the name)
//   packing_from = "ls-E1e8-P1e3"  # compress that case's LS packing instead of growing one
//   set = { "compression.pressure" = 1e4 }   # overrides of the recipe's numeric keys
//
//   [[fines]]                      # fines above a bed: `poresift percolate`
//   name = "settled-w0-R6"         # (required) unique
//   bed = "settled-w0"             # (required) a [[bed]] name
//   R = 6                          # (required) D / d_f
//   time = 1.5                     # s (default 1.5)
//   fines = 5000                   # (default 5000)
//   scheme = "synchronized"        # or "standard"
//   dt = 4e-6                      # s (default: percolate's, 5e-6)
//   label = "w = 0, R = 6"
//
//   [[section]]                    # one figure of the paper
//   id = "fig04"                   # (required) unique
//   title = "Fig. 4: ..."          # (required)
//   discussion = "..."             # where and why we differ
//   [[section.figure]]
//   kind = "passing"               # (required) passing, overlaps, configurations, snapshots
//   file = "fig04.png"             # (required)
//   cases = ["settled-w0", ...]    # (required) beds, or fines runs for snapshots
//   dashed = ["settled-w0.2"]      # passing: drawn dashed
//   title = "..."
//   [[section.number]]             # a number the paper states
//   quantity = "P_p(R = 6), w = 0" # (required)
//   ours = "{settled-w0:Pp(6)}"    # (required) an expression (study/paper_plan.hpp)
//   paper = 0.88                   # (required)
//   tolerance = 0.05               # (required) |ours - paper| allowed
//   unit = ""
//   note = "why this tolerance, or why we differ"
//   [[section.claim]]              # a qualitative statement
//   claim = "..."                  # (required)
//   holds = ["{a:Pp(6)} < 1"]      # (required) conditions, all must hold
#include <cstdint>
#include <filesystem>
#include <string_view>

#include "poresift/io/input_error.hpp"
#include "poresift/study/paper_plan.hpp"

namespace poresift::io {

study::PaperPlan read_paper_plan(const std::filesystem::path& path);
study::PaperPlan parse_paper_plan(std::string_view text, const std::filesystem::path& source);

// The TOML text of a bed case's recipe with its overrides applied, and with `packing` (when not
// empty) as compression.packing: what `poresift reproduce` hands to `poresift bed`. InputError
// (the recipe's file and line) when the recipe cannot be read or an override names a key whose
// table the recipe lacks. seed_offset > 0 (a further realisation of the case): [bed] seed, after
// the overrides, plus this.
std::string derived_bed_recipe(const study::BedCase& bed, const std::filesystem::path& packing, std::uint64_t seed_offset = 0);

}  // namespace poresift::io
