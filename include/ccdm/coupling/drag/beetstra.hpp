// Beetstra, van der Hoef & Kuipers (2007) drag, with a per-size polydisperse correction.
//
// Monodisperse equation (eps_s = 1 - eps, Re_s = eps rho_g d w / mu):
//   f^A = 3 pi mu d (eps w) F(eps, Re_s),   beta_A = 18 mu eps eps_s F / d^2,
//   F = 10 eps_s/eps^2 + eps^2 (1 + 1.5 sqrt(eps_s))
//       + [0.413 Re_s / (24 eps^2)] [1/eps + 3 eps_s eps + 8.4 Re_s^-0.343]
//         / [1 + 10^(3 eps_s) Re_s^(-(1 + 4 eps_s)/2)]        (the Re term is 0 at Re_s = 0)
//   k_A = 3 pi mu d eps F, k_B = k_A / eps.
// Polydisperse correction (binary and polydisperse beds; van der Hoef, Beetstra & Kuipers
//   2005; Beetstra et al. 2007): with <d> the local Sauter mean diameter (DragInput::d_mean)
//   and y = d / <d>,
//   k_A = 3 pi mu d eps F(eps, Re_s(<d>)) c(y) / c(1),   c(y) = eps y + eps_s y^2 + 0.064 eps y^3.
//   The normalisation by c(1) = 1 + 0.064 eps is our choice: it makes the law reduce EXACTLY to
//   the monodisperse one when y = 1 (the published fit gives 1.064 eps + eps_s at y = 1, an
//   inconsistency noted in the 2007 erratum; MFiX keeps it unnormalised). Re_s is formed with
//   <d>, as in MFiX's BVK polydisperse drag. d_mean <= 0 means monodisperse (<d> = d).
// References: R. Beetstra, M.A. van der Hoef, J.A.M. Kuipers, AIChE J. 53 (2007) 489 (and
//   erratum); M.A. van der Hoef, R. Beetstra, J.A.M. Kuipers, J. Fluid Mech. 528 (2005) 233.
// Validity: lattice-Boltzmann data 0.1 <= eps_s <= 0.6, Re_s up to 1000; the size correction
//   was fitted for diameter ratios up to 1:4 at low Re.
#pragma once
#include <cmath>

#include "ccdm/coupling/drag/drag_input.hpp"

namespace ccdm::coupling {

struct Beetstra {
  double rho_g = 1.205;
  double mu = 1.8e-5;

  // The dimensionless monodisperse force F(eps, Re_s).
  static double f_norm(double eps, double re_s) {
    const double phi = 1.0 - eps;
    const double f0 = 10.0 * phi / (eps * eps) + eps * eps * (1.0 + 1.5 * std::sqrt(phi));
    if (re_s <= 0.0) return f0;
    const double f1 = 0.413 * re_s / (24.0 * eps * eps) * (1.0 / eps + 3.0 * phi * eps + 8.4 * std::pow(re_s, -0.343)) /
                      (1.0 + std::pow(10.0, 3.0 * phi) * std::pow(re_s, -0.5 * (1.0 + 4.0 * phi)));
    return f0 + f1;
  }
  // Size correction c(y)/c(1); exactly 1 for y = 1.
  static double size_correction(double eps, double y) {
    const double phi = 1.0 - eps;
    const double c = eps * y + phi * y * y + 0.064 * eps * y * y * y;
    return c / (1.0 + 0.064 * eps);
  }
  double k_a(const DragInput& in) const {
    const bool poly = in.d_mean > 0.0 && in.d_mean != in.d;
    const double dm = poly ? in.d_mean : in.d;
    const double re_s = rho_g * dm * in.eps * in.w / mu;
    double k = 3.0 * pi * mu * in.d * in.eps * f_norm(in.eps, re_s);
    if (poly) k *= size_correction(in.eps, in.d / dm);
    return k;
  }
  double k_b(const DragInput& in) const { return k_a(in) / in.eps; }
};

}  // namespace ccdm::coupling
