// Ergun (1952) + Wen & Yu (1966) drag with the Gidaspow (1994) switch at eps = 0.8.
//
// Equations (beta_A, the model-A volumetric coefficient, eps_s = 1 - eps):
//   eps <  0.8 (Ergun):  beta_A = 150 eps_s^2 mu / (eps d^2) + 1.75 eps_s rho_g w / d
//   eps >= 0.8 (Wen-Yu): beta_A = (3/4) C_D eps eps_s rho_g w d^-1 eps^-2.65,
//                        C_D = 24/Re_s (1 + 0.15 Re_s^0.687) for Re_s < 1000, else 0.44,
//                        Re_s = eps rho_g d w / mu.
// Per particle: k_A = beta_A V_p / eps_s (eps_s cancels, so k is finite as eps -> 1):
//   Ergun:  k_A = V_p (150 eps_s mu / (eps d^2) + 1.75 rho_g w / d)
//   Wen-Yu: k_A = V_p (3/4) (C_D w) eps rho_g / d eps^-2.65, with
//           C_D w = 24 mu/(rho_g d eps) (1 + 0.15 Re_s^0.687) (finite at w = 0).
//   k_B = k_A / eps; n f^B reproduces the Ergun pressure drop exactly (PHYSICS.md 5.2).
// References: S. Ergun, Chem. Eng. Prog. 48 (1952) 89; C.Y. Wen, Y.H. Yu, Chem. Eng. Prog.
//   Symp. Ser. 62 (1966) 100; D. Gidaspow, Multiphase Flow and Fluidization (1994).
// Validity: Ergun for packed beds (eps ~ 0.35-0.8), Wen-Yu for dilute suspensions;
//   the drag is discontinuous at eps = 0.8. Monodisperse.
#pragma once
#include <cmath>

#include "ccdm/coupling/drag/drag_input.hpp"

namespace ccdm::coupling {

struct ErgunWenYu {
  double rho_g = 1.205;
  double mu = 1.8e-5;
  static constexpr double eps_switch = 0.8;

  double k_a(const DragInput& in) const {
    const double vp = sphere_volume(in.d);
    if (in.eps < eps_switch) {
      const double eps_s = 1.0 - in.eps;
      return vp * (150.0 * eps_s * mu / (in.eps * in.d * in.d) + 1.75 * rho_g * in.w / in.d);
    }
    const double re_s = rho_g * in.d * in.eps * in.w / mu;
    const double cd_w =
        re_s < 1000.0 ? 24.0 * mu / (rho_g * in.d * in.eps) * (1.0 + 0.15 * std::pow(re_s, 0.687)) : 0.44 * in.w;
    return vp * 0.75 * cd_w * in.eps * rho_g / in.d * std::pow(in.eps, -2.65);
  }
  double k_b(const DragInput& in) const { return k_a(in) / in.eps; }
};

}  // namespace ccdm::coupling
