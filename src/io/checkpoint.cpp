// Checkpoint / restart (see checkpoint.hpp). File layout:
//   /            attrs format = "ccdm-checkpoint", version, ranks
//   /particles   one dataset per field_state field, (N, inner...); attr rank_counts
//   /history     id_lo, id_hi (M), delta_t (M x 3); attr rank_counts
//   /gas         one dataset per field, (n_cells) or (n_cells, 3) by global cell; attr cells
//   /state       attrs of the SimState scalars; datasets rng_state, case_yaml, partition_owner;
//                group extra with one attribute per entry
#include "ccdm/io/checkpoint.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <numeric>
#include <unordered_map>

#include "h5_util.hpp"

namespace ccdm::io {

namespace fs = std::filesystem;
using namespace detail;

namespace {
constexpr std::int64_t checkpoint_version = 1;

void attr1(hid_t obj, const char* name, double v) { write_attr_scalar(obj, name, v); }
void attr1(hid_t obj, const char* name, std::int64_t v) { write_attr_scalar(obj, name, v); }

std::vector<std::int64_t> allgather_counts(std::int64_t n, MPI_Comm comm) {
  std::vector<std::int64_t> c(std::size_t(comm_size(comm)));
  MPI_Allgather(&n, 1, MPI_INT64_T, c.data(), 1, MPI_INT64_T, comm);
  return c;
}

int dir_rank(std::int64_t id, int size) { return int(((id % size) + size) % size); }

struct HistMsg {
  std::int64_t gidx, id_lo, id_hi;
  Vec3 d;
  std::int32_t owner_lo, owner_hi;
};
}  // namespace

std::string checkpoint_file_name(const std::string& dir, std::int64_t step) {
  return fmt::format("{}/checkpoint_{:06d}.h5", dir, step);
}

void write_checkpoint(const std::string& path, const ParticleStore& cstore,
                      const std::vector<ContactHistoryEntry>& history, const CellGrid& grid,
                      std::span<const std::int64_t> owned_cells, std::span<const CellField> gas_fields,
                      const SimState& state, MPI_Comm comm) {
  // for_each_field is non-const only because it hands out references; nothing is modified.
  auto& store = const_cast<ParticleStore&>(cstore);
  const int rank = comm_rank(comm), size = comm_size(comm);
  const std::string tmp = path + ".tmp";
  guarded_write(tmp, comm, [&] {
    H5 file = create_file(tmp, comm);
    write_attr(file, "format", std::string("ccdm-checkpoint"));
    attr1(file, "version", checkpoint_version);
    attr1(file, "ranks", std::int64_t(size));

    // particles
    {
      H5 g = make_group(file, "particles");
      const auto n = std::int64_t(store.n_owned);
      const auto counts = allgather_counts(n, comm);
      write_attr(g, "rank_counts", std::span<const std::int64_t>(counts));
      const auto [offset, total] = offset_and_total(n, comm);
      store.for_each_field([&](const char* name, auto& vec, unsigned roles) {
        if (!(roles & field_state)) return;
        using T = typename std::remove_reference_t<decltype(vec)>::value_type;
        write_rows(g, name, H5Elem<T>::type(), vec.data(), n, offset, total, H5Elem<T>::inner());
      });
    }
    // contact history
    {
      H5 g = make_group(file, "history");
      const auto n = std::int64_t(history.size());
      const auto counts = allgather_counts(n, comm);
      write_attr(g, "rank_counts", std::span<const std::int64_t>(counts));
      const auto [offset, total] = offset_and_total(n, comm);
      std::vector<std::int64_t> lo(history.size()), hi(history.size());
      std::vector<Vec3> d(history.size());
      for (std::size_t i = 0; i < history.size(); ++i) {
        lo[i] = history[i].id_lo;
        hi[i] = history[i].id_hi;
        d[i] = history[i].delta_t;
      }
      write_rows(g, "id_lo", H5T_NATIVE_INT64, lo.data(), n, offset, total, {});
      write_rows(g, "id_hi", H5T_NATIVE_INT64, hi.data(), n, offset, total, {});
      write_rows(g, "delta_t", H5T_NATIVE_DOUBLE, d.data(), n, offset, total, {3});
    }
    // gas state
    {
      H5 g = make_group(file, "gas");
      const std::int64_t cells[3] = {grid.n[0], grid.n[1], grid.n[2]};
      write_attr(g, "cells", std::span<const std::int64_t>(cells, 3));
      const std::int64_t n_cells = grid.count();
      const std::int64_t lo = block_lo(n_cells, size, rank), hi = block_lo(n_cells, size, rank + 1);
      for (const auto& f : gas_fields) {
        CCDM_CHECK(f.components == 1 || f.components == 3, "gas field " + f.name + ": components must be 1 or 3");
        const auto block = cells_to_blocks(owned_cells, f.values, f.components, n_cells, comm);
        write_rows(g, f.name, H5T_NATIVE_DOUBLE, block.data(), hi - lo, lo, n_cells,
                   f.components == 3 ? std::vector<hsize_t>{3} : std::vector<hsize_t>{});
      }
    }
    // replicated state
    {
      H5 g = make_group(file, "state");
      attr1(g, "phase_index", std::int64_t(state.phase_index));
      attr1(g, "step", state.step);
      attr1(g, "time_in_phase", state.time_in_phase);
      attr1(g, "total_time", state.total_time);
      attr1(g, "next_timeseries_time", state.next_timeseries_time);
      attr1(g, "next_snapshot_time", state.next_snapshot_time);
      attr1(g, "next_checkpoint_time", state.next_checkpoint_time);
      write_string_dataset(g, "rng_state", state.rng_state, rank);
      write_string_dataset(g, "case_yaml", state.case_yaml, rank);
      const auto np = std::int64_t(state.partition_owner.size());
      write_rows(g, "partition_owner", H5T_NATIVE_INT, state.partition_owner.data(), rank == 0 ? np : 0, 0, np, {});
      H5 e = make_group(g, "extra");
      for (const auto& [k, v] : state.extra) attr1(e, k.c_str(), v);
    }
    h5_check_err(H5Fflush(file, H5F_SCOPE_GLOBAL), "H5Fflush");
  });  // closed here
  MPI_Barrier(comm);
  int ok = 1;
  std::string err;
  if (rank == 0) {
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) {
      ok = 0;
      err = ec.message();
    }
  }
  MPI_Bcast(&ok, 1, MPI_INT, 0, comm);
  if (!ok) throw Error(ExitCode::other, "cannot rename " + tmp + " to " + path + ": " + err);
}

