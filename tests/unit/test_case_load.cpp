// Unit tests of the case layer: defaults, --set overrides, every enum value, the resolved YAML
// round trip, inspect_case against PHYSICS.md 1.4 and the packing CSV reader.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "ccdm/case/load.hpp"
#include "ccdm/case/registry.hpp"
#include "ccdm/core/error.hpp"

namespace fs = std::filesystem;
using ccdm::Case;
using ccdm::input::load_case;

namespace {

const std::string kData = CCDM_TEST_DATA_DIR;
const std::string kMinimal = kData + "/cases/minimal.yaml";
const std::string kFull = kData + "/cases/full.yaml";
const std::string kPacking = kData + "/cases/packing.yaml";

std::string temp_file(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / "ccdm_test_case_load";
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p.string();
}

bool has_warning(const std::vector<std::string>& w, const std::string& word) {
  for (const auto& s : w)
    if (s.find(word) != std::string::npos) return true;
  return false;
}

// Field-by-field equality of two cases (everything but source_file and load_warnings).
void expect_same_case(const Case& a, const Case& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.domain.lo, b.domain.lo);
  EXPECT_EQ(a.domain.hi, b.domain.hi);
  EXPECT_EQ(a.domain.gravity, b.domain.gravity);
  EXPECT_EQ(a.domain.boundaries, b.domain.boundaries);
  ASSERT_EQ(a.materials.size(), b.materials.size());
  for (std::size_t i = 0; i < a.materials.size(); ++i) {
    const auto &x = a.materials[i], &y = b.materials[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.density, y.density);
    EXPECT_EQ(x.youngs_modulus, y.youngs_modulus);
    EXPECT_EQ(x.poisson_ratio, y.poisson_ratio);
    EXPECT_EQ(x.sliding_friction, y.sliding_friction);
    EXPECT_EQ(x.rolling_friction, y.rolling_friction);
    EXPECT_EQ(x.damping, y.damping);
  }
  EXPECT_EQ(a.wall_material, b.wall_material);
  ASSERT_EQ(a.species.size(), b.species.size());
  for (std::size_t i = 0; i < a.species.size(); ++i) {
    EXPECT_EQ(a.species[i].name, b.species[i].name);
    EXPECT_EQ(a.species[i].diameter, b.species[i].diameter);
    EXPECT_EQ(a.species[i].count, b.species[i].count);
    EXPECT_EQ(a.species[i].material, b.species[i].material);
  }
  EXPECT_EQ(a.contact.model, b.contact.model);
  EXPECT_EQ(a.contact.damping_prefactor, b.contact.damping_prefactor);
  EXPECT_EQ(a.contact.tensile_force, b.contact.tensile_force);
  EXPECT_EQ(a.contact.restitution, b.contact.restitution);
  EXPECT_EQ(a.contact.normal_stiffness, b.contact.normal_stiffness);
  EXPECT_EQ(a.contact.tangential_stiffness, b.contact.tangential_stiffness);
  EXPECT_EQ(a.insertion.method, b.insertion.method);
  EXPECT_EQ(a.insertion.region_lo, b.insertion.region_lo);
  EXPECT_EQ(a.insertion.region_hi, b.insertion.region_hi);
  EXPECT_EQ(a.insertion.seed, b.insertion.seed);
  EXPECT_EQ(a.insertion.file, b.insertion.file);
  EXPECT_EQ(a.dt, b.dt);
  ASSERT_EQ(a.has_gas(), b.has_gas());
  if (a.gas) {
    const auto &g = *a.gas, &h = *b.gas;
    EXPECT_EQ(g.density, h.density);
    EXPECT_EQ(g.viscosity, h.viscosity);
    EXPECT_EQ(g.cells, h.cells);
    EXPECT_EQ(g.formulation, h.formulation);
    EXPECT_EQ(g.drag, h.drag);
    EXPECT_EQ(g.di_felice_form, h.di_felice_form);
    EXPECT_EQ(g.coupling_scheme, h.coupling_scheme);
    EXPECT_EQ(g.coupling_interval, h.coupling_interval);
    EXPECT_EQ(g.voidage, h.voidage);
    EXPECT_EQ(g.walls, h.walls);
    EXPECT_EQ(g.solver.rtol, h.solver.rtol);
    EXPECT_EQ(g.solver.petsc_options, h.solver.petsc_options);
  }
  ASSERT_EQ(a.phases.size(), b.phases.size());
  for (std::size_t i = 0; i < a.phases.size(); ++i) {
    EXPECT_EQ(a.phases[i].name, b.phases[i].name);
    EXPECT_EQ(a.phases[i].duration, b.phases[i].duration);
    EXPECT_EQ(a.phases[i].gas, b.phases[i].gas);
    EXPECT_EQ(a.phases[i].inlet_velocity, b.phases[i].inlet_velocity);
    EXPECT_EQ(a.phases[i].inlet_ramp, b.phases[i].inlet_ramp);
  }
  EXPECT_EQ(a.output.timeseries_every, b.output.timeseries_every);
  EXPECT_EQ(a.output.snapshot_every, b.output.snapshot_every);
  EXPECT_EQ(a.output.checkpoint_every, b.output.checkpoint_every);
  EXPECT_EQ(a.output.lacey.cells, b.output.lacey.cells);
  EXPECT_EQ(a.output.lacey.min_particles, b.output.lacey.min_particles);
  EXPECT_EQ(a.output.profile_layers, b.output.profile_layers);
  EXPECT_EQ(a.resolved_yaml, b.resolved_yaml);
}

