// Koch & Hill (2001) drag, in the form of Benyahia et al. (2006) / CFDEMcoupling KochHillDrag.
//
// Equation (eps_s = 1 - eps, Re_s = eps rho_g d w / mu with the DIAMETER):
//   beta_A = 18 mu eps^2 eps_s (F0 + 0.5 F3 Re_s) / d^2,
//   F0 = [1 + 3 sqrt(eps_s/2) + (135/64) eps_s ln eps_s + 16.14 eps_s]
//        / [1 + 0.681 eps_s - 8.48 eps_s^2 + 8.16 eps_s^3]      for eps_s < 0.4,
//   F0 = 10 eps_s / eps^3                                        for eps_s >= 0.4,
//   F3 = 0.0673 + 0.212 eps_s + 0.0232 / eps^5.
//   (The 1/2 appears because Koch & Hill define Re with the radius.) F0 = 1 at eps_s = 0.
// Per particle: k_A = beta_A V_p / eps_s = V_p 18 mu eps^2 (F0 + 0.5 F3 Re_s) / d^2;
//   k_B = k_A / eps.
// References: D.L. Koch, R.J. Hill, Annu. Rev. Fluid Mech. 33 (2001) 619; S. Benyahia,
//   M. Syamlal, T.J. O'Brien, Powder Technol. 162 (2006) 166.
// Validity: lattice-Boltzmann fits for random arrays, eps_s up to ~0.64, Re_p up to ~100
//   (used beyond it in practice). Monodisperse.
#pragma once
#include <cmath>

#include "ccdm/coupling/drag/drag_input.hpp"

namespace ccdm::coupling {

struct KochHill {
  double rho_g = 1.205;
  double mu = 1.8e-5;

  double k_a(const DragInput& in) const {
    const double eps = in.eps;
    const double phi = 1.0 - eps;
    const double re_s = rho_g * in.d * eps * in.w / mu;
    double f0 = 1.0;
    if (phi >= 0.4) {
      f0 = 10.0 * phi / (eps * eps * eps);
    } else if (phi > 0.0) {
      f0 = (1.0 + 3.0 * std::sqrt(0.5 * phi) + 135.0 / 64.0 * phi * std::log(phi) + 16.14 * phi) /
           (1.0 + 0.681 * phi - 8.48 * phi * phi + 8.16 * phi * phi * phi);
    }
    const double f3 = 0.0673 + 0.212 * phi + 0.0232 / std::pow(eps, 5);
    return sphere_volume(in.d) * 18.0 * mu / (in.d * in.d) * eps * eps * (f0 + 0.5 * f3 * re_s);
  }
  double k_b(const DragInput& in) const { return k_a(in) / in.eps; }
};

}  // namespace ccdm::coupling