namespace {
// Read rows [offset, offset + n) of every state field of `store` from group g. A missing
// wall_history is zeroed; any other missing field is an error.
void read_particle_rows(hid_t g, ParticleStore& store, std::int64_t offset, std::int64_t n) {
  store.resize(0);
  store.resize(std::size_t(n));
  store.n_owned = std::size_t(n);
  store.for_each_field([&](const char* name, auto& vec, unsigned roles) {
    if (!(roles & field_state)) return;
    using T = typename std::remove_reference_t<decltype(vec)>::value_type;
    if (!exists(g, name)) {
      CCDM_CHECK(std::string(name) == "wall_history", std::string("checkpoint has no particle field ") + name);
      return;  // zeroed by resize
    }
    read_rows(g, name, H5Elem<T>::type(), vec.data(), n, offset, H5Elem<T>::inner());
  });
}

void read_history_rows(hid_t g, std::int64_t offset, std::int64_t n, std::vector<std::int64_t>& lo,
                       std::vector<std::int64_t>& hi, std::vector<Vec3>& d) {
  lo.resize(std::size_t(n));
  hi.resize(std::size_t(n));
  d.resize(std::size_t(n));
  read_rows(g, "id_lo", H5T_NATIVE_INT64, lo.data(), n, offset, {});
  read_rows(g, "id_hi", H5T_NATIVE_INT64, hi.data(), n, offset, {});
  read_rows(g, "delta_t", H5T_NATIVE_DOUBLE, d.data(), n, offset, {3});
}

std::vector<std::string> child_names(hid_t g) {
  std::vector<std::string> names;
  auto cb = [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
    static_cast<std::vector<std::string>*>(data)->emplace_back(name);
    return 0;
  };
  h5_check_err(H5Literate(g, H5_INDEX_NAME, H5_ITER_INC, nullptr, cb, &names), "H5Literate");
  return names;
}
}  // namespace

