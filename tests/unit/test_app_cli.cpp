// The command line of SPEC.md through the real `ccdm` binary: version, check report, exit codes
// of misuse, `run` writes nothing for an invalid case, and errors/output printed once under MPI.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "test_app_run.hpp"

namespace fs = std::filesystem;
using ccdm_test::count_of;
using ccdm_test::run_program;

namespace {

const std::string kExe = CCDM_EXE;
const std::string kData = CCDM_TEST_DATA_DIR;
const std::string kMinimal = kData + "/cases/minimal.yaml";
const std::string kFull = kData + "/cases/full.yaml";

bool contains(const std::string& text, const std::string& word) { return text.find(word) != std::string::npos; }

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("ccdm_test_app_cli_" + std::to_string(getpid())) / name;
  fs::create_directories(p.parent_path());
  fs::remove_all(p);
  return p;
}

// The YAML part of `ccdm check` output (everything before the first "# " report line).
std::string yaml_part(const std::string& out) { return out.substr(0, out.find("\n# ccdm check") + 1); }

}  // namespace

TEST(AppCli, VersionNamesEveryLibrary) {
  const auto r = run_program({kExe, "version"});
  EXPECT_EQ(r.code, 0) << r.err;
  for (const char* w :
       {"ccdm 0.", "git revision: ", "MPI: ", "Open MPI", "PETSc: 3.", "HDF5: 1.", "METIS: 5.", "Eigen: 3."})
    EXPECT_TRUE(contains(r.out, w)) << w << " missing in:\n" << r.out;
}

TEST(AppCli, MisuseExitsTwoWithOneMessage) {
  const std::vector<std::vector<std::string>> cases{
      {kExe},
      {kExe, "frobnicate"},
      {kExe, "check"},
      {kExe, "check", kMinimal, "--bogus"},
      {kExe, "run"},
      {kExe, "check", kMinimal, "--", "-ksp_type", "cg"},
      {kExe, "check", kData + "/cases/does_not_exist.yaml"},
  };
  for (const auto& args : cases) {
    const auto r = run_program(args);
    SCOPED_TRACE(args.size() > 1 ? args[1] : "(no arguments)");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(r.err.rfind("ccdm: error: ", 0), 0u) << r.err;
    EXPECT_EQ(count_of(r.err, "ccdm: error: "), 1) << r.err;
  }
  EXPECT_TRUE(contains(run_program({kExe, "check", kData + "/cases/does_not_exist.yaml"}).err, "cannot open"));
}

TEST(AppCli, HelpExitsZero) {
  const auto r = run_program({kExe, "--help"});
  EXPECT_EQ(r.code, 0);
  for (const char* w : {"run", "check", "version"}) EXPECT_TRUE(contains(r.out, w)) << r.out;
}

TEST(AppCli, CheckPrintsResolvedCaseModulesAndCost) {
  const auto r = run_program({kExe, "check", kMinimal});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("name: minimal\n", 0), 0u) << r.out;
  for (const char* w : {"gravity: [0, 0, -9.81]", "gas: off — no gas block",
                        "tangential friction: off — sliding_friction is 0 for every material",
                        "rolling friction: off — rolling_friction is 0 for every material",
                        "per-species diagnostics: off — one species", "contact: hertz-mindlin", "warnings: none",
                        "memory estimate: 0.04 MB"})
    EXPECT_TRUE(contains(r.out, w)) << w << " missing in:\n" << r.out;
  // 100 particles x 0.01 s / 2.5e-6 s = 4000 steps = 4e5 particle-steps.
  EXPECT_TRUE(contains(r.out, "estimated cost: 4e+05 particle-steps")) << r.out;

  const auto f = run_program({kExe, "check", kFull, "--set", "gas.drag=beetstra", "--set", "time.dt=5e-6"});
  ASSERT_EQ(f.code, 0) << f.err;
  for (const char* w :
       {"gas: on — 1600 cells (20 x 1 x 80)", "formulation: A-surface", "drag: beetstra",
        "coupling scheme 2, every 4 DEM step(s)", "gas is two-dimensional: one cell along y", "tangential friction: on",
        "rolling friction: on", "per-species diagnostics: on (2 species)", "snapshots: off — snapshot_every is 0",
        "periodic boundaries: on along x", "# warning: time.dt = 5e-06 s is", "of the Rayleigh time",
        "# warning: gas.di_felice_form is ignored with gas.drag beetstra"})
    EXPECT_TRUE(contains(f.out, w)) << w << " missing in:\n" << f.out;
}

