// Shared helpers of the checkpoint tests (test_io_checkpoint.cpp, test_io_checkpoint_stage.cpp).
#pragma once
#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <set>
#include <sstream>

#include "ccdm/core/error.hpp"
#include "ccdm/io/checkpoint.hpp"
#include "test_io_common.hpp"

namespace io_test {
using namespace ccdm;

inline const std::int64_t n_global = 613;
inline const CellGrid grid{{0, 0, 0}, {1, 1, 1}, {4, 2, 3}};

inline io::SimState make_state() {
  io::SimState s;
  s.phase_index = 1;
  s.time_in_phase = 0.1 + 1e-17;
  s.total_time = 0.7000000000000001;
  s.step = 280001;
  std::mt19937_64 rng(99);
  rng.discard(12345);
  std::ostringstream os;
  os << rng;
  s.rng_state = os.str();
  s.next_timeseries_time = 0.701;
  s.next_snapshot_time = 0.75;
  s.next_checkpoint_time = 1.2;
  s.case_yaml = "name: test\nphases:\n  - {name: settle, duration: 0.6}\n";
  s.partition_owner = {0, 1, 0, 1, 2, 3};
  s.extra = {{"alpha", 1.5}, {"beta", -2e-300}};
  return s;
}

struct Gas {
  std::vector<std::int64_t> cells;
  std::vector<double> p;
  std::vector<Vec3> u;
};
inline Gas make_gas(int rank, int size) {
  Gas g;
  for (std::int64_t c = 0; c < grid.count(); ++c)
    if (cell_owner(c, size) == rank) {
      g.cells.insert(g.cells.begin(), c);  // reverse order
      g.p.insert(g.p.begin(), scalar_of(c));
      g.u.insert(g.u.begin(), vector_of(c));
    }
  return g;
}

inline void write_test_checkpoint(const std::string& path, MPI_Comm comm, std::int64_t n = n_global) {
  const int rank = rank_of(comm), size = size_of(comm);
  auto owner = [size](const Vec3& x) { return owner_x(x, size); };
  ParticleStore p = make_store(n, comm, owner, true);
  const auto hist = local_history(n, rank, owner);
  const Gas g = make_gas(rank, size);
  const std::vector<io::CellField> gas{io::CellField::scalar("pressure", g.p),
                                       io::CellField::vector("gas_velocity", g.u)};
  io::write_checkpoint(path, p, hist, grid, g.cells, gas, make_state(), comm);
}

inline void expect_state_equal(const io::SimState& a, const io::SimState& b) {
  EXPECT_EQ(a.phase_index, b.phase_index);
  EXPECT_EQ(a.time_in_phase, b.time_in_phase);
  EXPECT_EQ(a.total_time, b.total_time);
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.rng_state, b.rng_state);
  EXPECT_EQ(a.next_timeseries_time, b.next_timeseries_time);
  EXPECT_EQ(a.next_snapshot_time, b.next_snapshot_time);
  EXPECT_EQ(a.next_checkpoint_time, b.next_checkpoint_time);
  EXPECT_EQ(a.case_yaml, b.case_yaml);
  EXPECT_EQ(a.partition_owner, b.partition_owner);
  EXPECT_EQ(a.extra, b.extra);
}

// A read on any layout: this rank holds exactly the particles `owner` gives it, with the
// exact values, in file order; the history holds each entry involving them once; gas exact.
template <class Owner>
void expect_valid_read(const ParticleStore& p, const std::vector<ContactHistoryEntry>& h, int rank, Owner owner,
                       std::int64_t n, MPI_Comm comm) {
  std::set<std::int64_t> ids;
  ParticleStore ref;
  ref.has_wall_history = true;
  ref.resize(1);
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    const std::int64_t g = g_of_id(p.id[i]);
    fill_particle(ref, 0, g);
    EXPECT_EQ(owner(p.x[i]), rank);
    EXPECT_TRUE(ids.insert(p.id[i]).second);
    // every field_state field of the store (walked generically, so none is forgotten)
    std::vector<const char*> got_ptr;
    const_cast<ParticleStore&>(p).for_each_field([&](const char*, auto& v, unsigned roles) {
      if (roles & field_state) got_ptr.push_back(reinterpret_cast<const char*>(&v[i]));
    });
    std::size_t k = 0;
    ref.for_each_field([&](const char* name, auto& v, unsigned roles) {
      if (!(roles & field_state)) return;
      EXPECT_EQ(std::memcmp(got_ptr[k++], &v[0], sizeof(v[0])), 0) << name << " of particle " << g;
    });
    EXPECT_EQ(p.x[i], ref.x[0]);
  }
  EXPECT_EQ(p.size(), p.n_owned);
  std::int64_t mine = std::int64_t(p.n_owned), total = 0;
  MPI_Allreduce(&mine, &total, 1, MPI_INT64_T, MPI_SUM, comm);
  EXPECT_EQ(total, n);
  for (std::int64_t g = 0; g < n; ++g)
    if (owner(pos_of(g)) == rank) {
      EXPECT_TRUE(ids.count(id_of(g))) << g;
    }
  // history: exactly the global entries involving an owned particle, each once
  std::map<std::pair<std::int64_t, std::int64_t>, Vec3> expect;
  for (const auto& e : global_history(n))
    if (ids.count(e.id_lo) || ids.count(e.id_hi)) expect[{e.id_lo, e.id_hi}] = e.delta_t;
  std::map<std::pair<std::int64_t, std::int64_t>, Vec3> got;
  for (const auto& e : h) {
    EXPECT_TRUE(got.emplace(std::pair(e.id_lo, e.id_hi), e.delta_t).second) << "duplicate";
  }
  EXPECT_EQ(got, expect);
}
}  // namespace io_test
