// bench_gas: cost per gas step and KSP iterations of ccdm::gas::GasSolver.
//   bench_gas [--out FILE] [--max-cells N] [--steps S] [--dt DT] [--evict MB] [PETSc options...]
// (--dt: only the paper's grid at that gas step, no 3D boxes; for profiling one case.
//  --evict: before every step write one byte per cache line of an MB-megabyte buffer, as a
//  DEM step between two gas steps does, so the step runs from a cold cache as in the bed.)
// 1. The paper's 20 x 1 x 80 bed (0.065 x 0.0081 x 0.26 m): lower 0.08 m packed at eps ~ 0.4
//    with the Ergun beta of 2 mm particles (model B), voidage perturbed every step so the
//    pressure matrix changes every step as in a fluidized bed; U = 1.3 m/s; gas steps 2.5e-6,
//    1e-4 and 1e-3 s. Reports the mean wall time per step and KSP iterations.
// 2. 3D boxes of n^3 cells (n = 20, 50, 100 -> 8 k, 125 k, 1 M cells) with the same bed in the
//    lower third: KSP iterations per step (bounded iterations = scalable preconditioner).
// Numbers go to stdout and to FILE (default bench_gas.txt).
#include <mpi.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#ifdef CCDM_GAS_PHASE_TIMERS
#include <x86intrin.h>
#endif

#include "ccdm/gas/gas_solver.hpp"
#include "ccdm/parallel/cell_halo.hpp"

using namespace ccdm;