namespace {
void read_state(hid_t file, SimState& state) {
  H5 g = open_group(file, "state");
  state.phase_index = int(read_attr_ints(g, "phase_index").at(0));
  state.step = read_attr_ints(g, "step").at(0);
  state.time_in_phase = read_attr_doubles(g, "time_in_phase").at(0);
  state.total_time = read_attr_doubles(g, "total_time").at(0);
  state.next_timeseries_time = read_attr_doubles(g, "next_timeseries_time").at(0);
  state.next_snapshot_time = read_attr_doubles(g, "next_snapshot_time").at(0);
  state.next_checkpoint_time = read_attr_doubles(g, "next_checkpoint_time").at(0);
  state.rng_state = read_string_dataset(g, "rng_state");
  state.case_yaml = read_string_dataset(g, "case_yaml");
  const auto shape = shape_of(g, "partition_owner");
  state.partition_owner.assign(std::size_t(shape.at(0)), 0);
  read_rows(g, "partition_owner", H5T_NATIVE_INT, state.partition_owner.data(), std::int64_t(shape[0]), 0, {});
  state.extra.clear();
  H5 e = open_group(g, "extra");
  H5O_info_t oinfo;
  h5_check_err(H5Oget_info2(e, &oinfo, H5O_INFO_NUM_ATTRS), "H5Oget_info");
  for (hsize_t k = 0; k < oinfo.num_attrs; ++k) {
    H5 a(H5Aopen_by_idx(e, ".", H5_INDEX_NAME, H5_ITER_INC, k, H5P_DEFAULT, H5P_DEFAULT), H5Aclose, "H5Aopen_by_idx");
    const ssize_t len = H5Aget_name(a, 0, nullptr);
    std::string name(std::size_t(len), '\0');
    H5Aget_name(a, std::size_t(len) + 1, name.data());
    state.extra[name] = read_attr_doubles(e, name).at(0);
  }
}

CheckpointReadInfo read_header(hid_t file, const std::string& path) {
  CCDM_CHECK(read_attr_string(file, "format") == "ccdm-checkpoint", path + " is not a ccdm checkpoint");
  CCDM_CHECK(read_attr_ints(file, "version").at(0) == checkpoint_version, path + ": unsupported checkpoint version");
  CheckpointReadInfo info;
  info.ranks_written = int(read_attr_ints(file, "ranks").at(0));
  H5 gp = open_group(file, "particles");
  H5 gh = open_group(file, "history");
  const auto pcounts = read_attr_ints(gp, "rank_counts");
  const auto hcounts = read_attr_ints(gh, "rank_counts");
  info.n_particles = std::accumulate(pcounts.begin(), pcounts.end(), std::int64_t(0));
  info.n_history = std::accumulate(hcounts.begin(), hcounts.end(), std::int64_t(0));
  return info;
}
}  // namespace

CheckpointReadInfo read_checkpoint_header(const std::string& path, MPI_Comm comm, SimState& state) {
  CCDM_CHECK(fs::exists(path), "checkpoint " + path + " does not exist");
  H5 file = open_file(path, comm);
  CheckpointReadInfo info = read_header(file, path);
  read_state(file, state);
  return info;
}

