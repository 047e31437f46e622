// Schiller & Naumann (1933) drag on an isolated sphere (no voidage function).
//
// Equation: f = C_D (pi d^2 / 8) rho_g w^2, Re_p = rho_g d w / mu,
//   C_D = 24/Re_p (1 + 0.15 Re_p^0.687) for Re_p < 1000, otherwise 0.44 (Newton).
// Coefficient (finite at w = 0): k = 3 pi mu d (1 + 0.15 Re_p^0.687), or
//   0.44 (pi d^2 / 8) rho_g w in the Newton branch.
// It is the single-particle ("total") drag, so it is taken as the model-B coefficient:
//   k_B = k, k_A = eps k_B. At eps = 1 both models coincide.
// Reference: L. Schiller, A. Naumann, Z. Ver. Dtsch. Ing. 77 (1933) 318.
// Validity: a single sphere (eps = 1), Re_p up to ~2e5. It has NO voidage correction: in a
//   dense bed use a law with one (ergun-wen-yu's Wen-Yu branch is this law times eps^-3.65
//   at the superficial slip). Meant for terminal-velocity and dilute tests.
#pragma once
#include <cmath>

#include "ccdm/coupling/drag/drag_input.hpp"

namespace ccdm::coupling {

struct SchillerNaumann {
  double rho_g = 1.205;
  double mu = 1.8e-5;

  double k_b(const DragInput& in) const {
    const double re_p = rho_g * in.d * in.w / mu;
    if (re_p < 1000.0) return 3.0 * pi * mu * in.d * (1.0 + 0.15 * std::pow(re_p, 0.687));
    return 0.44 * 0.125 * pi * in.d * in.d * rho_g * in.w;
  }
  double k_a(const DragInput& in) const { return in.eps * k_b(in); }
};

}  // namespace ccdm::coupling
