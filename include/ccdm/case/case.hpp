// Case: the validated, fully resolved case file (SPEC.md), with every default filled in.
// Produced by case::load (parsing + validation); read by every other layer.
#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "ccdm/core/vec3.hpp"

namespace ccdm {

enum class BoundaryKind { wall, periodic };
enum class ContactModel { hertz_mindlin, hertz_restitution, linear_spring_dashpot };
enum class TensileForce { allow, clamp };
enum class InsertionMethod { random, file, checkpoint };
enum class Formulation { A, A_surface, B };
enum class DragLaw { di_felice, ergun_wen_yu, koch_hill, beetstra, schiller_naumann };
enum class DiFeliceForm { original, feng2004 };
enum class VoidageMethod { centroid, divided };
enum class GasWalls { no_slip, free_slip };
enum class GasInterpolation { cell, trilinear };  // gas-to-particle values (coupling/interpolation.hpp)

struct Material {
  std::string name;
  double density = 0;           // kg/m^3
  double youngs_modulus = 0;    // Pa
  double poisson_ratio = 0;     // -
  double sliding_friction = 0;  // -
  double rolling_friction = 0;  // m (Zhu 2007 form)
  double damping = 0;           // hertz-mindlin dimensionless damping coefficient
};

struct Species {
  std::string name;
  double diameter = 0;  // m
  std::int64_t count = 0;
  int material = 0;  // index into Case::materials
};

struct Domain {
  Vec3 lo, hi;
  Vec3 gravity{0.0, 0.0, -9.81};
  std::array<BoundaryKind, 3> boundaries{BoundaryKind::wall, BoundaryKind::wall, BoundaryKind::wall};
};

struct Contact {
  ContactModel model = ContactModel::hertz_mindlin;
  double damping_prefactor = 6;  // hertz-mindlin: 6 or 8 (PHYSICS.md 1.2)
  TensileForce tensile_force = TensileForce::allow;
  double restitution = 0.9;         // hertz-restitution, linear-spring-dashpot
  double normal_stiffness = 0;      // linear-spring-dashpot, N/m
  double tangential_stiffness = 0;  // linear-spring-dashpot, N/m (default 2/7 normal)
  // Verlet skin (m): pairs closer than R_i + R_j + skin are listed, and the lists are rebuilt
  // when a particle has moved skin/2. 0 in a Case built in code = the default, which the
  // loader resolves: default_skin_fraction x the smallest diameter.
  double neighbor_skin = 0;
};

inline constexpr double default_skin_fraction = 0.2;

struct Insertion {
  InsertionMethod method = InsertionMethod::random;
  Vec3 region_lo, region_hi;  // random: default the whole domain
  std::uint64_t seed = 1;
  std::string file;  // file/checkpoint: absolute path (resolved against the case file)
};

struct GasSolver {
  double rtol = 1e-8;
  std::string petsc_options;  // appended to the PETSc options database
};

struct Gas {
  double density = 1.205;
  double viscosity = 1.8e-5;
  std::array<int, 3> cells{20, 1, 80};
  Formulation formulation = Formulation::B;
  DragLaw drag = DragLaw::di_felice;
  DiFeliceForm di_felice_form = DiFeliceForm::original;
  int coupling_scheme = 3;
  int coupling_interval = 1;
  VoidageMethod voidage = VoidageMethod::divided;
  GasInterpolation interpolation = GasInterpolation::cell;
  GasWalls walls = GasWalls::no_slip;
  GasSolver solver;
};

struct Phase {
  std::string name;
  double duration = 0;        // s
  bool gas = true;            // false: no gas solve, no fluid force
  double inlet_velocity = 0;  // superficial, m/s
  // s: at the phase start the inlet velocity goes linearly from its current value to
  // inlet_velocity over this time (0 = at once)
  double inlet_ramp = 5e-3;
};

struct LaceyOutput {
  std::array<int, 3> cells{10, 1, 20};
  int min_particles = 5;
};

struct Output {
  double timeseries_every = 1e-3;
  double snapshot_every = 0.05;   // 0 = none
  double checkpoint_every = 0.5;  // 0 = only at the end and on failure
  LaceyOutput lacey;
  int profile_layers = 20;
};

// Dynamic load balance (SPEC.md `parallel`): every `rebalance_every` neighbour-list rebuilds the
// driver measures the imbalance max/mean over ranks; above `rebalance_threshold` it recomputes
// the METIS partition weighted by the current particles per cell and migrates the particles.
struct Parallel {
  double rebalance_threshold = 0;          // 0 = never; otherwise > 1
  int rebalance_every = 20;                // neighbour-list rebuilds between two checks
  std::string rebalance_measure = "time";  // time: per-rank compute CPU seconds | particles: owned per rank
};

struct Case {
  std::string name;
  std::string source_file;  // path of the case file as given
  Domain domain;
  std::vector<Material> materials;
  int wall_material = 0;
  std::vector<Species> species;
  Contact contact;
  Insertion insertion;
  double dt = 2.5e-6;
  std::optional<Gas> gas;  // absent: no gas solver is built or run
  std::vector<Phase> phases;
  Output output;
  Parallel parallel;
  std::string resolved_yaml;               // the resolved case, all defaults filled in (for check/run.json)
  std::vector<std::string> load_warnings;  // keys the chosen models ignore, etc. (see inspect_case)

  bool has_gas() const { return gas.has_value(); }
  // A gas block and at least one phase that runs it: a case whose every phase has `gas: off`
  // is a DEM-only run (DEM neighbour grid, no gas solver, no fields output, rebalancing allowed).
  bool gas_used() const {
    if (!gas) return false;
    for (const auto& ph : phases)
      if (ph.gas) return true;
    return false;
  }
  std::int64_t total_particles() const {
    std::int64_t n = 0;
    for (const auto& s : species) n += s.count;
    return n;
  }
};

}  // namespace ccdm
