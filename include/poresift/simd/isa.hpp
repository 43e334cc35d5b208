#pragma once
// Which vector instructions a vectorised kernel uses, chosen at run time: the one dispatch
// mechanism of the engines' batch loops (dem::Simulation's contact batch, the fines engine's
// kernels).
//
// A kernel is written once, as an always-inline body function (`[[gnu::always_inline]] inline`);
// Variants<&body> turns it into one function per instruction set, each compiled for its target
// and `flatten`ed (everything the body calls is inlined, so the loop vectorises):
//   avx512    target("avx512f,prefer-vector-width=512"): 512-bit vectors (GCC's plain avx512f
//             target, and its target_clones, use 256-bit ones: half the throughput of the law)
//   avx2      target("avx2")
//   baseline  the build's own target (x86-64: SSE2)
// and Variants<&body>::pick(isa) returns the address of the one for an instruction set. A caller
// picks once (per engine, or per force evaluation), outside its hot loop.
//
// Same bits on every choice: the variants perform the same IEEE operations in the same order,
// lane by lane. Neither target enables FMA (GCC's avx2 and avx512f do not imply -mfma), and the
// files that instantiate Variants are built with -ffp-contract=off (CMakeLists.txt:
// src/dem/simulation.cpp, src/percolation/fines_engine.cpp), so that a*b + c is never contracted
// into an FMA, which rounds once instead of twice. They are also built with -fno-trapping-math and
// -fno-rounding-math (a blend may compute a discarded division) and the library with
// -fno-math-errno (sqrt without a call path).
//
// Elsewhere than GCC on x86-64 (clang, other processors) there is only the baseline: every Isa
// is baseline there, and asking for avx2 or avx512 is refused (resolve).
#include <stdexcept>
#include <string>
#include <string_view>

#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
#define PORESIFT_SIMD_VARIANTS 1
#else
#define PORESIFT_SIMD_VARIANTS 0
#endif

namespace poresift::simd {

// automatic: the widest the processor has (best_isa). Ordered: a wider one compares greater.
enum class Isa { automatic = 0, baseline = 1, avx2 = 2, avx512 = 3 };

// Its name in messages and JSON: "automatic", "baseline", "avx2", "avx512".
constexpr std::string_view isa_name(Isa isa) noexcept {
  switch (isa) {
    case Isa::automatic: return "automatic";
    case Isa::baseline: return "baseline";
    case Isa::avx2: return "avx2";
    case Isa::avx512: return "avx512";
  }
  return "unknown";
}

// The widest instruction set of this processor that this build has variants for.
inline Isa best_isa() noexcept {
#if PORESIFT_SIMD_VARIANTS
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return Isa::avx512;
  if (__builtin_cpu_supports("avx2")) return Isa::avx2;
#endif
  return Isa::baseline;
}

// Whether a variant for isa can run here (automatic and baseline always can).
inline bool supported(Isa isa) noexcept { return isa <= best_isa(); }

// The instruction set to run: automatic -> best_isa(). Throws std::invalid_argument, naming it,
// for one the processor (or this build) lacks.
inline Isa resolve(Isa isa) {
  const Isa best = best_isa();
  if (isa == Isa::automatic) return best;
  if (isa > best)
    throw std::invalid_argument("this processor lacks the requested vector instructions (" +
                                std::string(isa_name(isa)) + "; the widest here is " + std::string(isa_name(best)) +
                                ")");
  return isa;
}

template <auto Body, class Signature = decltype(Body)>
struct Variants;

// Body: the address of an always-inline function (a function template's instantiation included),
// noexcept. One static member per instruction set calls it; target attributes cannot depend on a
// template parameter, but each member has its own.
template <auto Body, class R, class... Args>
struct Variants<Body, R (*)(Args...) noexcept> {
  using Pointer = R (*)(Args...) noexcept;
  [[gnu::flatten]] static R baseline(Args... args) noexcept { return Body(args...); }
#if PORESIFT_SIMD_VARIANTS
  [[gnu::target("avx2"), gnu::flatten]] static R avx2(Args... args) noexcept { return Body(args...); }
  [[gnu::target("avx512f,prefer-vector-width=512"), gnu::flatten]] static R avx512(Args... args) noexcept {
    return Body(args...);
  }
#endif
  // The variant for a resolved isa (automatic is taken as best_isa()).
  static Pointer pick(Isa isa) noexcept {
#if PORESIFT_SIMD_VARIANTS
    if (isa == Isa::automatic) isa = best_isa();
    if (isa == Isa::avx512) return &avx512;
    if (isa == Isa::avx2) return &avx2;
#endif
    (void)isa;
    return &baseline;
  }
};

}  // namespace poresift::simd