// The InputError message of load_case, or "" when it loads.
std::string load_error(const std::string& path, const std::vector<std::string>& sets) {
  try {
    load_case(path, sets);
  } catch (const ccdm::InputError& e) {
    EXPECT_EQ(e.code(), ccdm::ExitCode::invalid_input);
    return e.what();
  }
  return {};
}

}  // namespace

TEST(CaseLoad, MinimalGetsEverySpecDefault) {
  const Case c = load_case(kMinimal);
  EXPECT_EQ(c.name, "minimal");
  EXPECT_EQ(c.source_file, kMinimal);
  EXPECT_EQ(c.domain.gravity, (ccdm::Vec3{0, 0, -9.81}));
  for (auto b : c.domain.boundaries) EXPECT_EQ(b, ccdm::BoundaryKind::wall);
  ASSERT_EQ(c.materials.size(), 1u);
  EXPECT_EQ(c.materials[0].density, 2500);
  EXPECT_EQ(c.materials[0].youngs_modulus, 1.0e8);
  EXPECT_EQ(c.materials[0].sliding_friction, 0);
  EXPECT_EQ(c.materials[0].rolling_friction, 0);
  EXPECT_EQ(c.materials[0].damping, 0);
  EXPECT_EQ(c.wall_material, 0);
  ASSERT_EQ(c.species.size(), 1u);
  EXPECT_EQ(c.species[0].count, 100);
  EXPECT_EQ(c.total_particles(), 100);
  EXPECT_EQ(c.contact.model, ccdm::ContactModel::hertz_mindlin);
  EXPECT_EQ(c.contact.damping_prefactor, 6);
  EXPECT_EQ(c.contact.tensile_force, ccdm::TensileForce::allow);
  EXPECT_DOUBLE_EQ(c.contact.neighbor_skin, 0.2 * 0.001);  // default: 0.2 x the smallest diameter
  EXPECT_EQ(c.insertion.method, ccdm::InsertionMethod::random);
  EXPECT_EQ(c.insertion.region_lo, c.domain.lo);  // random: the whole domain
  EXPECT_EQ(c.insertion.region_hi, c.domain.hi);
  EXPECT_EQ(c.insertion.seed, 1u);
  EXPECT_EQ(c.dt, 2.5e-6);
  EXPECT_FALSE(c.has_gas());
  ASSERT_EQ(c.phases.size(), 1u);
  EXPECT_FALSE(c.phases[0].gas);  // no gas block: every phase is gas off
  EXPECT_EQ(c.output.timeseries_every, 1e-3);
  EXPECT_EQ(c.output.snapshot_every, 0.05);
  EXPECT_EQ(c.output.checkpoint_every, 0.5);
  EXPECT_EQ(c.output.lacey.cells, (std::array<int, 3>{10, 1, 20}));
  EXPECT_EQ(c.output.lacey.min_particles, 5);
  EXPECT_EQ(c.output.profile_layers, 20);
  EXPECT_TRUE(c.load_warnings.empty());
}

