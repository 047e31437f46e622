// The drag-law registry and the one runtime dispatch: DragLawVariant holds one concrete law;
// call std::visit OUTSIDE the per-particle loop and template the loop on the law type.
// Adding a law: its header, one registry row, one variant alternative, make_drag_law, tests.
#pragma once
#include <array>
#include <string>
#include <string_view>
#include <variant>

#include "ccdm/case/case.hpp"
#include "ccdm/coupling/drag/beetstra.hpp"
#include "ccdm/coupling/drag/di_felice.hpp"
#include "ccdm/coupling/drag/ergun_wen_yu.hpp"
#include "ccdm/coupling/drag/koch_hill.hpp"
#include "ccdm/coupling/drag/schiller_naumann.hpp"

namespace ccdm::coupling {

using DragLawVariant = std::variant<DiFelice, ErgunWenYu, KochHill, Beetstra, SchillerNaumann>;

struct DragRegistryRow {
  std::string_view name;  // case-file value of gas.drag
  DragLaw law;
  std::string_view description;
  std::string_view reference;
};

inline constexpr std::array<DragRegistryRow, 5> drag_registry{{
    {"di-felice", DragLaw::di_felice,
     "Dallavalle C_D0 with the Di Felice voidage exponent chi(Re); form switch original|feng2004",
     "Di Felice, Int. J. Multiphase Flow 20 (1994) 153"},
    {"ergun-wen-yu", DragLaw::ergun_wen_yu, "Ergun below eps = 0.8, Wen-Yu above (Gidaspow switch)",
     "Ergun, Chem. Eng. Prog. 48 (1952) 89; Wen & Yu, CEP Symp. Ser. 62 (1966) 100; Gidaspow (1994)"},
    {"koch-hill", DragLaw::koch_hill, "lattice-Boltzmann fit for random arrays (Benyahia 2006 form)",
     "Koch & Hill, Annu. Rev. Fluid Mech. 33 (2001) 619"},
    {"beetstra", DragLaw::beetstra, "lattice-Boltzmann fit with a per-size correction y = d/<d> for polydisperse beds",
     "Beetstra, van der Hoef & Kuipers, AIChE J. 53 (2007) 489"},
    {"schiller-naumann", DragLaw::schiller_naumann, "isolated sphere, no voidage correction",
     "Schiller & Naumann, Z. Ver. Dtsch. Ing. 77 (1933) 318"},
}};

inline const DragRegistryRow& drag_row(DragLaw law) {
  for (const auto& r : drag_registry)
    if (r.law == law) return r;
  return drag_registry[0];
}

// The concrete law for a case's gas block.
inline DragLawVariant make_drag_law(DragLaw law, double rho_g, double mu, DiFeliceForm form = DiFeliceForm::original) {
  switch (law) {
    case DragLaw::di_felice:
      return DiFelice{rho_g, mu, form};
    case DragLaw::ergun_wen_yu:
      return ErgunWenYu{rho_g, mu};
    case DragLaw::koch_hill:
      return KochHill{rho_g, mu};
    case DragLaw::beetstra:
      return Beetstra{rho_g, mu};
    case DragLaw::schiller_naumann:
      return SchillerNaumann{rho_g, mu};
  }
  return DiFelice{rho_g, mu, form};
}
inline DragLawVariant make_drag_law(const Gas& gas) {
  return make_drag_law(gas.drag, gas.density, gas.viscosity, gas.di_felice_form);
}

// Convenience for tests and tools (not for inner loops): k of a law in model A or B form.
inline double drag_k(const DragLawVariant& law, const DragInput& in, bool model_b) {
  return std::visit([&](const auto& l) { return model_b ? l.k_b(in) : l.k_a(in); }, law);
}

}  // namespace ccdm::coupling