TEST(AppCli, CheckOutputIsAValidCaseThatResolvesToItself) {
  const auto a = run_program({kExe, "check", kFull, "--set", "phases.1.inlet_velocity=1.6"});
  ASSERT_EQ(a.code, 0) << a.err;
  const fs::path copy = scratch("resolved.yaml");
  std::ofstream(copy) << a.out;  // the report lines are YAML comments
  const auto b = run_program({kExe, "check", copy.string()});
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_EQ(yaml_part(a.out), yaml_part(b.out));
  EXPECT_TRUE(contains(b.out, "inlet_velocity: 1.6"));
}

TEST(AppCli, RunOnAnInvalidCaseWritesNothing) {
  const fs::path out = scratch("run_out");
  auto r = run_program({kExe, "run", kData + "/bad_cases/dt_zero.yaml", "--out", out.string(), "--quiet"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "time.dt: found 0")) << r.err;
  EXPECT_FALSE(fs::exists(out));
  // An existing (empty) run folder stays empty, also for a bad --set.
  fs::create_directories(out);
  r = run_program({kExe, "run", kMinimal, "--out", out.string(), "--set", "gas.cells=[0,1,1]"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(fs::is_empty(out));
  r = run_program({kExe, "run", kMinimal, "--out", out.string(), "--restart", out.string() + "/no_checkpoint.h5"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "--restart")) << r.err;
  EXPECT_TRUE(fs::is_empty(out));
}

// Bad PETSc options (after `--` or gas.solver.petsc_options), PETSc options for a case without
// gas, and a --restart file that is not a checkpoint all stop the run before the run folder
// exists (the PETSc options by a throwaway gas solver step, src/app/main.cpp).
TEST(AppCli, BadPetscOptionsAndRestartFileLeaveNoRunFolder) {
  const std::string gas = kData + "/stability/gas_small.yaml", dem = kData + "/stability/dem_small.yaml";
  const fs::path out = scratch("petsc_out");
  auto r = run_program({kExe, "run", gas, "--out", out.string(), "--quiet", "--", "-ksp_rtoll", "1e-3"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "unused PETSc option(s)") && contains(r.err, "-ksp_rtoll")) << r.err;
  EXPECT_FALSE(fs::exists(out));
  r = run_program({kExe, "run", gas, "--out", out.string(), "--quiet", "--set",
                   "gas.solver.petsc_options='-pc_type gamg -pc_gamg_thresholdd 0.1'"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "-pc_gamg_thresholdd")) << r.err;
  EXPECT_FALSE(fs::exists(out));
  r = run_program({kExe, "run", dem, "--out", out.string(), "--quiet", "--", "-log_view"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "no gas block") && contains(r.err, "-log_view")) << r.err;
  EXPECT_FALSE(fs::exists(out));
  // a file that exists but is no checkpoint: an I/O error (exit 1) naming it, no folder either
  r = run_program({kExe, "run", dem, "--out", out.string(), "--quiet", "--restart", dem});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, dem)) << r.err;
  EXPECT_FALSE(fs::exists(out));
  // valid PETSc options run (two steps of gas)
  r = run_program({kExe, "run", gas, "--out", out.string(), "--quiet", "--set", "phases.0.duration=2.5e-6", "--set",
                   "phases.1.duration=5e-6", "--", "-ksp_type", "cg", "-pc_type", "jacobi"});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "run.json"));
}

TEST(AppCli, UnderMpiOnlyRankZeroPrints) {
  const std::string mpiexec = CCDM_MPIEXEC;
  auto r = run_program({mpiexec, "--oversubscribe", "-np", "2", kExe, "check", kData + "/bad_cases/bad_drag.yaml"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(count_of(r.err, "ccdm: error: "), 1) << r.err;
  EXPECT_TRUE(contains(r.err, "gas.drag: found 'wen-yu'")) << r.err;
  r = run_program({mpiexec, "--oversubscribe", "-np", "2", kExe, "check", kMinimal});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(count_of(r.out, "name: minimal"), 1) << r.out;
}