CheckpointReadInfo read_checkpoint(const std::string& path, MPI_Comm comm, const OwnerFn& owner_of,
                                   ParticleStore& store, std::vector<ContactHistoryEntry>& history,
                                   std::span<const std::int64_t> owned_cells, std::vector<GasFieldValues>& gas_fields,
                                   SimState& state) {
  const int rank = comm_rank(comm), size = comm_size(comm);
  CCDM_CHECK(fs::exists(path), "checkpoint " + path + " does not exist");
  H5 file = open_file(path, comm);
  CheckpointReadInfo info = read_header(file, path);
  H5 gp = open_group(file, "particles");
  H5 gh = open_group(file, "history");
  const auto pcounts = read_attr_ints(gp, "rank_counts");
  const auto hcounts = read_attr_ints(gh, "rank_counts");
  const std::int64_t n_total = info.n_particles, m_total = info.n_history;
  history.clear();

  // 1. Same rank count: try reading back my own block, in order.
  bool same = false;
  if (info.ranks_written == size) {
    const std::int64_t off = std::accumulate(pcounts.begin(), pcounts.begin() + rank, std::int64_t(0));
    read_particle_rows(gp, store, off, pcounts[std::size_t(rank)]);
    int mine = 1;
    for (std::size_t i = 0; i < store.n_owned; ++i)
      if (owner_of(store.x[i]) != rank) {
        mine = 0;
        break;
      }
    int all = 0;
    MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_MIN, comm);
    same = all == 1;
    if (same) {
      const std::int64_t hoff = std::accumulate(hcounts.begin(), hcounts.begin() + rank, std::int64_t(0));
      std::vector<std::int64_t> lo, hi;
      std::vector<Vec3> d;
      read_history_rows(gh, hoff, hcounts[std::size_t(rank)], lo, hi, d);
      history.resize(lo.size());
      for (std::size_t i = 0; i < lo.size(); ++i) history[i] = {lo[i], hi[i], d[i]};
    }
  }
  info.same_layout = same;

  // 2. General case: balanced blocks, redistributed to the owners (file order kept).
  if (!same) {
    const std::int64_t a = block_lo(n_total, size, rank), b = block_lo(n_total, size, rank + 1);
    ParticleStore chunk;
    chunk.has_wall_history = store.has_wall_history;
    read_particle_rows(gp, chunk, a, b - a);
    std::vector<std::vector<char>> send(static_cast<std::size_t>(size)), dir(static_cast<std::size_t>(size));
    for (std::size_t i = 0; i < chunk.n_owned; ++i) {
      const int o = owner_of(chunk.x[i]);
      CCDM_CHECK(o >= 0 && o < size, "owner_of returned an invalid rank");
      chunk.pack(i, field_state, send[std::size_t(o)]);
      auto& m = dir[std::size_t(dir_rank(chunk.id[i], size))];
      append_bytes(m, chunk.id[i]);
      append_bytes(m, std::int32_t(o));
    }
    const std::vector<char> got = alltoallv(send, comm);
    const std::size_t bpp = store.bytes_per_particle(field_state);
    const std::size_t n = bpp ? got.size() / bpp : 0;
    store.resize(0);
    store.resize(n);
    store.n_owned = n;
    std::size_t pos = 0;
    for (std::size_t i = 0; i < n; ++i) store.unpack(i, field_state, got.data(), pos);
    // id -> owner directory, distributed by id mod size
    const std::vector<char> dgot = alltoallv(dir, comm);
    std::unordered_map<std::int64_t, std::int32_t> owner_by_id;
    owner_by_id.reserve(dgot.size() / 12 + 1);
    for (pos = 0; pos < dgot.size();) {
      const auto id = take_bytes<std::int64_t>(dgot.data(), pos);
      owner_by_id[id] = take_bytes<std::int32_t>(dgot.data(), pos);
    }
    auto lookup = [&](std::int64_t id) {
      const auto it = owner_by_id.find(id);
      return it == owner_by_id.end() ? std::int32_t(-1) : it->second;
    };
    // history: reader -> dir(id_lo) -> dir(id_hi) -> owners of lo and hi
    const std::int64_t ha = block_lo(m_total, size, rank), hb = block_lo(m_total, size, rank + 1);
    std::vector<std::int64_t> lo, hi;
    std::vector<Vec3> d;
    read_history_rows(gh, ha, hb - ha, lo, hi, d);
    std::vector<std::vector<char>> s1(static_cast<std::size_t>(size));
    for (std::size_t i = 0; i < lo.size(); ++i)
      append_bytes(s1[std::size_t(dir_rank(lo[i], size))], HistMsg{ha + std::int64_t(i), lo[i], hi[i], d[i], -1, -1});
    std::vector<char> r1 = alltoallv(s1, comm);
    std::vector<std::vector<char>> s2(static_cast<std::size_t>(size));
    for (pos = 0; pos < r1.size();) {
      auto m = take_bytes<HistMsg>(r1.data(), pos);
      m.owner_lo = lookup(m.id_lo);
      append_bytes(s2[std::size_t(dir_rank(m.id_hi, size))], m);
    }
    std::vector<char> r2 = alltoallv(s2, comm);
    std::vector<std::vector<char>> s3(static_cast<std::size_t>(size));
    for (pos = 0; pos < r2.size();) {
      auto m = take_bytes<HistMsg>(r2.data(), pos);
      m.owner_hi = lookup(m.id_hi);
      if (m.owner_lo >= 0) append_bytes(s3[std::size_t(m.owner_lo)], m);
      if (m.owner_hi >= 0 && m.owner_hi != m.owner_lo) append_bytes(s3[std::size_t(m.owner_hi)], m);
    }
    std::vector<char> r3 = alltoallv(s3, comm);
    std::vector<HistMsg> mine;
    for (pos = 0; pos < r3.size();) mine.push_back(take_bytes<HistMsg>(r3.data(), pos));
    std::sort(mine.begin(), mine.end(), [](const HistMsg& x, const HistMsg& y) { return x.gidx < y.gidx; });
    // dedupe by key, keeping the first in file order
    std::vector<std::size_t> idx(mine.size());
    std::iota(idx.begin(), idx.end(), std::size_t(0));
    std::stable_sort(idx.begin(), idx.end(), [&](std::size_t x, std::size_t y) {
      return std::pair(mine[x].id_lo, mine[x].id_hi) < std::pair(mine[y].id_lo, mine[y].id_hi);
    });
    std::vector<char> keep(mine.size(), 0);
    for (std::size_t k = 0; k < idx.size(); ++k)
      keep[idx[k]] =
          k == 0 || mine[idx[k]].id_lo != mine[idx[k - 1]].id_lo || mine[idx[k]].id_hi != mine[idx[k - 1]].id_hi;
    for (std::size_t k = 0; k < mine.size(); ++k)
      if (keep[k]) history.push_back({mine[k].id_lo, mine[k].id_hi, mine[k].d});
  }

  // 3. Gas fields by global cell index.
  gas_fields.clear();
  {
    H5 gg = open_group(file, "gas");
    const auto cells = read_attr_ints(gg, "cells");
    const std::int64_t n_cells = cells.at(0) * cells.at(1) * cells.at(2);
    info.gas_cells = {int(cells[0]), int(cells[1]), int(cells[2])};
    const std::int64_t lo = block_lo(n_cells, size, rank), hi = block_lo(n_cells, size, rank + 1);
    const std::vector<std::string> names = child_names(gg);
    int bad = 0, any_bad = 0;
    for (const std::int64_t c : owned_cells) bad |= c < 0 || c >= n_cells;
    MPI_Allreduce(&bad, &any_bad, 1, MPI_INT, MPI_MAX, comm);
    if (any_bad && !names.empty())
      throw Error(ExitCode::other, fmt::format("{}: its gas grid has {} x {} x {} cells, fewer than this run's; a "
                                               "restart needs the same gas.cells",
                                               path, cells[0], cells[1], cells[2]));
    for (const auto& name : names) {
      const auto shape = shape_of(gg, name);
      CCDM_CHECK(!shape.empty() && std::int64_t(shape[0]) == n_cells, "checkpoint gas field " + name + ": bad shape");
      const int comps = shape.size() == 2 ? int(shape[1]) : 1;
      std::vector<double> block(std::size_t(hi - lo) * std::size_t(comps));
      read_rows(gg, name, H5T_NATIVE_DOUBLE, block.data(), hi - lo, lo,
                comps == 3 ? std::vector<hsize_t>{3} : std::vector<hsize_t>{});
      gas_fields.push_back({name, comps, cells_from_blocks(owned_cells, block, comps, n_cells, comm)});
    }
  }

  read_state(file, state);
  return info;
}

