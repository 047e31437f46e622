// The table of malformed inputs: every file in tests/data/bad_cases/*.yaml (and bad --set
// arguments on a valid case) run through the real `ccdm check` binary. Each row gives the exit
// code and the words the message must contain: the file:line:col (or the --set argument), the
// key path, what was found and what is allowed.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "test_app_run.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kExe = CCDM_EXE;
const std::string kBad = std::string(CCDM_TEST_DATA_DIR) + "/bad_cases/";
const std::string kMinimal = std::string(CCDM_TEST_DATA_DIR) + "/cases/minimal.yaml";

struct Row {
  std::string file;               // in bad_cases/, or "" for cases/minimal.yaml
  std::vector<std::string> sets;  // --set arguments
  int code;
  std::vector<std::string> words;  // the message must contain each
};

const std::vector<Row>& table() {
  static const std::vector<Row> rows{
      // YAML syntax
      {"syntax_unclosed_flow.yaml", {}, 2, {"syntax_unclosed_flow.yaml:8:8:", "YAML syntax error", "end of map flow"}},
      {"syntax_bad_indent.yaml", {}, 2, {"syntax_bad_indent.yaml:5:4:", "YAML syntax error"}},
      {"syntax_unclosed_list.yaml", {}, 2, {"syntax_unclosed_list.yaml:5:5:", "YAML syntax error", "sequence"}},
      {"empty.yaml", {}, 2, {"empty.yaml:1:1:", "empty", "name, domain, materials, species and phases"}},
      {"top_is_list.yaml", {}, 2, {"top_is_list.yaml:2:1:", "found a list of 2", "expected a map with keys name"}},
      // unknown keys at every depth, with did-you-mean
      {"unknown_top_key.yaml",
       {},
       2,
       {"unknown_top_key.yaml:12:1:", "outptu: unknown key 'outptu'", "did you mean 'output'?",
        "allowed keys at the top level"}},
      {"unknown_domain_key.yaml",
       {},
       2,
       {"unknown_domain_key.yaml:6:3:", "domain.grvity", "did you mean 'gravity'?", "lo, hi, gravity, boundaries"}},
      {"unknown_material_key.yaml",
       {},
       2,
       {"unknown_material_key.yaml:7:49:", "materials.glass.poison_ratio", "did you mean 'poisson_ratio'?"}},
      {"unknown_species_key.yaml",
       {},
       2,
       {"unknown_species_key.yaml:9:19:", "species.0.diamter", "did you mean 'diameter'?"}},
      {"unknown_gas_solver_key.yaml",
       {},
       2,
       {"unknown_gas_solver_key.yaml:14:12:", "gas.solver.rtoll", "did you mean 'rtol'?", "rtol, petsc_options"}},
      {"unknown_lacey_key.yaml",
       {},
       2,
       {"unknown_lacey_key.yaml:13:29:", "output.lacey.min_particle", "did you mean 'min_particles'?"}},
      {"unknown_phase_key.yaml", {}, 2, {"unknown_phase_key.yaml:12:34:", "phases.1.gass", "did you mean 'gas'?"}},
      {"unknown_boundary_axis.yaml",
       {},
       2,
       {"unknown_boundary_axis.yaml:6:25:", "domain.boundaries.w", "unknown key 'w'", "x, y, z"}},
      // missing required keys
      {"missing_name.yaml", {}, 2, {"missing_name.yaml:2:1:", "name: missing", "required"}},
      {"missing_domain_hi.yaml", {}, 2, {"missing_domain_hi.yaml:4:3:", "domain.hi: missing", "list of 3 numbers"}},
      {"missing_materials.yaml", {}, 2, {"missing_materials.yaml:2:1:", "materials: missing"}},
      {"missing_species.yaml", {}, 2, {"missing_species.yaml:2:1:", "species: missing"}},
      {"missing_phases.yaml", {}, 2, {"missing_phases.yaml:2:1:", "phases: missing"}},
      {"missing_density.yaml",
       {},
       2,
       {"missing_density.yaml:7:10:", "materials.glass.density: missing", "> 0 (kg/m^3)"}},
      {"missing_diameter.yaml", {}, 2, {"missing_diameter.yaml:9:5:", "species.0.diameter: missing"}},
      {"missing_count.yaml", {}, 2, {"missing_count.yaml:9:5:", "species.0.count: missing", "integer >= 0"}},
      {"missing_duration.yaml", {}, 2, {"missing_duration.yaml:11:5:", "phases.0.duration: missing"}},
      {"missing_species_material.yaml",
       {},
       2,
       {"missing_species_material.yaml:10:5:", "species.0.material: missing", "only when there is one material"}},
      {"missing_lsd_stiffness.yaml",
       {},
       2,
       {"missing_lsd_stiffness.yaml:13:3:", "contact.normal_stiffness: missing", "> 0 (N/m)"}},
      {"missing_insertion_file_key.yaml", {}, 2, {"missing_insertion_file_key.yaml:13:3:", "insertion.file: missing"}},
      // wrong types and inconsistent sizes
      {"lo_scalar.yaml", {}, 2, {"lo_scalar.yaml:4:7:", "domain.lo: found '0.0'", "list of 3 numbers"}},
      {"lo_two_components.yaml",
       {},
       2,
       {"lo_two_components.yaml:4:7:", "domain.lo: found a list of 2", "list of 3 numbers"}},
      {"density_quoted.yaml",
       {},
       2,
       {"density_quoted.yaml:7:20:", "materials.glass.density", "the string \"2500\"", "remove the quotes"}},
      {"density_word.yaml",
       {},
       2,
       {"density_word.yaml:7:20:", "materials.glass.density: found 'heavy'", "a number > 0"}},
      {"count_float.yaml", {}, 2, {"count_float.yaml:9:43:", "species.0.count", "'2.5', which is not an integer"}},
      {"cells_float.yaml", {}, 2, {"cells_float.yaml:13:14:", "gas.cells.1", "not an integer"}},
      {"cells_four.yaml",
       {},
       2,
       {"cells_four.yaml:13:10:", "gas.cells: found a list of 4", "list of 3 positive integers"}},
      {"materials_list.yaml",
       {},
       2,
       {"materials_list.yaml:7:3:", "materials: found a list of 1", "a map of one or more materials"}},
      {"species_empty.yaml", {}, 2, {"species_empty.yaml:8:10:", "species: found a list of 0", "one or more species"}},
      {"phases_empty.yaml", {}, 2, {"phases_empty.yaml:10:9:", "phases: found a list of 0", "one or more phases"}},
      {"gas_bool_word.yaml", {}, 2, {"gas_bool_word.yaml:11:41:", "phases.0.gas: found 'maybe'", "on or off"}},
      {"duplicate_key.yaml", {}, 2, {"duplicate_key.yaml:12:1:", "name: duplicate key 'name'"}},
      {"duplicate_species.yaml", {}, 2, {"duplicate_species.yaml:10:12:", "species.1.name", "a second time"}},
      // out of range
      {"diameter_negative.yaml",
       {},
       2,
       {"diameter_negative.yaml:9:29:", "species.0.diameter: found -0.001", "> 0 (m)"}},
      {"density_zero.yaml", {}, 2, {"density_zero.yaml:7:20:", "materials.glass.density: found 0", "> 0"}},
      {"youngs_negative.yaml",
       {},
       2,
       {"youngs_negative.yaml:7:42:", "materials.glass.youngs_modulus: found -1.0e8", "> 0 (Pa)"}},
      {"poisson_half.yaml",
       {},
       2,
       {"poisson_half.yaml:7:64:", "materials.glass.poisson_ratio: found 0.5", "in (-1, 0.5)"}},
      {"friction_negative.yaml",
       {},
       2,
       {"friction_negative.yaml:7:87:", "materials.glass.sliding_friction: found -0.1", ">= 0"}},
      {"damping_negative.yaml", {}, 2, {"damping_negative.yaml:7:78:", "materials.glass.damping: found -0.2", ">= 0"}},
      {"count_negative.yaml", {}, 2, {"count_negative.yaml:9:43:", "species.0.count: found -5", "integer >= 0"}},
      {"dt_zero.yaml", {}, 2, {"dt_zero.yaml:12:12:", "time.dt: found 0", "> 0 (s)"}},
      {"duration_negative.yaml", {}, 2, {"duration_negative.yaml:11:30:", "phases.0.duration: found -1", "> 0 (s)"}},
      {"name_bad_chars.yaml", {}, 2, {"name_bad_chars.yaml:2:7:", "name: found 'my case!'", "letters, digits"}},
      {"hi_below_lo.yaml", {}, 2, {"hi_below_lo.yaml:5:7:", "domain.hi", "y = -0.01 not above domain.lo", "hi > lo"}},
      {"cells_zero.yaml", {}, 2, {"cells_zero.yaml:13:11:", "gas.cells.0: found 0", "positive integer"}},
      {"coupling_scheme_4.yaml", {}, 2, {"coupling_scheme_4.yaml:14:20:", "gas.coupling_scheme: found 4", "1, 2 or 3"}},
      {"coupling_interval_0.yaml",
       {},
       2,
       {"coupling_interval_0.yaml:14:22:", "gas.coupling_interval: found 0", "integer in [1,"}},
      {"damping_prefactor_7.yaml",
       {},
       2,
       {"damping_prefactor_7.yaml:12:52:", "contact.damping_prefactor: found 7", "6 or 8"}},
      {"restitution_above_one.yaml",
       {},
       2,
       {"restitution_above_one.yaml:12:50:", "contact.restitution: found 1.2", "in (0, 1]"}},
      {"inlet_velocity_negative.yaml",
       {},
       2,
       {"inlet_velocity_negative.yaml:11:54:", "phases.0.inlet_velocity: found -1.0", ">= 0 (m/s)"}},
      {"timeseries_zero.yaml", {}, 2, {"timeseries_zero.yaml:12:28:", "output.timeseries_every: found 0", "> 0"}},
      {"snapshot_negative.yaml", {}, 2, {"snapshot_negative.yaml:12:26:", "output.snapshot_every: found -0.1", ">= 0"}},
      {"profile_layers_zero.yaml",
       {},
       2,
       {"profile_layers_zero.yaml:13:21:", "output.profile.layers: found 0", "integer in [1,"}},
      {"lacey_cells_zero.yaml",
       {},
       2,
       {"lacey_cells_zero.yaml:13:22:", "output.lacey.cells.1: found 0", "positive integer"}},
      {"seed_negative.yaml", {}, 2, {"seed_negative.yaml:12:35:", "insertion.seed: found -3", "integer >= 0"}},
      // bad enum values: the valid choices come from the registry tables
      {"bad_boundary.yaml",
       {},
       2,
       {"bad_boundary.yaml:6:19:", "domain.boundaries.x: found 'perodic'", "did you mean 'periodic'?",
        "valid choices are: wall, periodic"}},
      {"bad_contact_model.yaml",
       {},
       2,
       {"bad_contact_model.yaml:13:10:", "contact.model: found 'hertz'",
        "valid choices are: hertz-mindlin, hertz-restitution, linear-spring-dashpot"}},
      {"bad_drag.yaml",
       {},
       2,
       {"bad_drag.yaml:14:9:", "gas.drag: found 'wen-yu'",
        "valid choices are: di-felice, ergun-wen-yu, koch-hill, beetstra, schiller-naumann"}},
      {"bad_formulation.yaml",
       {},
       2,
       {"bad_formulation.yaml:14:16:", "gas.formulation: found 'C'", "valid choices are: A, A-surface, B"}},
      {"bad_insertion_method.yaml",
       {},
       2,
       {"bad_insertion_method.yaml:12:21:", "insertion.method: found 'lattice'",
        "valid choices are: random, file, checkpoint"}},
      {"bad_tensile_force.yaml",
       {},
       2,
       {"bad_tensile_force.yaml:12:26:", "contact.tensile_force: found 'clip'", "did you mean 'clamp'?",
        "allow, clamp"}},
      // references and consistency
      {"unknown_material_ref.yaml",
       {},
       2,
       {"unknown_material_ref.yaml:9:58:", "species.0.material: found 'glas'", "did you mean 'glass'?",
        "valid choices are: glass"}},
      {"unknown_wall_material.yaml",
       {},
       2,
       {"unknown_wall_material.yaml:12:16:", "wall_material: found 'steel'", "valid choices are: glass"}},
      {"gas_on_without_gas_block.yaml",
       {},
       2,
       {"gas_on_without_gas_block.yaml:11:41:", "phases.0.gas", "no gas block", "expected off, or add a gas block"}},
      {"inlet_velocity_without_gas_block.yaml",
       {},
       2,
       {"inlet_velocity_without_gas_block.yaml:11:54:", "phases.0.inlet_velocity", "no gas block"}},
      {"periodic_z_with_gas.yaml",
       {},
       2,
       {"periodic_z_with_gas.yaml:6:19:", "domain.boundaries.z: periodic", "expected z: wall"}},
      {"region_outside_domain.yaml",
       {},
       2,
       {"region_outside_domain.yaml:13:37:", "insertion.region.hi", "z = 0.03 above domain.hi = 0.02",
        "inside the domain"}},
      {"region_hi_below_lo.yaml",
       {},
       2,
       {"region_hi_below_lo.yaml:13:38:", "insertion.region.hi", "z = 0.005 not above insertion.region.lo"}},
      // impossible fills and insertion files
      {"overfull_region.yaml",
       {},
       2,
       {"overfull_region.yaml:9:3:", "species:", "fill 0.654 of the insertion region", "cannot fill more than 0.55"}},
      {"particle_wider_than_region.yaml",
       {},
       2,
       {"particle_wider_than_region.yaml:13:11:", "insertion.region",
        "0.003 m along y, smaller than the diameter 0.004 m"}},
      {"missing_insertion_file.yaml",
       {},
       2,
       {"missing_insertion_file.yaml:14:9:", "insertion.file: found 'no_such_packing.csv'", "does not exist",
        "relative to the case file"}},
      {"packing_unknown_species.yaml",
       {},
       2,
       {"packing_unknown_species.yaml:12:33:", "insertion.file", "packing_unknown_species.csv:3: species: found 'beds'",
        "did you mean 'beads'?"}},
      {"packing_outside_domain.yaml",
       {},
       2,
       {"packing_outside_domain.yaml:12:33:", "packing_outside_domain.csv:3: z: found 0.025", "outside the domain"}},
      {"packing_count_mismatch.yaml",
       {},
       2,
       {"packing_count_mismatch.yaml:9:43:", "species.0.count: found 5", "holds 2 particles of species 'beads'"}},
      {"packing_bad_header.yaml",
       {},
       2,
       {"packing_bad_header.yaml:12:33:", "packing_bad_header.csv:1: found the header",
        "species,x,y,z[,vx,vy,vz][,wx,wy,wz]"}},
      // bad --set paths and values on a valid case: the message names the --set argument
      {"",
       {"time.dtt=1e-6"},
       2,
       {"minimal.yaml: --set time.dtt=1e-6:", "time.dtt: unknown key 'dtt'", "did you mean 'dt'?"}},
      {"", {"gass.density=1"}, 2, {"--set gass.density=1:", "gass: unknown key", "did you mean 'gas'?"}},
      {"",
       {"phases.3.duration=1"},
       2,
       {"--set phases.3.duration=1:", "index 3 is out of range", "'phases' has 1 entries"}},
      {"", {"phases.x.duration=1"}, 2, {"--set phases.x.duration=1:", "'phases' is a list", "found 'x'"}},
      {"", {"name.sub=1"}, 2, {"--set name.sub=1:", "'name' is a single value", "no key 'sub'"}},
      {"", {"time.dt=-1"}, 2, {"--set time.dt=-1:", "time.dt: found -1", "> 0 (s)"}},
      {"", {"gas.cells=[20,1"}, 2, {"--set gas.cells=[20,1:", "not valid YAML"}},
      {"", {"novalue"}, 2, {"--set novalue:", "expected KEY=VALUE"}},
      {"", {"domain..lo=1"}, 2, {"--set domain..lo=1:", "not a key path"}},
      {"",
       {"contact.model=hertz"},
       2,
       {"--set contact.model=hertz:", "contact.model: found 'hertz'",
        "valid choices are: hertz-mindlin, hertz-restitution, linear-spring-dashpot"}},
      {"", {"species.0.count=2.5"}, 2, {"--set species.0.count=2.5:", "species.0.count", "not an integer"}},
      {"",
       {"species.0.count=1e4"},
       2,
       {"--set species.0.count=1e4:", "written as a floating-point number", "write 10000"}},
      {"", {"materials.glass.density=\"2500\""}, 2, {"materials.glass.density", "remove the quotes"}},
      {"",
       {"output.lacey.cells=[1,2]"},
       2,
       {"--set output.lacey.cells=[1,2]:", "output.lacey.cells: found a list of 2"}},
      {"", {"phases.0={name: a}"}, 2, {"--set phases.0={name: a}:", "phases.0.duration: missing"}},
      {"", {"phases.0.gas=on"}, 2, {"--set phases.0.gas=on:", "phases.0.gas", "no gas block"}},
      {"", {"time.dt=1e-6", "species.0.diameter=0"}, 2, {"--set species.0.diameter=0:", "species.0.diameter: found 0"}},
      {"",
       {"contact.neighbor_skin=0"},
       2,
       {"--set contact.neighbor_skin=0:", "contact.neighbor_skin: found 0", "> 0 (m)"}},
      {"",  // 2.5 mm gas cells: a skin above min(2 h, 4 h - d_max) = 5 mm leaves the gas halo
       {"gas={cells: [4, 1, 8]}", "phases.0.gas=on", "contact.neighbor_skin=0.006"},
       2,
       {"--set contact.neighbor_skin=0.006:", "contact.neighbor_skin: found 0.006 m", "at most 0.005 m"}},
  };
  return rows;
}

}  // namespace

