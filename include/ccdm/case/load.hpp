// Case loading: YAML parsing, `--set` overrides, defaults, validation (SPEC.md's schema) into a
// ccdm::Case; physics inspection of a loaded case; the particle CSV of `insertion: file`.
// Every error is a ccdm::InputError (exit 2) whose message reads
//   FILE:LINE:COL: key.path: <what was found>; <what is allowed>
// (or `FILE: --set KEY=VALUE: key.path: ...` when the value came from a --set override).
#pragma once
#include <string>
#include <vector>

#include "ccdm/case/case.hpp"
#include "ccdm/core/vec3.hpp"

namespace ccdm::input {

// Parses, overrides, fills defaults and validates; throws InputError on any problem.
// `sets` are the `--set KEY=VALUE` arguments (without the `--set`), applied in order.
// With `insertion: file` the CSV is read and checked too, and species counts are taken from it.
// Deterministic: every rank of an MPI run gets the identical Case (or the identical error).
Case load_case(const std::string& path, const std::vector<std::string>& sets = {});

// The same from YAML text; `path` names the text in messages and anchors relative file names.
Case load_case_text(const std::string& text, const std::string& path, const std::vector<std::string>& sets = {});

// Physics warnings about a valid case (empty when nothing is suspicious):
//  - time.dt above 0.2 of the Rayleigh time of the smallest particle (PHYSICS.md 1.4),
//  - time.dt above 1/10 of the Hertz collision time of the smallest pair at 1 m/s,
//  - a gas cell smaller than the largest particle diameter along some axis,
//  - a gas step (dt * coupling_interval) above 1e-3 s,
//  - keys that the chosen models ignore (Case::load_warnings).
std::vector<std::string> inspect_case(const Case& c);

// Rayleigh time t_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766), G = E / (2 (1 + nu)).
double rayleigh_time(double radius, double density, double youngs_modulus, double poisson_ratio);
// Hertz collision time of an elastic impact at speed v:
// t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5) (PHYSICS.md 1.4).
double hertz_collision_time(double m_eff, double r_eff, double e_eff, double v);

// One particle of a packing file.
struct PackedParticle {
  int species = 0;  // index into Case::species
  Vec3 x, v, omega;
};

// Reads the insertion CSV of SPEC.md: header `species,x,y,z[,vx,vy,vz][,wx,wy,wz]`, species by
// name, '#' comment lines and blank lines ignored. Every centre must lie inside the domain.
// Throws InputError "FILE:LINE: ..." on any problem.
std::vector<PackedParticle> read_packing_csv(const std::string& path, const Case& c);

}  // namespace ccdm::input
