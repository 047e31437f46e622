// Benchmark of the I/O layer: wall time of one particles snapshot, one fields snapshot and one
// checkpoint (write + read back) of N particles (default 25 000, the paper's bed) on the ranks
// of MPI_COMM_WORLD. Target (brief): a 25 000-particle snapshot on 2 ranks costs less than
// ~20 DEM steps, i.e. tens of ms.
//   mpirun -np 2 build/src/io/bench_io [N] [repeats] [dir]
#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "ccdm/io/checkpoint.hpp"
#include "ccdm/io/snapshot.hpp"

using namespace ccdm;

namespace {
double max_time(double t, MPI_Comm c) {
  double m = 0;
  MPI_Allreduce(&t, &m, 1, MPI_DOUBLE, MPI_MAX, c);
  return m;
}
}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const std::int64_t n = argc > 1 ? std::atoll(argv[1]) : 25000;
  const int reps = argc > 2 ? std::atoi(argv[2]) : 10;
  const std::string dir = argc > 3 ? argv[3] : "bench_io_out";
  if (rank == 0) std::filesystem::create_directories(dir);
  MPI_Barrier(MPI_COMM_WORLD);

  // particles in the paper's bed, owned by x slabs
  const Vec3 lo{0, 0, 0}, hi{0.065, 0.0081, 0.26};
  ParticleStore p;
  p.has_wall_history = true;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  for (std::int64_t g = 0; g < n; ++g) {
    const Vec3 x{u(rng) * hi.x, u(rng) * hi.y, u(rng) * hi.z * 0.3};
    if (std::min(int(x.x / hi.x * size), size - 1) != rank) continue;
    const std::size_t i = p.size();
    p.resize(i + 1);
    p.n_owned = i + 1;
    p.id[i] = g;
    p.species[i] = g % 9 == 0;
    p.radius[i] = p.species[i] ? 1e-3 : 5e-4;
    p.inv_mass[i] = 1e5;
    p.inv_inertia[i] = 1e12;
    p.x[i] = x;
    p.v[i] = {u(rng), u(rng), u(rng)};
  }
  std::vector<ContactHistoryEntry> hist;
  for (std::size_t i = 0; i + 1 < p.n_owned; ++i) hist.push_back({p.id[i], p.id[i] + 1, {1e-7, 0, 0}});
  hist.resize(hist.size() * 3, hist.empty() ? ContactHistoryEntry{} : hist[0]);  // ~3 contacts per particle
  const CellGrid grid{lo, hi, {20, 1, 80}};
  std::vector<std::int64_t> cells;
  std::vector<double> s;
  std::vector<Vec3> v;
  for (std::int64_t c = 0; c < grid.count(); ++c)
    if (int((c * 31 + 7) % 97) % size == rank) {
      cells.push_back(c);
      s.push_back(0.4);
      v.push_back({0, 0, 1});
    }
  const std::vector<io::CellField> fields{io::CellField::scalar("voidage", s), io::CellField::vector("gas_velocity", v),
                                          io::CellField::scalar("pressure", s), io::CellField::vector("fluid_force", v),
                                          io::CellField::scalar("particle_count", s)};
  double tp = 1e30, tf = 1e30, tcw = 1e30, tcr = 1e30, sum_p = 0;
  for (int r = 0; r < reps; ++r) {
    MPI_Barrier(MPI_COMM_WORLD);
    double t0 = MPI_Wtime();
    io::write_particles(io::particles_file_name(dir, r), p, 0.0, r, MPI_COMM_WORLD);
    const double dp = max_time(MPI_Wtime() - t0, MPI_COMM_WORLD);
    tp = std::min(tp, dp);
    sum_p += dp;
    MPI_Barrier(MPI_COMM_WORLD);
    t0 = MPI_Wtime();
    io::write_fields(io::fields_file_name(dir, r), grid, cells, fields, 0.0, r, MPI_COMM_WORLD);
    tf = std::min(tf, max_time(MPI_Wtime() - t0, MPI_COMM_WORLD));
    MPI_Barrier(MPI_COMM_WORLD);
    t0 = MPI_Wtime();
    io::write_checkpoint(io::checkpoint_file_name(dir, r), p, hist, grid, cells, fields, io::SimState{},
                         MPI_COMM_WORLD);
    tcw = std::min(tcw, max_time(MPI_Wtime() - t0, MPI_COMM_WORLD));
    ParticleStore q;
    q.has_wall_history = true;
    std::vector<ContactHistoryEntry> h;
    std::vector<io::GasFieldValues> gas;
    io::SimState st;
    MPI_Barrier(MPI_COMM_WORLD);
    t0 = MPI_Wtime();
    io::read_checkpoint(
        io::checkpoint_file_name(dir, r), MPI_COMM_WORLD,
        [&](const Vec3& x) { return std::min(int(x.x / hi.x * size), size - 1); }, q, h, cells, gas, st);
    tcr = std::min(tcr, max_time(MPI_Wtime() - t0, MPI_COMM_WORLD));
  }
  if (rank == 0)
    std::printf(
        "bench_io: %lld particles, %d ranks, best of %d: particles snapshot %.2f ms (mean %.2f ms), "
        "fields (20x1x80, 5 fields) %.2f ms, checkpoint write %.2f ms, read %.2f ms\n",
        static_cast<long long>(n), size, reps, 1e3 * tp, 1e3 * sum_p / reps, 1e3 * tf, 1e3 * tcw, 1e3 * tcr);
  if (rank == 0) std::filesystem::remove_all(dir);
  MPI_Finalize();
  return 0;
}