namespace {

struct Result {
  double ms_per_step = 0;
  double cpu_ms_per_step = 0;  // process CPU time (less sensitive to a shared machine)
  double mean_its = 0;
  int max_its = 0;
  double max_rel_mass = 0;
  double dp = 0;
  // profiling builds (CCDM_GAS_PHASE_TIMERS): us per step of each phase of the gas step
  std::vector<std::pair<const char*, double>> phases_us;
};

double ergun_beta_b(double eps, double d, double mu, double rho, double w) {
  const double es = 1 - eps;
  const double beta_a = 150 * es * es * mu / (eps * d * d) + 1.75 * es * rho * w / d;
  return beta_a / eps;
}

Result run(std::array<int, 3> n, Vec3 hi, double bed_height, double dt, int steps, std::vector<char>& evict,
           MPI_Comm comm) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  Partition part;
  part.grid.lo = {0, 0, 0};
  part.grid.hi = hi;
  part.grid.n = n;
  part.rank = rank;
  part.size = size;
  part.owner.resize(std::size_t(part.grid.count()));
  for (std::int64_t c = 0; c < part.grid.count(); ++c)
    part.owner[std::size_t(c)] = int(std::int64_t(part.grid.ijk(c)[2]) * size / n[2]);
  parallel::CellHalo halo(part, 1, comm);
  gas::GasParams prm;
  prm.grid = part.grid;
  prm.formulation = Formulation::B;
  gas::GasSolver g(prm, halo, comm);
  const double U = 1.3, d = 0.002;
  Result r;
  double t_total = 0;
  int timed = 0;
  const int warm = std::min(5, steps / 5);
#ifdef CCDM_GAS_PHASE_TIMERS
  const auto w0 = std::chrono::steady_clock::now();
  const unsigned long long k0 = __rdtsc();
#endif
  for (int s = 0; s < steps; ++s) {
    for (int c = 0; c < halo.n_owned(); ++c) {
      const auto ijk = part.grid.ijk(halo.global_of_local(c));
      const double z = (ijk[2] + 0.5) * hi.z / n[2];
      double eps = 1.0;
      if (z < bed_height) eps = 0.4 + 0.05 * (0.5 + 0.5 * std::sin(0.7 * ijk[0] + 1.3 * ijk[2] + 1e-3 * s));
      g.voidage()[std::size_t(c)] = eps;
      g.beta()[std::size_t(c)] = eps < 1 ? ergun_beta_b(eps, d, prm.viscosity, prm.density, U / eps) : 0.0;
    }
    for (std::size_t i = 0; i < evict.size(); i += 64) evict[i] = char(evict[i] + 1);
    MPI_Barrier(comm);
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    const auto st = g.step(dt, U);
    const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
    MPI_Barrier(comm);
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (s >= warm) {
      t_total += el;
      r.cpu_ms_per_step += 1e3 * cpu;
      ++timed;
      r.mean_its += st.ksp_iterations;
      r.max_its = std::max(r.max_its, st.ksp_iterations);
      r.max_rel_mass = std::max(r.max_rel_mass, st.relative_mass_residual);
    }
  }
#ifdef CCDM_GAS_PHASE_TIMERS
  // the TSC's rate from the whole loop's wall time
  const double tsc_per_us =
      double(__rdtsc() - k0) / (1e6 * std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count());
  for (const auto& [name, ticks] : gas::detail::phase_ticks(g))
    r.phases_us.emplace_back(name, ticks / tsc_per_us / std::max(steps, 1));
#endif
  r.ms_per_step = 1e3 * t_total / std::max(timed, 1);
  r.mean_its /= std::max(timed, 1);
  r.cpu_ms_per_step /= std::max(timed, 1);
  r.dp = g.pressure_drop();
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  std::string out = "bench_gas.txt";
  long max_cells = 1000000;
  int steps = 400;
  double only_dt = 0;
  std::vector<char> evict;
  std::vector<std::string> petsc_args;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--out") && i + 1 < argc)
      out = argv[++i];
    else if (!std::strcmp(argv[i], "--max-cells") && i + 1 < argc)
      max_cells = std::atol(argv[++i]);
    else if (!std::strcmp(argv[i], "--steps") && i + 1 < argc)
      steps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--dt") && i + 1 < argc)
      only_dt = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--evict") && i + 1 < argc)
      evict.assign(std::size_t(std::atof(argv[++i]) * (1 << 20)), 0);
    else
      petsc_args.push_back(argv[i]);
  }
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  std::string report;
  char line[512];
  try {
    gas::petsc_initialize(petsc_args);
    std::snprintf(line, sizeof line, "# bench_gas: ranks %d; evict %.1f MB per step; PETSc options:", size,
                  double(evict.size()) / (1 << 20));
    report += line;
    for (auto& a : petsc_args) report += " " + a;
    report +=
        "\n# grid            cells     dt[s]   steps  wall-ms/step  cpu-ms/step  KSP-its(mean)  KSP-its(max)  "
        "max-rel-mass-res  dp[Pa]\n";
    auto emit = [&](const char* name, long cells, double dt, int nsteps, const Result& r) {
      std::snprintf(line, sizeof line, "%-14s %9ld  %8.1e  %5d  %12.3f  %11.3f  %13.2f  %12d  %16.2e  %8.2f\n", name,
                    cells, dt, nsteps, r.ms_per_step, r.cpu_ms_per_step, r.mean_its, r.max_its, r.max_rel_mass, r.dp);
      report += line;
      if (rank == 0) std::fputs(line, stdout), std::fflush(stdout);
      if (!r.phases_us.empty()) {  // profiling build: the phases (all steps, warm-up included)
        double sum = 0;
        for (const auto& ph : r.phases_us) sum += ph.second;
        std::string t = "#   phases, us per step (TSC):";
        for (const auto& [nm, us] : r.phases_us) {
          std::snprintf(line, sizeof line, " %s %.2f;", nm, us);
          t += line;
        }
        std::snprintf(line, sizeof line, " sum %.2f\n", sum);
        t += line;
        report += t;
        if (rank == 0) std::fputs(t.c_str(), stdout), std::fflush(stdout);
      }
    };
    for (double dt : {2.5e-6, 1e-4, 1e-3}) {
      if (only_dt > 0) dt = only_dt;
      const auto r = run({20, 1, 80}, {0.065, 0.0081, 0.26}, 0.08, dt, steps, evict, MPI_COMM_WORLD);
      emit("20x1x80", 1600, dt, steps, r);
      if (only_dt > 0) break;
    }
    for (int nn : {20, 50, 100}) {
      if (only_dt > 0) break;
      const long cells = long(nn) * nn * nn;
      if (cells > max_cells) break;
      const int s3 = nn <= 20 ? 50 : (nn <= 50 ? 12 : 6);
      const auto r = run({nn, nn, nn}, {0.2, 0.2, 0.2}, 0.2 / 3, 1e-4, s3, evict, MPI_COMM_WORLD);
      char name[32];
      std::snprintf(name, sizeof name, "%dx%dx%d", nn, nn, nn);
      emit(name, cells, 1e-4, s3, r);
    }
    gas::petsc_finalize();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_gas: %s\n", e.what());
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  if (rank == 0) {
    if (FILE* f = std::fopen(out.c_str(), "w")) {
      std::fputs(report.c_str(), f);
      std::fclose(f);
    }
  }
  MPI_Finalize();
  return 0;
}
