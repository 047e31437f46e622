// Driver collectives: reductions and the health record (see collectives.hpp).
#include "ccdm/parallel/collectives.hpp"

#include <climits>

namespace ccdm::parallel {

bool any(bool local, MPI_Comm comm) {
  int in = local ? 1 : 0, out = 0;
  MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_MAX, comm);
  return out != 0;
}
bool all(bool local, MPI_Comm comm) {
  int in = local ? 1 : 0, out = 0;
  MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_MIN, comm);
  return out != 0;
}
double max(double local, MPI_Comm comm) {
  double out = 0;
  MPI_Allreduce(&local, &out, 1, MPI_DOUBLE, MPI_MAX, comm);
  return out;
}
double min(double local, MPI_Comm comm) {
  double out = 0;
  MPI_Allreduce(&local, &out, 1, MPI_DOUBLE, MPI_MIN, comm);
  return out;
}
double sum(double local, MPI_Comm comm) {
  double out = 0;
  MPI_Allreduce(&local, &out, 1, MPI_DOUBLE, MPI_SUM, comm);
  return out;
}
std::int64_t sum(std::int64_t local, MPI_Comm comm) {
  std::int64_t out = 0;
  MPI_Allreduce(&local, &out, 1, MPI_INT64_T, MPI_SUM, comm);
  return out;
}
std::int64_t max(std::int64_t local, MPI_Comm comm) {
  std::int64_t out = 0;
  MPI_Allreduce(&local, &out, 1, MPI_INT64_T, MPI_MAX, comm);
  return out;
}
void sum_in_place(std::vector<double>& values, MPI_Comm comm) {
  if (!values.empty()) MPI_Allreduce(MPI_IN_PLACE, values.data(), int(values.size()), MPI_DOUBLE, MPI_SUM, comm);
}
void sum_in_place(std::vector<std::int64_t>& values, MPI_Comm comm) {
  if (!values.empty()) MPI_Allreduce(MPI_IN_PLACE, values.data(), int(values.size()), MPI_INT64_T, MPI_SUM, comm);
}
void max_in_place(std::vector<double>& values, MPI_Comm comm) {
  if (!values.empty()) MPI_Allreduce(MPI_IN_PLACE, values.data(), int(values.size()), MPI_DOUBLE, MPI_MAX, comm);
}

HealthRecord reduce_health(const HealthRecord& local, MPI_Comm comm, int* n_bad_ranks) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  // The healthy path is one reduction (lowest bad rank); the rest only runs on failure.
  int in = local.bad ? rank : INT_MAX, root = INT_MAX;
  MPI_Allreduce(&in, &root, 1, MPI_INT, MPI_MIN, comm);
  if (root == INT_MAX) {
    if (n_bad_ranks) *n_bad_ranks = 0;
    return HealthRecord{};
  }
  int bad = local.bad ? 1 : 0, n_bad = 0;
  MPI_Allreduce(&bad, &n_bad, 1, MPI_INT, MPI_SUM, comm);
  if (n_bad_ranks) *n_bad_ranks = n_bad;
  HealthRecord r = local;
  std::int64_t head[2] = {r.bad, r.particle_id};
  double t = r.step_time;
  int len = int(r.what.size());
  MPI_Bcast(head, 2, MPI_INT64_T, root, comm);
  MPI_Bcast(&t, 1, MPI_DOUBLE, root, comm);
  MPI_Bcast(&len, 1, MPI_INT, root, comm);
  r.what.resize(std::size_t(len));
  if (len > 0) MPI_Bcast(r.what.data(), len, MPI_CHAR, root, comm);
  r.bad = int(head[0]);
  r.particle_id = head[1];
  r.step_time = t;
  r.rank = root;
  return r;
}

}  // namespace ccdm::parallel