TEST(CaseLoad, GasBlockDefaultsAndPhasesDefaultToGasOn) {
  const Case c = load_case(kMinimal, {"gas={}", "phases.0={name: blow, duration: 0.1}"});
  ASSERT_TRUE(c.has_gas());
  EXPECT_EQ(c.gas->density, 1.205);
  EXPECT_EQ(c.gas->viscosity, 1.8e-5);
  EXPECT_EQ(c.gas->cells, (std::array<int, 3>{20, 1, 80}));
  EXPECT_EQ(c.gas->formulation, ccdm::Formulation::B);
  EXPECT_EQ(c.gas->drag, ccdm::DragLaw::di_felice);
  EXPECT_EQ(c.gas->di_felice_form, ccdm::DiFeliceForm::original);
  EXPECT_EQ(c.gas->coupling_scheme, 3);
  EXPECT_EQ(c.gas->coupling_interval, 1);
  EXPECT_EQ(c.gas->voidage, ccdm::VoidageMethod::divided);
  EXPECT_EQ(c.gas->walls, ccdm::GasWalls::no_slip);
  EXPECT_EQ(c.gas->solver.rtol, 1e-8);
  EXPECT_EQ(c.gas->solver.petsc_options, "");
  EXPECT_TRUE(c.phases[0].gas);
  EXPECT_EQ(c.phases[0].inlet_velocity, 0.0);
  EXPECT_EQ(c.phases[0].inlet_ramp, 5e-3);
}

TEST(CaseLoad, InletRampKey) {
  const std::string gas = "gas={}";
  EXPECT_EQ(load_case(kMinimal, {gas, "phases.0={name: blow, duration: 0.1, inlet_velocity: 1, inlet_ramp: 0.05}"})
                .phases[0]
                .inlet_ramp,
            0.05);
  EXPECT_EQ(load_case(kMinimal, {gas, "phases.0={name: blow, duration: 0.1, inlet_ramp: 0}"}).phases[0].inlet_ramp,
            0.0);
  EXPECT_NE(load_error(kMinimal, {gas, "phases.0={name: blow, duration: 0.1, inlet_ramp: -1}"})
                .find("phases.0.inlet_ramp: found -1"),
            std::string::npos);
  // a gas-off phase has no inlet: warned about; a case without a gas block: an error
  const Case off = load_case(kMinimal, {gas, "phases.0={name: settle, duration: 0.1, gas: off, inlet_ramp: 0.1}"});
  EXPECT_TRUE(has_warning(off.load_warnings, "phases.0.inlet_ramp is ignored"));
  EXPECT_NE(load_error(kMinimal, {"phases.0.inlet_ramp=0.1"}).find("no gas block"), std::string::npos);
}

TEST(CaseLoad, GasUsedOnlyWhenAPhaseRunsTheGas) {
  const std::string rb = "parallel={rebalance_threshold: 1.2}";
  // a gas block whose every phase is gas off: a DEM-only run (the Feng settle case)
  const Case off = load_case(kMinimal, {"gas={}", "phases.0={name: settle, duration: 0.1, gas: off}", rb});
  EXPECT_TRUE(off.has_gas());
  EXPECT_FALSE(off.gas_used());
  EXPECT_EQ(off.parallel.rebalance_threshold, 1.2);
  // repartitioning during a run is available with the gas too
  const Case on = load_case(kMinimal, {"gas={}", "phases.0={name: blow, duration: 0.1}", rb});
  EXPECT_TRUE(on.gas_used());
  EXPECT_EQ(on.parallel.rebalance_threshold, 1.2);
}

