// figure9: writes the Fig. 9 reconstruction (PHYSICS.md 5.7) as CSV to stdout or to argv[1]:
// force / particle weight of the 1 mm and 2 mm particles of a uniform well-mixed packed binary
// bed (particles at rest, U = 1 m/s) for models B, A (volume rule) and A-surface, under both
// Di Felice forms and Ergun-Wen-Yu, for eps = 0.35 ... 0.90. Computed with the coupling kernels.
#include <cstdio>
#include <string>

#include "ccdm/coupling/uniform_bed.hpp"

int main(int argc, char** argv) {
  using namespace ccdm;
  using namespace ccdm::coupling;
  std::FILE* out = argc > 1 ? std::fopen(argv[1], "w") : stdout;
  if (!out) {
    std::fprintf(stderr, "figure9: cannot open %s\n", argv[1]);
    return 1;
  }
  const double rho_g = 1.205, mu = 1.8e-5;
  struct LawCol {
    const char* tag;
    DragLawVariant law;
  };
  const LawCol laws[] = {
      {"df_original", DiFelice{rho_g, mu, DiFeliceForm::original}},
      {"df_feng2004", DiFelice{rho_g, mu, DiFeliceForm::feng2004}},
      {"ergun_wen_yu", ErgunWenYu{rho_g, mu}},
  };
  const struct {
    const char* tag;
    Formulation f;
  } forms[] = {{"B", Formulation::B}, {"Avol", Formulation::A}, {"Asurf", Formulation::A_surface}};
  std::fprintf(out, "eps");
  for (const auto& l : laws)
    for (const auto& f : forms) std::fprintf(out, ",%s_%s_1mm,%s_%s_2mm", l.tag, f.tag, l.tag, f.tag);
  std::fprintf(out, "\n");
  for (int i = 0; i <= 55; ++i) {
    UniformBedSpec spec;
    spec.eps = 0.35 + 0.01 * i;
    std::fprintf(out, "%.2f", spec.eps);
    for (const auto& l : laws)
      for (const auto& f : forms) {
        const UniformBedResult r = uniform_binary_bed(l.law, f.f, spec, rho_g);
        std::fprintf(out, ",%.6f,%.6f", r.force_over_weight_1, r.force_over_weight_2);
      }
    std::fprintf(out, "\n");
  }
  if (out != stdout) std::fclose(out);
  return 0;
}
