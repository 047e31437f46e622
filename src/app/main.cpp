// ccdm: the command line of SPEC.md.
//   ccdm run   CASE.yaml [--out DIR] [--set KEY=VALUE]... [--restart FILE] [--quiet] [-- PETSC_OPTIONS...]
//   ccdm check CASE.yaml [--set KEY=VALUE]...
//   ccdm version
// Every rank parses and validates the case identically, so input errors are collective; only
// rank 0 prints. Exit codes: 0 ok, 1 other error, 2 invalid input (or command-line misuse),
// 3 numerical failure.
#include <fmt/format.h>
#include <mpi.h>
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <array>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include "ccdm/case/load.hpp"
#include "ccdm/core/error.hpp"
#include "ccdm/gas/gas_solver.hpp"
#include "ccdm/io/run_files.hpp"
#include "ccdm/parallel/cell_halo.hpp"
#include "ccdm/parallel/partitioner.hpp"
#include "ccdm/sim/simulation.hpp"
#include "check_report.hpp"
#include "versions.hpp"

namespace {

int g_rank = 0;
int g_size = 1;

void print_error(const std::string& msg) {
  if (g_rank == 0) std::fprintf(stderr, "ccdm: error: %s\n", msg.c_str());
}

std::string quote_arg(const std::string& a) {
  if (a.find_first_of(" \t\"'$") == std::string::npos && !a.empty()) return a;
  std::string q = "'";
  for (char ch : a) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

struct Options {
  std::string case_path;
  std::vector<std::string> sets;
  std::string out_dir;
  std::string restart;
  bool quiet = false;
  std::vector<std::string> petsc_args;
  std::string command_line;
};

int cmd_check(const Options& o) {
  const ccdm::Case c = ccdm::input::load_case(o.case_path, o.sets);
  const auto warnings = ccdm::input::inspect_case(c);
  if (g_rank == 0) {
    std::fputs(c.resolved_yaml.c_str(), stdout);
    std::fputs(ccdm::app::check_report(c, warnings).c_str(), stdout);
    std::fflush(stdout);
  }
  return 0;
}

// PETSc options (after `--` and gas.solver.petsc_options) are checked before the run folder
// exists: a throwaway gas solver on the case's grid (uniform voidage 1, no particles) takes
// one step, so that every option the solvers read is read, and an unused (misspelled) one is
// an input error (exit 2) that leaves nothing behind. Collective; skipped without options.
void check_petsc_options(const ccdm::Case& c, const std::vector<std::string>& petsc_args) {
  if (!c.has_gas()) {
    if (petsc_args.empty()) return;
    std::string list;
    for (const auto& a : petsc_args) list += (list.empty() ? "" : " ") + a;
    throw ccdm::InputError("options after `--` go to the PETSc solvers of the gas, and the case has no gas block: '" +
                           list + "' would be unused; remove them");
  }
  if (petsc_args.empty() && c.gas->solver.petsc_options.empty()) return;
  ccdm::gas::petsc_initialize(petsc_args);
  const ccdm::CellGrid grid{c.domain.lo, c.domain.hi, c.gas->cells};
  const std::vector<double> weight(std::size_t(grid.count()), 1.0);
  const ccdm::Partition part = ccdm::parallel::make_partition(grid, weight, MPI_COMM_WORLD);
  std::array<bool, 3> periodic{};
  for (int a = 0; a < 3; ++a)
    periodic[std::size_t(a)] = c.domain.boundaries[std::size_t(a)] == ccdm::BoundaryKind::periodic;
  ccdm::parallel::CellHalo halo(part, 1, MPI_COMM_WORLD, periodic);
  ccdm::gas::GasSolver probe(ccdm::gas::GasParams::from_case(c), halo, MPI_COMM_WORLD);
  double u_in = 0;
  for (const auto& ph : c.phases)
    if (ph.gas && u_in == 0) u_in = ph.inlet_velocity;
  try {
    probe.step(c.dt * c.gas->coupling_interval, u_in);
  } catch (const ccdm::NumericalError&) {
    // a solver that fails on this flow fails in the run too, with the cell named there
  }
}

int cmd_run(const Options& o) {
  // Validate first: an invalid case exits 2 before anything is created.
  const ccdm::Case c = ccdm::input::load_case(o.case_path, o.sets);
  if (!o.restart.empty()) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(o.restart, ec))
      throw ccdm::InputError("--restart " + o.restart +
                             ": no such checkpoint file; expected a checkpoint_NNNNNN.h5 "
                             "written by an earlier run");
  }
  check_petsc_options(c, o.petsc_args);
  if (g_rank == 0)
    for (const auto& w : ccdm::input::inspect_case(c)) std::fprintf(stderr, "ccdm: warning: %s\n", w.c_str());
  ccdm::RunOptions ro;
  ro.out_dir = o.out_dir.empty() ? "runs/" + c.name : o.out_dir;
  ro.restart_file = o.restart;
  ro.petsc_args = o.petsc_args;
  ro.quiet = o.quiet;
  ro.command_line = o.command_line;
  // From here on, errors may be local to one rank; the driver reports and reduces them itself.
  try {
    return ccdm::run_simulation(c, ro);
  } catch (const ccdm::Error& e) {
    std::fprintf(stderr, "ccdm: error%s: %s\n", g_size > 1 ? fmt::format(" (rank {})", g_rank).c_str() : "", e.what());
    if (g_size > 1) MPI_Abort(MPI_COMM_WORLD, static_cast<int>(e.code()));
    return static_cast<int>(e.code());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ccdm: error%s: %s\n", g_size > 1 ? fmt::format(" (rank {})", g_rank).c_str() : "", e.what());
    if (g_size > 1) MPI_Abort(MPI_COMM_WORLD, 1);
    return 1;
  }
}