std::vector<std::string> list_checkpoints(const std::string& dir) {
  std::vector<std::string> r;
  if (!fs::is_directory(dir)) return r;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (!n.starts_with("checkpoint_") || !n.ends_with(".h5") || !e.is_regular_file()) continue;
    const std::string digits = n.substr(11, n.size() - 11 - 3);
    if (digits.empty() || !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
      continue;
    r.push_back(e.path().string());
  }
  // by step number (the zero padding stops sorting by name above step 999999)
  auto step_of = [](const std::string& p) {
    const std::string n = fs::path(p).filename().string();
    return std::stoll(n.substr(11, n.size() - 11 - 3));
  };
  std::sort(r.begin(), r.end(), [&](const std::string& a, const std::string& b) { return step_of(a) < step_of(b); });
  return r;
}

std::string latest_checkpoint(const std::string& dir) {
  const auto l = list_checkpoints(dir);
  return l.empty() ? std::string() : l.back();
}

void keep_last_checkpoints(const std::string& dir, int keep) {
  const auto l = list_checkpoints(dir);
  for (std::size_t i = 0; i + std::size_t(std::max(keep, 0)) < l.size(); ++i) fs::remove(l[i]);
  if (!fs::is_directory(dir)) return;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.starts_with("checkpoint_") && n.ends_with(".h5.tmp")) fs::remove(e.path());
  }
}

}  // namespace ccdm::io
