// Di Felice (1994) drag, with the convention switch of PHYSICS.md 2.2 (case key
// gas.di_felice_form).
//
// Equation (printed force, magnitude):
//   F_DF = C_D0(Re_s) (pi d^2 / 8) rho_g eps^2 w^2 eps^(-chi),
//   C_D0 = (0.63 + 4.8 / sqrt(Re_s))^2   (Dallavalle),
//   chi  = 3.7 - 0.65 exp[-(1.5 - log10 Re_s)^2 / 2],   Re_s = eps rho_g d w / mu.
// Coefficient form (finite at w = 0): k_DF = F_DF / w
//   = (pi d^2 / 8) rho_g eps^(2-chi) (0.63 sqrt(w) + 4.8 sqrt(mu / (rho_g d eps)))^2.
// Forms:
//   original (C2; Di Felice 1994, CFDEMcoupling, Lethe): F_DF is the model-A drag:
//            k_A = k_DF, k_B = k_DF / eps.
//   feng2004 (C1; Feng & Yu 2004 text, Xu & Yu 1997): F_DF is the model-B drag:
//            k_B = k_DF, k_A = eps k_DF.
// Reference: R. Di Felice, Int. J. Multiphase Flow 20 (1994) 153-159.
// Validity: fitted to data for 0.4 < eps < 1 (suspensions and fixed beds),
//   Re_p from 1e-2 to 1e4; monodisperse. At Re_s -> 0, chi -> 3.7.
#pragma once
#include <cmath>

#include "ccdm/case/case.hpp"
#include "ccdm/coupling/drag/drag_input.hpp"

namespace ccdm::coupling {

struct DiFelice {
  double rho_g = 1.205;  // gas density, kg/m^3
  double mu = 1.8e-5;    // gas viscosity, Pa s
  DiFeliceForm form = DiFeliceForm::original;

  // k_DF = F_DF / w of the printed correlation.
  double k_printed(const DragInput& in) const {
    // Cost: log10(x) as log(x) / ln 10 and eps^(2 - chi) as exp((2 - chi) ln eps) (glibc's
    // log10 and pow are each about twice a log); both agree with the direct forms to a few
    // ulp (relative ~1e-15), i.e. round-off.
    constexpr double inv_ln10 = 0.43429448190325182765;  // 1 / ln 10
    const double re_s = rho_g * in.d * in.eps * in.w / mu;
    double chi = 3.7;
    if (re_s > 0.0) {
      const double l = 1.5 - std::log(re_s) * inv_ln10;
      chi = 3.7 - 0.65 * std::exp(-0.5 * l * l);
    }
    const double s = 0.63 * std::sqrt(in.w) + 4.8 * std::sqrt(mu / (rho_g * in.d * in.eps));
    return 0.125 * pi * in.d * in.d * rho_g * std::exp((2.0 - chi) * std::log(in.eps)) * s * s;
  }
  double k_a(const DragInput& in) const {
    const double k = k_printed(in);
    return form == DiFeliceForm::original ? k : in.eps * k;
  }
  double k_b(const DragInput& in) const {
    const double k = k_printed(in);
    return form == DiFeliceForm::original ? k / in.eps : k;
  }
};

}  // namespace ccdm::coupling
