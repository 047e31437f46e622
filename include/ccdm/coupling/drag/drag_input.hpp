// DragInput: the local state a drag correlation is evaluated at (one particle), and the
// conventions shared by every law in this folder.
//
// Conventions (PHYSICS.md 2.2):
//   w      = |u - v|, interstitial slip speed (m/s); U_s = eps w the superficial slip
//   Re_p   = rho_g d w / mu,  Re_s = eps Re_p
//   k      = per-particle drag coefficient, f_drag = k (u - v)   [kg/s]
//   model B ("total" drag f^B, the dynamic pressure part included): k_B
//   model A (f^A = eps f^B, the -V_p grad p part applied separately): k_A = eps k_B
//   beta   = n k (kg m^-3 s^-1), n = eps_s / V_p particles per unit volume.
// Every law is a small value type with inline `k_a(in)` and `k_b(in)`; the coupling layer
// decides how the coefficient is applied (semi-implicit in the gas, same k on the particle).
#pragma once
#include <cmath>
#include <numbers>

namespace ccdm::coupling {

struct DragInput {
  double d = 0;       // particle diameter, m
  double eps = 1;     // local gas volume fraction (clipped by the caller into (0, 1])
  double w = 0;       // slip speed |u - v|, m/s (>= 0)
  double d_mean = 0;  // cell Sauter mean diameter, m (only polydisperse corrections use it; 0 = d)
};

inline constexpr double pi = std::numbers::pi;

inline double sphere_volume(double d) { return pi * d * d * d / 6.0; }

}  // namespace ccdm::coupling