TEST(CaseLoad, NeighborSkinKey) {
  EXPECT_EQ(load_case(kMinimal, {"contact.neighbor_skin=5e-4"}).contact.neighbor_skin, 5e-4);
  // with the gas on, up to min(2 h, 4 h - d_max) (5 mm in 2.5 mm cells) is allowed
  EXPECT_EQ(load_case(kMinimal, {"gas={cells: [4, 1, 8]}", "phases.0.gas=on", "contact.neighbor_skin=0.005"})
                .contact.neighbor_skin,
            0.005);
  // a gas block no phase uses does not limit it
  EXPECT_EQ(load_case(kMinimal, {"gas={cells: [4, 1, 8]}", "contact.neighbor_skin=0.006"}).contact.neighbor_skin,
            0.006);
}

TEST(CaseLoad, FullCaseReadsEveryKey) {
  const Case c = load_case(kFull);
  EXPECT_EQ(c.name, "full-case_1.0");
  EXPECT_EQ(c.domain.gravity, (ccdm::Vec3{0, 0, -9.0}));
  EXPECT_EQ(c.domain.boundaries[0], ccdm::BoundaryKind::periodic);
  ASSERT_EQ(c.materials.size(), 2u);
  EXPECT_EQ(c.materials[1].name, "steel");
  EXPECT_EQ(c.materials[1].rolling_friction, 1.0e-5);
  EXPECT_EQ(c.wall_material, 1);
  EXPECT_EQ(c.species[1].material, 1);
  EXPECT_EQ(c.total_particles(), 2250);
  EXPECT_EQ(c.contact.damping_prefactor, 8);
  EXPECT_EQ(c.contact.tensile_force, ccdm::TensileForce::clamp);
  EXPECT_EQ(c.insertion.region_lo, (ccdm::Vec3{0, 0, 0.01}));
  EXPECT_EQ(c.insertion.seed, 7u);
  EXPECT_EQ(c.dt, 2.0e-6);
  ASSERT_TRUE(c.has_gas());
  EXPECT_EQ(c.gas->formulation, ccdm::Formulation::A_surface);
  EXPECT_EQ(c.gas->di_felice_form, ccdm::DiFeliceForm::feng2004);
  EXPECT_EQ(c.gas->coupling_scheme, 2);
  EXPECT_EQ(c.gas->coupling_interval, 4);
  EXPECT_EQ(c.gas->voidage, ccdm::VoidageMethod::centroid);
  EXPECT_EQ(c.gas->walls, ccdm::GasWalls::free_slip);
  EXPECT_EQ(c.gas->solver.rtol, 1e-6);
  EXPECT_EQ(c.gas->solver.petsc_options, "-ksp_type cg");
  ASSERT_EQ(c.phases.size(), 3u);
  EXPECT_FALSE(c.phases[0].gas);
  EXPECT_TRUE(c.phases[1].gas);
  EXPECT_EQ(c.phases[1].inlet_velocity, 1.3);
  EXPECT_EQ(c.output.snapshot_every, 0);
  EXPECT_EQ(c.output.lacey.cells, (std::array<int, 3>{5, 1, 10}));
  EXPECT_EQ(c.output.profile_layers, 10);
}

TEST(CaseLoad, SetOverridesByPathAndIndexInOrder) {
  const Case c = load_case(kFull, {"time.dt=1.0e-6", "phases.1.inlet_velocity=1.6", "gas.cells=[10,1,40]",
                                   "domain.gravity=[0, 0, -1]", "species.1.count=7", "species.1.count=9",
                                   "materials.steel.damping=0.05", "output.lacey.min_particles=2"});
  EXPECT_EQ(c.dt, 1.0e-6);
  EXPECT_EQ(c.phases[1].inlet_velocity, 1.6);
  EXPECT_EQ(c.gas->cells, (std::array<int, 3>{10, 1, 40}));
  EXPECT_EQ(c.domain.gravity, (ccdm::Vec3{0, 0, -1}));
  EXPECT_EQ(c.species[1].count, 9);  // the later --set wins
  EXPECT_EQ(c.materials[1].damping, 0.05);
  EXPECT_EQ(c.output.lacey.min_particles, 2);
  // A key the schema allows but the file leaves out may be set.
  EXPECT_EQ(load_case(kMinimal, {"insertion.seed=42"}).insertion.seed, 42u);
}

