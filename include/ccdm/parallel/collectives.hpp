// Collectives for the simulation driver: boolean/scalar/vector reductions and the per-step
// health record, reduced so that all ranks stop together with the message of the
// lowest-rank failure (STYLE.md, errors).
#pragma once
#include <mpi.h>

#include <cstdint>
#include <string>
#include <vector>

namespace ccdm::parallel {

bool any(bool local, MPI_Comm comm);  // logical or over ranks
bool all(bool local, MPI_Comm comm);  // logical and over ranks
double max(double local, MPI_Comm comm);
double min(double local, MPI_Comm comm);
double sum(double local, MPI_Comm comm);
std::int64_t sum(std::int64_t local, MPI_Comm comm);
std::int64_t max(std::int64_t local, MPI_Comm comm);
void sum_in_place(std::vector<double>& values, MPI_Comm comm);  // element-wise, same size on all ranks
void sum_in_place(std::vector<std::int64_t>& values, MPI_Comm comm);
void max_in_place(std::vector<double>& values, MPI_Comm comm);

// A local failure of this step (NaN, escaped particle, overlap beyond the limit, diverged solve).
struct HealthRecord {
  int bad = 0;                    // 0 = healthy
  std::int64_t particle_id = -1;  // offending particle, -1 if none
  double step_time = 0;           // simulated time of the failure, s
  std::string what;               // message for the user
  int rank = -1;                  // filled by reduce_health: rank the record comes from
};

// Collective. If any rank is bad, every rank returns the record of the lowest bad rank (with
// `rank` set) and `n_bad_ranks` (if given) receives the number of bad ranks; otherwise returns
// a healthy record.
HealthRecord reduce_health(const HealthRecord& local, MPI_Comm comm, int* n_bad_ranks = nullptr);

}  // namespace ccdm::parallel