int dispatch(int argc, char** argv) {
  Options o;
  for (int i = 0; i < argc; ++i) o.command_line += (i ? " " : "") + quote_arg(argv[i]);
  // Everything after the first `--` goes to PETSc.
  int cli_argc = argc;
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--") {
      cli_argc = i;
      for (int j = i + 1; j < argc; ++j) o.petsc_args.emplace_back(argv[j]);
      break;
    }

  CLI::App app{"ccdm: CFD-DEM solver for gas-solid flow (soft-sphere DEM + locally averaged gas)", "ccdm"};
  app.require_subcommand(1);
  auto* run = app.add_subcommand("run", "run a case (mpirun -np N ccdm run CASE.yaml)");
  run->add_option("case", o.case_path, "the case file (YAML)")->required();
  run->add_option("--out", o.out_dir, "the run folder (default runs/<name>)");
  run->add_option("--set", o.sets, "override a case key: KEY=VALUE (dotted path, VALUE as YAML)")
      ->allow_extra_args(false);
  run->add_option("--restart", o.restart, "continue from a checkpoint file");
  run->add_flag("--quiet", o.quiet, "no progress line");
  run->footer("Everything after `--` goes to the PETSc options database (-ksp_type cg -pc_type gamg ...).");
  auto* check = app.add_subcommand("check", "validate a case and print the resolved case, modules, warnings, cost");
  check->add_option("case", o.case_path, "the case file (YAML)")->required();
  check->add_option("--set", o.sets, "override a case key: KEY=VALUE (dotted path, VALUE as YAML)")
      ->allow_extra_args(false);
  auto* version = app.add_subcommand("version", "print the versions of ccdm and of its libraries");

  try {
    app.parse(cli_argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {  // --help: CLI11 prints the help of the right subcommand
      if (g_rank == 0) app.exit(e);
      return 0;
    }
    print_error(std::string(e.what()) + " (see ccdm --help)");
    return static_cast<int>(ccdm::ExitCode::invalid_input);
  }
  if (!o.petsc_args.empty() && !run->parsed()) {
    print_error("options after `--` are PETSc options and only `ccdm run` takes them");
    return static_cast<int>(ccdm::ExitCode::invalid_input);
  }
  if (version->parsed()) {
    if (g_rank == 0) std::fputs(ccdm::app::version_report().c_str(), stdout);
    return 0;
  }
  if (check->parsed()) return cmd_check(o);
  return cmd_run(o);
}

// True when a process launcher (mpirun/mpiexec, srun, hydra) started this process.
bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE", "SLURM_PROCID", "MPI_LOCALRANKID"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  // `check`, `version` and command-line errors need no communicator when the process was not
  // started by a launcher: skip MPI_Init then (an Open MPI singleton init costs ~1 s). `run`
  // and anything under mpirun initialise MPI, and every rank then validates identically.
  const bool is_run = argc > 1 && std::string(argv[1]) == "run";
  const bool use_mpi = is_run || launched_by_mpi();
  if (use_mpi) {
    MPI_Init(&argc, &argv);
    MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
    MPI_Comm_size(MPI_COMM_WORLD, &g_size);
  }
  if (const char* lim = std::getenv("CCDM_TEST_FILE_SIZE_LIMIT")) {
    // Test-only (the disk-full tests): past this many bytes every write into a file fails with
    // EFBIG, as on a full disk. Set after MPI_Init, whose shared-memory files need more.
    std::signal(SIGXFSZ, SIG_IGN);
    const rlimit rl{rlim_t(std::atoll(lim)), rlim_t(std::atoll(lim))};
    setrlimit(RLIMIT_FSIZE, &rl);
  }
  int code = 0;
  try {
    code = dispatch(argc, argv);
  } catch (const ccdm::Error& e) {
    // Input errors arise identically on every rank (same file, same validation): collective.
    print_error(e.what());
    code = static_cast<int>(e.code());
  } catch (const std::exception& e) {
    print_error(e.what());
    code = static_cast<int>(ccdm::ExitCode::other);
  }
  if (use_mpi && ccdm::io::hdf5_failed()) {
    // A failed HDF5 file (a write to a full disk) would be closed again, and crash, in the
    // HDF5 clean-up that MPI_Finalize runs: leave without it.
    std::fflush(nullptr);
    std::_Exit(code);
  }
  ccdm::gas::petsc_finalize();  // no-op unless PETSc was started (and not yet finalized)
  if (use_mpi) MPI_Finalize();
  return code;
}
