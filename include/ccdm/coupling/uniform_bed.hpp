// The uniform, well-mixed packed binary bed of PHYSICS.md 5.7 (Feng & Yu 2004, Fig. 9), run
// through the real coupling pipeline (deposit -> cell_fields -> particle_forces): particles at
// rest in one cell at voidage eps, gas at the interstitial velocity U/eps, and the dynamic
// pressure gradient of the uniform-bed balance, -dp/dz = (1/dV) sum_i f^B_i. Used by the
// figure9 tool and the unit tests.
#pragma once
#include "ccdm/coupling/coupling.hpp"

namespace ccdm::coupling {

struct UniformBedSpec {
  double eps = 0.4;             // bed voidage
  double U = 1.0;               // superficial gas velocity, m/s (along +z)
  double d1 = 1e-3, d2 = 2e-3;  // the two diameters (equal solid volume of each)
  int n2 = 10;                  // particles of size 2; size 1 gets n2 (d2/d1)^3 (rounded)
  double rho_p = 2500.0;
  double g = 9.81;
};

struct UniformBedResult {
  double force_over_weight_1 = 0;  // vertical dynamic force (f_pf minus static buoyancy) / (m g)
  double force_over_weight_2 = 0;
  double dynamic_force_sum = 0;  // sum over particles of that vertical force, N
  double minus_dpdz = 0;         // Pa/m
  double cell_eps = 0;           // voidage computed by the deposit
  ForceReport report;
};

UniformBedResult uniform_binary_bed(const DragLawVariant& law, Formulation formulation, const UniformBedSpec& spec,
                                    double rho_g = 1.205);

}  // namespace ccdm::coupling