TEST(CaseLoad, SetErrorsNameTheArgument) {
  std::string e = load_error(kMinimal, {"time.dtt=1e-6"});
  EXPECT_NE(e.find("--set time.dtt=1e-6"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'dt'?"), std::string::npos) << e;
  e = load_error(kMinimal, {"phases.2.duration=1"});
  EXPECT_NE(e.find("out of range"), std::string::npos) << e;
  e = load_error(kMinimal, {"time.dt=-1"});
  EXPECT_NE(e.find("--set time.dt=-1: time.dt: found -1"), std::string::npos) << e;
  // An error in the file (not in the --set value) keeps its line number.
  e = load_error(kData + "/bad_cases/dt_zero.yaml", {"species.0.count=3"});
  EXPECT_NE(e.find("dt_zero.yaml:12:12: time.dt"), std::string::npos) << e;
}

template <class E>
void expect_every_choice(const std::string& file, const std::string& key, std::vector<std::string> extra,
                         E (*get)(const Case&)) {
  for (const auto& row : ccdm::input::EnumTable<E>::rows) {
    std::vector<std::string> sets = extra;
    sets.push_back(key + "=" + std::string(row.name));
    const Case c = load_case(file, sets);
    EXPECT_EQ(get(c), row.value) << key << " = " << row.name;
    EXPECT_EQ(ccdm::input::name_of(row.value), row.name);
    EXPECT_FALSE(row.description.empty());
  }
}

TEST(CaseLoad, EveryEnumValueOfEveryRegistryParses) {
  expect_every_choice<ccdm::BoundaryKind>(kFull, "domain.boundaries.y", {},
                                          [](const Case& c) { return c.domain.boundaries[1]; });
  expect_every_choice<ccdm::ContactModel>(kFull, "contact.model", {"contact={normal_stiffness: 700}"},
                                          [](const Case& c) { return c.contact.model; });
  expect_every_choice<ccdm::TensileForce>(kFull, "contact.tensile_force", {},
                                          [](const Case& c) { return c.contact.tensile_force; });
  expect_every_choice<ccdm::InsertionMethod>(kPacking, "insertion.method", {"species.0.count=2", "species.1.count=1"},
                                             [](const Case& c) { return c.insertion.method; });
  expect_every_choice<ccdm::Formulation>(kFull, "gas.formulation", {},
                                         [](const Case& c) { return c.gas->formulation; });
  expect_every_choice<ccdm::DragLaw>(kFull, "gas.drag", {}, [](const Case& c) { return c.gas->drag; });
  expect_every_choice<ccdm::DiFeliceForm>(kFull, "gas.di_felice_form", {},
                                          [](const Case& c) { return c.gas->di_felice_form; });
  expect_every_choice<ccdm::VoidageMethod>(kFull, "gas.voidage", {}, [](const Case& c) { return c.gas->voidage; });
  expect_every_choice<ccdm::GasWalls>(kFull, "gas.walls", {}, [](const Case& c) { return c.gas->walls; });
}

TEST(CaseLoad, LinearSpringDashpotTangentialDefaultsToTwoSeventhsOfNormal) {
  const Case c = load_case(kMinimal, {"contact={model: linear-spring-dashpot, normal_stiffness: 700}"});
  EXPECT_EQ(c.contact.normal_stiffness, 700);
  EXPECT_DOUBLE_EQ(c.contact.tangential_stiffness, 200);
  const Case d = load_case(kMinimal, {"contact={model: linear-spring-dashpot, normal_stiffness: 700, "
                                      "tangential_stiffness: 50, restitution: 0.7}"});
  EXPECT_EQ(d.contact.tangential_stiffness, 50);
  EXPECT_EQ(d.contact.restitution, 0.7);
}

TEST(CaseLoad, IgnoredKeysAreWarnedAbout) {
  const Case c = load_case(kMinimal, {"contact={model: hertz-mindlin, restitution: 0.8}"});
  EXPECT_TRUE(has_warning(c.load_warnings, "contact.restitution is ignored"));
  EXPECT_TRUE(has_warning(ccdm::input::inspect_case(c), "contact.restitution is ignored"));
}

TEST(CaseLoad, ResolvedYamlLoadsBackToTheSameCase) {
  for (const auto& [file, sets] : std::vector<std::pair<std::string, std::vector<std::string>>>{
           {kMinimal, {}},
           {kFull, {}},
           {kPacking, {}},
           {kFull, {"contact={model: linear-spring-dashpot, normal_stiffness: 1.5e3, restitution: 0.6}"}},
           {kFull, {"contact.model=hertz-restitution", "gas.drag=koch-hill", "time.dt=3.3e-7"}},
           {kFull, {"phases.1.inlet_ramp=0.25"}},
           {kPacking, {"insertion.seed=5", "insertion.region={lo: [0, 0, 0]}", "phases.0.name=p.1"}},
           {kMinimal, {"insertion={method: checkpoint, file: packing.csv}"}}}) {
    const Case a = load_case(file, sets);
    const std::string copy = temp_file("resolved_" + a.name + ".yaml", a.resolved_yaml);
    const Case b = load_case(copy);
    SCOPED_TRACE(file);
    expect_same_case(a, b);
  }
}

TEST(CaseLoad, FileInsertionTakesCountsFromTheFile) {
  const Case c = load_case(kPacking);
  EXPECT_EQ(c.insertion.method, ccdm::InsertionMethod::file);
  EXPECT_TRUE(fs::path(c.insertion.file).is_absolute());
  EXPECT_EQ(fs::path(c.insertion.file), fs::path(kData) / "cases" / "packing.csv");
  EXPECT_EQ(c.species[0].count, 2);
  EXPECT_EQ(c.species[1].count, 1);
}

TEST(CaseInspect, RayleighAndHertzTimesMatchPhysicsMd) {
  // PHYSICS.md 1.4: 1 mm glass (E = 1e8, nu = 0.3, rho = 2500): t_R = 1.368e-5 s.
  const double tr = ccdm::input::rayleigh_time(0.5e-3, 2500, 1e8, 0.3);
  EXPECT_NEAR(tr, 1.368e-5, 0.0005e-5);
  // Hertz: t_c = 2.943275 delta_max / v0, delta_max = (5 m* v0^2 / (4 K))^(2/5), K = 4/3 E* sqrt(R*)
  // (the same result from the other closed form, PHYSICS.md 1.4). 1 mm pair: 16 steps of 2.5e-6 s.
  const double m = 2500 * std::numbers::pi / 6 * 1e-9, m_eff = m / 2, r_eff = 0.25e-3;
  const double e_eff = 1e8 / (2 * (1 - 0.09));
  const double k = 4.0 / 3.0 * e_eff * std::sqrt(r_eff);
  const double delta_max = std::pow(5 * m_eff / (4 * k), 0.4);
  const double tc_ref = 2.943275 * delta_max;
  const double tc = ccdm::input::hertz_collision_time(m_eff, r_eff, e_eff, 1.0);
  EXPECT_NEAR(tc / tc_ref, 1.0, 2e-4);
  EXPECT_EQ(std::lround(tc / 2.5e-6), 16);
}

TEST(CaseInspect, WarnsOnStepsTooLargeForContactsAndGas) {
  // The paper's step (0.18 t_R, 16 steps per collision) is fine.
  EXPECT_TRUE(ccdm::input::inspect_case(load_case(kMinimal)).empty());
  // 3e-6 s = 0.22 t_R (warn) but still 13.5 steps per collision (no collision warning).
  auto w = ccdm::input::inspect_case(load_case(kMinimal, {"time.dt=3e-6"}));
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("0.22 of the Rayleigh time"), std::string::npos) << w[0];
  // 5e-6 s: 0.37 t_R and 8.1 steps per collision: both warnings.
  w = ccdm::input::inspect_case(load_case(kMinimal, {"time.dt=5e-6"}));
  EXPECT_TRUE(has_warning(w, "0.37 of the Rayleigh time"));
  EXPECT_TRUE(has_warning(w, "beads-beads"));
  EXPECT_TRUE(has_warning(w, "with only 8.1 steps"));
  // Gas cells of 0.01/20 = 0.5 mm < 1 mm along x, and a gas step of 500 * 2.5e-6 = 1.25e-3 s.
  w = ccdm::input::inspect_case(
      load_case(kMinimal, {"gas={cells: [20, 1, 10], coupling_interval: 500}", "phases.0.gas=on"}));
  EXPECT_TRUE(has_warning(w, "along x (gas.cells) is smaller than the largest particle diameter"));
  EXPECT_FALSE(has_warning(w, "along z"));
  EXPECT_TRUE(has_warning(w, "gas step"));
}

TEST(CasePacking, ReadsEveryColumnLayout) {
  const Case c = load_case(kMinimal, {"species.0.count=0"});
  const auto p = ccdm::input::read_packing_csv(kData + "/cases/packing.csv", load_case(kPacking));
  ASSERT_EQ(p.size(), 3u);
  EXPECT_EQ(p[0].species, 0);
  EXPECT_EQ(p[1].species, 1);
  EXPECT_EQ(p[0].x, (ccdm::Vec3{0.002, 0.003, 0.004}));
  EXPECT_EQ(p[0].v, (ccdm::Vec3{0.1, 0.2, 0.3}));
  EXPECT_EQ(p[0].omega, (ccdm::Vec3{1, 2, 3}));
  EXPECT_EQ(p[1].x, (ccdm::Vec3{0.005, 0.005, 0.010}));
  EXPECT_EQ(p[2].omega, (ccdm::Vec3{0, 0, -4}));
  const auto q = ccdm::input::read_packing_csv(temp_file("p4.csv", "species,x,y,z\nbeads,0.001,0.002,0.003\n"), c);
  ASSERT_EQ(q.size(), 1u);
  EXPECT_EQ(q[0].v, (ccdm::Vec3{}));
  const auto w = ccdm::input::read_packing_csv(
      temp_file("p7w.csv", "species,x,y,z,wx,wy,wz\r\nbeads,0.001,0.002,0.003,4,5,6\r\n"), c);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].omega, (ccdm::Vec3{4, 5, 6}));
  EXPECT_EQ(w[0].v, (ccdm::Vec3{}));
}

TEST(CasePacking, ErrorsNameFileAndLine) {
  const Case c = load_case(kMinimal);
  auto error_of = [&](const std::string& name, const std::string& text) {
    const std::string path = temp_file(name, text);
    try {
      ccdm::input::read_packing_csv(path, c);
    } catch (const ccdm::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_of("e1.csv", "species,x,y,z\nbeads,0.001,0.002\n").find("e1.csv:2: found 3 fields"),
            std::string::npos);
  EXPECT_NE(error_of("e2.csv", "species,x,y,z\n\nbeads,0.001,abc,0.003\n").find("e2.csv:3: y: found 'abc'"),
            std::string::npos);
  EXPECT_NE(error_of("e3.csv", "species,x,y,z\nbeads,-0.001,0.002,0.003\n").find("e3.csv:2: x: found -0.001"),
            std::string::npos);
  EXPECT_NE(error_of("e4.csv", "").find("e4.csv:1: the file is empty"), std::string::npos);
  EXPECT_NE(error_of("e5.csv", "species,x,y,z,vx\n").find("e5.csv:1: found the header"), std::string::npos);
}
