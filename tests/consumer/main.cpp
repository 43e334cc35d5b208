// The consumer project's check (tests/consumer/CMakeLists.txt): something from each half of the
// installed library, with known answers. Exits 0 when all hold, 1 when one does not, 2 on bad use.
//   consumer BED   (BED: tests/data/liggghts/bed.dump, the LIGGGHTS settled bed)
#include <cmath>
#include <cstdio>
#include <exception>

#include "poresift/geometry/thresholds.hpp"
#include "poresift/io/bed_file.hpp"
#include "poresift/study/throat_study.hpp"

namespace {

int failures = 0;

void check(bool ok, const char* what, double value) {
  std::printf("%s %s: %.10g\n", ok ? "ok  " : "FAIL", what, value);
  if (!ok) ++failures;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer BED (tests/data/liggghts/bed.dump)\n");
    return 2;
  }
  try {
    // The core (poresift::poresift): the trapping threshold of three touching equal spheres,
    // computed by the library (src/geometry/thresholds.cpp), against the paper's R_t0 = 6.4641.
    const double rt0 = poresift::thresholds::rt_of_overlap(0.0);
    check(std::abs(rt0 - 6.4641) < 5e-5, "R_t0 = rt_of_overlap(0)", rt0);
    check(std::abs(rt0 - std::sqrt(3.0) / (2.0 - std::sqrt(3.0))) < 1e-12, "R_t0 - sqrt(3)/(2 - sqrt(3))",
          rt0 - std::sqrt(3.0) / (2.0 - std::sqrt(3.0)));

    // poresift::io: the LIGGGHTS dump (1800 spheres of D = 5 mm, a 10D x 10D box periodic in x and y).
    const poresift::bed::Bed bed = poresift::io::read_bed(argv[1]);
    check(bed.size() == 1800, "spheres read", static_cast<double>(bed.size()));
    check(bed.box.periodic[0] && bed.box.periodic[1] && !bed.box.periodic[2], "periodic in x and y only",
          bed.box.periodic[0] + bed.box.periodic[1] + bed.box.periodic[2]);
    check(std::abs(bed.reference_diameter() - 0.005) < 1e-12, "reference diameter [m]", bed.reference_diameter());

    // The throat study (the core's CGAL tessellation): a poured bed of phi ~ 0.6 in the bulk, whose
    // throats are those of a random packing (R_t0 = 6.46 the narrowest open ones can have).
    const poresift::study::ThroatStudy study = poresift::study::run_throat_study(bed);
    check(study.n_spheres == 1800, "spheres in the study", static_cast<double>(study.n_spheres));
    check(study.packing_fraction > 0.57 && study.packing_fraction < 0.63, "packing fraction of the slab",
          study.packing_fraction);
    check(study.analysis.throats.size() > 1000, "throats in the slab", static_cast<double>(study.analysis.throats.size()));
    check(study.Pp_at(4.0) < study.Pp_at(8.0), "P_p(4) < P_p(8)", study.Pp_at(8.0) - study.Pp_at(4.0));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
  std::printf("%s\n", failures == 0 ? "consumer: all checks hold" : "consumer: some checks failed");
  return failures == 0 ? 0 : 1;
}