TEST(CaseBadInputs, TableCoversEveryBadCaseFile) {
  std::set<std::string> in_table;
  for (const auto& row : table())
    if (!row.file.empty()) in_table.insert(row.file);
  int files = 0;
  for (const auto& e : fs::directory_iterator(kBad)) {
    if (e.path().extension() != ".yaml") continue;
    ++files;
    EXPECT_TRUE(in_table.count(e.path().filename().string())) << e.path() << " has no row in the table";
  }
  EXPECT_GE(files, 45);
  for (const auto& f : in_table) EXPECT_TRUE(fs::exists(kBad + f)) << f;
}

TEST(CaseBadInputs, CheckFailsWithFileLineKeyAndAllowed) {
  for (const auto& row : table()) {
    std::vector<std::string> args{kExe, "check", row.file.empty() ? kMinimal : kBad + row.file};
    for (const auto& s : row.sets) {
      args.push_back("--set");
      args.push_back(s);
    }
    const auto r = ccdm_test::run_program(args);
    SCOPED_TRACE(row.file.empty() ? "--set " + row.sets.back() : row.file);
    EXPECT_EQ(r.code, row.code) << r.err;
    EXPECT_EQ(r.err.rfind("ccdm: error: ", 0), 0u) << r.err;
    EXPECT_EQ(ccdm_test::count_of(r.err, "ccdm: error: "), 1) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;  // nothing on stdout for an invalid case
    for (const auto& w : row.words)
      EXPECT_NE(r.err.find(w), std::string::npos) << "missing '" << w << "' in: " << r.err;
  }
}
