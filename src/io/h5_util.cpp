// HDF5 and MPI helpers of the I/O layer (see h5_util.hpp).
#include "h5_util.hpp"

#include "ccdm/io/run_files.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>

namespace ccdm::io {
namespace {
bool g_hdf5_failed = false;
}
bool hdf5_failed() { return g_hdf5_failed; }
}  // namespace ccdm::io

namespace ccdm::io::detail {

namespace {
// Collect the HDF5 error stack (innermost last) into one line, then clear it.
herr_t walk_error(unsigned n, const H5E_error2_t* e, void* data) {
  auto& s = *static_cast<std::string*>(data);
  if (n < 3 && e->desc && *e->desc) {  // the few innermost entries carry the cause
    if (!s.empty()) s += "; ";
    s += e->desc;
  }
  return 0;
}
}  // namespace

void h5_fail(const std::string& what) {
  std::string detail;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, walk_error, &detail);
  H5Eclear2(H5E_DEFAULT);
  throw Error(ExitCode::other, "HDF5 error: " + what + (detail.empty() ? "" : " (" + detail + ")"));
}

void rethrow_write_error(const std::string& path, MPI_Comm comm, const std::string& what) {
  // Only a failed WRITE leaves an HDF5 file that MPI_Finalize's clean-up would close again
  // (a failed read closes what it opened through the RAII handles).
  g_hdf5_failed = true;
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  std::error_code ec;
  if (rank == 0) std::filesystem::remove(path, ec);
  throw Error(ExitCode::other, "cannot write " + path + ": " + what +
                                   "; the partial file is removed, the outputs written before are untouched (a full "
                                   "disk or a quota? free space, then continue with --restart from the last "
                                   "checkpoint)");
}

void quiet_hdf5_errors() {
  // The library reports every failure as a ccdm::Error carrying the HDF5 error stack, so the
  // automatic stack dump to stderr is switched off (once).
  static const bool done = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

namespace {
H5 fapl_mpio(MPI_Comm comm) {
  quiet_hdf5_errors();
  H5 fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "H5Pcreate(file access)");
  h5_check_err(H5Pset_fapl_mpio(fapl, comm, MPI_INFO_NULL), "H5Pset_fapl_mpio");
  h5_check_err(H5Pset_all_coll_metadata_ops(fapl, true), "H5Pset_all_coll_metadata_ops");
  h5_check_err(H5Pset_coll_metadata_write(fapl, true), "H5Pset_coll_metadata_write");
  return fapl;
}
}  // namespace

H5 create_file(const std::string& path, MPI_Comm comm) {
  H5 fapl = fapl_mpio(comm);
  return H5(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl), H5Fclose, ("cannot create " + path).c_str());
}
H5 open_file(const std::string& path, MPI_Comm comm) {
  H5 fapl = fapl_mpio(comm);
  return H5(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl), H5Fclose, ("cannot open " + path).c_str());
}
H5 open_file_serial(const std::string& path) {
  quiet_hdf5_errors();
  return H5(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, ("cannot open " + path).c_str());
}
H5 collective_dxpl() {
  H5 dxpl(H5Pcreate(H5P_DATASET_XFER), H5Pclose, "H5Pcreate(xfer)");
  static const bool indep = std::getenv("CCDM_IO_INDEPENDENT") != nullptr;
  h5_check_err(H5Pset_dxpl_mpio(dxpl, indep ? H5FD_MPIO_INDEPENDENT : H5FD_MPIO_COLLECTIVE), "H5Pset_dxpl_mpio");
  return dxpl;
}
H5 make_group(hid_t loc, const std::string& name) {
  return H5(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
            ("cannot create group " + name).c_str());
}
H5 open_group(hid_t loc, const std::string& name) {
  return H5(H5Gopen2(loc, name.c_str(), H5P_DEFAULT), H5Gclose, ("no group " + name).c_str());
}
bool exists(hid_t loc, const std::string& name) { return H5Lexists(loc, name.c_str(), H5P_DEFAULT) > 0; }

namespace {
// File and memory dataspaces selecting rows [offset, offset + n) of a (total, inner...) set.
void select_rows(hid_t fspace, std::int64_t n, std::int64_t offset, const std::vector<hsize_t>& inner) {
  if (n == 0) {
    h5_check_err(H5Sselect_none(fspace), "H5Sselect_none");
    return;
  }
  std::vector<hsize_t> start(inner.size() + 1, 0), count(inner.size() + 1);
  start[0] = hsize_t(offset);
  count[0] = hsize_t(n);
  for (std::size_t i = 0; i < inner.size(); ++i) count[i + 1] = inner[i];
  h5_check_err(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr),
               "H5Sselect_hyperslab");
}
H5 mem_space(std::int64_t n, const std::vector<hsize_t>& inner) {
  hsize_t w = 1;
  for (auto d : inner) w *= d;
  hsize_t m = hsize_t(std::max<std::int64_t>(n, 1)) * w;
  H5 s(H5Screate_simple(1, &m, nullptr), H5Sclose, "H5Screate_simple(mem)");
  if (n == 0) h5_check_err(H5Sselect_none(s), "H5Sselect_none");
  return s;
}
}  // namespace

void write_rows(hid_t loc, const std::string& name, hid_t type, const void* data, std::int64_t n_local,
                std::int64_t offset, std::int64_t n_total, const std::vector<hsize_t>& inner) {
  std::vector<hsize_t> dims(inner.size() + 1);
  dims[0] = hsize_t(n_total);
  std::copy(inner.begin(), inner.end(), dims.begin() + 1);
  H5 fspace(H5Screate_simple(int(dims.size()), dims.data(), nullptr), H5Sclose, "H5Screate_simple");
  H5 dset(H5Dcreate2(loc, name.c_str(), type, fspace, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
          ("cannot create dataset " + name).c_str());
  hsize_t elems = 1;
  for (auto d : dims) elems *= d;
  if (elems == 0) return;  // empty dataset: nothing to write (the same on every rank)
  select_rows(fspace, n_local, offset, inner);
  H5 mspace = mem_space(n_local, inner);
  H5 dxpl = collective_dxpl();
  static const char dummy[256] = {};
  h5_check_err(H5Dwrite(dset, type, mspace, fspace, dxpl, n_local ? data : dummy),
               ("cannot write dataset " + name).c_str());
}

std::vector<hsize_t> shape_of(hid_t loc, const std::string& name) {
  H5 dset(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose, ("no dataset " + name).c_str());
  H5 fspace(H5Dget_space(dset), H5Sclose, "H5Dget_space");
  const int nd = H5Sget_simple_extent_ndims(fspace);
  std::vector<hsize_t> dims(std::size_t(std::max(nd, 0)));
  H5Sget_simple_extent_dims(fspace, dims.data(), nullptr);
  return dims;
}

void read_rows(hid_t loc, const std::string& name, hid_t type, void* data, std::int64_t n_local, std::int64_t offset,
               const std::vector<hsize_t>& inner) {
  H5 dset(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose, ("no dataset " + name).c_str());
  H5 fspace(H5Dget_space(dset), H5Sclose, "H5Dget_space");
  const int nd = H5Sget_simple_extent_ndims(fspace);
  std::vector<hsize_t> dims(std::size_t(std::max(nd, 0)));
  H5Sget_simple_extent_dims(fspace, dims.data(), nullptr);
  CCDM_CHECK(dims.size() == inner.size() + 1 && std::equal(inner.begin(), inner.end(), dims.begin() + 1),
             "dataset " + name + " has an unexpected shape");
  CCDM_CHECK(hsize_t(offset + n_local) <= dims[0], "dataset " + name + ": rows out of range");
  hsize_t elems = 1;
  for (auto d : dims) elems *= d;
  if (elems == 0) return;  // empty dataset (the same on every rank)
  select_rows(fspace, n_local, offset, inner);
  H5 mspace = mem_space(n_local, inner);
  H5 dxpl = collective_dxpl();
  char dummy[256];
  h5_check_err(H5Dread(dset, type, mspace, fspace, dxpl, n_local ? data : dummy),
               ("cannot read dataset " + name).c_str());
}

namespace {
void write_attr_raw(hid_t obj, const std::string& name, hid_t type, const void* data, hsize_t n) {
  H5 space(H5Screate_simple(1, &n, nullptr), H5Sclose, "H5Screate_simple(attr)");
  H5 a(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
       ("cannot create attribute " + name).c_str());
  h5_check_err(H5Awrite(a, type, data), ("cannot write attribute " + name).c_str());
}
template <class T>
std::vector<T> read_attr_raw(hid_t obj, const std::string& name, hid_t type) {
  H5 a(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, ("no attribute " + name).c_str());
  H5 space(H5Aget_space(a), H5Sclose, "H5Aget_space");
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  std::vector<T> v(std::size_t(std::max<hssize_t>(n, 0)));
  h5_check_err(H5Aread(a, type, v.data()), ("cannot read attribute " + name).c_str());
  return v;
}
H5 string_type(std::size_t len) {
  H5 t(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy");
  h5_check_err(H5Tset_size(t, std::max<std::size_t>(len, 1)), "H5Tset_size");
  h5_check_err(H5Tset_strpad(t, H5T_STR_NULLPAD), "H5Tset_strpad");
  return t;
}
}  // namespace

void write_attr(hid_t obj, const std::string& name, std::span<const double> v) {
  write_attr_raw(obj, name, H5T_NATIVE_DOUBLE, v.data(), v.size());
}
void write_attr(hid_t obj, const std::string& name, std::span<const std::int64_t> v) {
  write_attr_raw(obj, name, H5T_NATIVE_INT64, v.data(), v.size());
}
void write_attr(hid_t obj, const std::string& name, const std::string& s) {
  H5 t = string_type(s.size());
  H5 space(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate");
  H5 a(H5Acreate2(obj, name.c_str(), t, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
       ("cannot create attribute " + name).c_str());
  std::string buf = s.empty() ? std::string(1, '\0') : s;
  h5_check_err(H5Awrite(a, t, buf.data()), ("cannot write attribute " + name).c_str());
}
namespace {
void write_attr_scalar_raw(hid_t obj, const std::string& name, hid_t type, const void* v) {
  H5 space(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate");
  H5 a(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
       ("cannot create attribute " + name).c_str());
  h5_check_err(H5Awrite(a, type, v), ("cannot write attribute " + name).c_str());
}
}  // namespace
void write_attr_scalar(hid_t obj, const std::string& name, double v) {
  write_attr_scalar_raw(obj, name, H5T_NATIVE_DOUBLE, &v);
}
void write_attr_scalar(hid_t obj, const std::string& name, std::int64_t v) {
  write_attr_scalar_raw(obj, name, H5T_NATIVE_INT64, &v);
}
std::vector<double> read_attr_doubles(hid_t obj, const std::string& name) {
  return read_attr_raw<double>(obj, name, H5T_NATIVE_DOUBLE);
}
std::vector<std::int64_t> read_attr_ints(hid_t obj, const std::string& name) {
  return read_attr_raw<std::int64_t>(obj, name, H5T_NATIVE_INT64);
}
std::string read_attr_string(hid_t obj, const std::string& name) {
  H5 a(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, ("no attribute " + name).c_str());
  H5 ft(H5Aget_type(a), H5Tclose, "H5Aget_type");
  const std::size_t n = H5Tget_size(ft);
  H5 t = string_type(n);
  std::string s(n, '\0');
  h5_check_err(H5Aread(a, t, s.data()), ("cannot read attribute " + name).c_str());
  s.resize(std::strlen(s.c_str()));
  return s;
}

void write_string_dataset(hid_t loc, const std::string& name, const std::string& s, int rank) {
  H5 t = string_type(s.size());
  H5 space(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate");
  H5 dset(H5Dcreate2(loc, name.c_str(), t, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
          ("cannot create dataset " + name).c_str());
  H5 fsel(H5Scopy(space), H5Sclose, "H5Scopy");
  H5 msel(H5Scopy(space), H5Sclose, "H5Scopy");
  if (rank != 0) {
    H5Sselect_none(fsel);
    H5Sselect_none(msel);
  }
  std::string buf = s.empty() ? std::string(1, '\0') : s;
  H5 dxpl = collective_dxpl();
  h5_check_err(H5Dwrite(dset, t, msel, fsel, dxpl, buf.data()), ("cannot write dataset " + name).c_str());
}
std::string read_string_dataset(hid_t loc, const std::string& name) {
  H5 dset(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose, ("no dataset " + name).c_str());
  H5 ft(H5Dget_type(dset), H5Tclose, "H5Dget_type");
  const std::size_t n = H5Tget_size(ft);
  H5 t = string_type(n);
  std::string s(n, '\0');
  H5 dxpl = collective_dxpl();
  h5_check_err(H5Dread(dset, t, H5S_ALL, H5S_ALL, dxpl, s.data()), ("cannot read dataset " + name).c_str());
  s.resize(std::strlen(s.c_str()));
  return s;
}

int comm_rank(MPI_Comm comm) {
  int r = 0;
  MPI_Comm_rank(comm, &r);
  return r;
}
int comm_size(MPI_Comm comm) {
  int s = 1;
  MPI_Comm_size(comm, &s);
  return s;
}

std::pair<std::int64_t, std::int64_t> offset_and_total(std::int64_t n, MPI_Comm comm) {
  std::int64_t off = 0, tot = 0;
  MPI_Exscan(&n, &off, 1, MPI_INT64_T, MPI_SUM, comm);
  if (comm_rank(comm) == 0) off = 0;  // MPI_Exscan leaves rank 0 undefined
  MPI_Allreduce(&n, &tot, 1, MPI_INT64_T, MPI_SUM, comm);
  return {off, tot};
}

std::vector<char> alltoallv(const std::vector<std::vector<char>>& send, MPI_Comm comm) {
  const int size = comm_size(comm);
  CCDM_CHECK(int(send.size()) == size, "alltoallv: one buffer per rank");
  std::vector<int> scount(static_cast<std::size_t>(size)), rcount(static_cast<std::size_t>(size)),
      sdisp(static_cast<std::size_t>(size)), rdisp(static_cast<std::size_t>(size));
  std::vector<char> sbuf;
  for (int r = 0; r < size; ++r) {
    CCDM_CHECK(send[std::size_t(r)].size() < std::size_t(1) << 31, "alltoallv: message too large");
    scount[std::size_t(r)] = int(send[std::size_t(r)].size());
    sdisp[std::size_t(r)] = int(sbuf.size());
    sbuf.insert(sbuf.end(), send[std::size_t(r)].begin(), send[std::size_t(r)].end());
  }
  MPI_Alltoall(scount.data(), 1, MPI_INT, rcount.data(), 1, MPI_INT, comm);
  std::int64_t total = 0;
  for (int r = 0; r < size; ++r) {
    rdisp[std::size_t(r)] = int(total);
    total += rcount[std::size_t(r)];
  }
  CCDM_CHECK(total < std::int64_t(1) << 31, "alltoallv: receive too large");
  std::vector<char> rbuf(std::size_t(std::max<std::int64_t>(total, 1)));
  sbuf.resize(std::max<std::size_t>(sbuf.size(), 1));
  MPI_Alltoallv(sbuf.data(), scount.data(), sdisp.data(), MPI_BYTE, rbuf.data(), rcount.data(), rdisp.data(), MPI_BYTE,
                comm);
  rbuf.resize(std::size_t(total));
  return rbuf;
}

std::vector<double> cells_to_blocks(std::span<const std::int64_t> owned_cells, const double* values, int width,
                                    std::int64_t n_cells, MPI_Comm comm) {
  const int size = comm_size(comm), rank = comm_rank(comm);
  std::vector<std::vector<char>> send(static_cast<std::size_t>(size));
  for (std::size_t i = 0; i < owned_cells.size(); ++i) {
    const std::int64_t c = owned_cells[i];
    CCDM_CHECK(c >= 0 && c < n_cells, "cell index out of range");
    auto& b = send[std::size_t(block_owner(n_cells, size, c))];
    append_bytes(b, c);
    const auto* p = reinterpret_cast<const char*>(values + i * std::size_t(width));
    b.insert(b.end(), p, p + sizeof(double) * std::size_t(width));
  }
  const std::vector<char> recv = alltoallv(send, comm);
  const std::int64_t lo = block_lo(n_cells, size, rank), hi = block_lo(n_cells, size, rank + 1);
  std::vector<double> block(std::size_t(hi - lo) * std::size_t(width));
  std::vector<char> seen(std::size_t(hi - lo), 0);
  std::size_t pos = 0;
  int bad = 0;
  while (pos < recv.size()) {
    const auto c = take_bytes<std::int64_t>(recv.data(), pos);
    if (seen[std::size_t(c - lo)]++) bad = 1;
    std::memcpy(block.data() + std::size_t(c - lo) * std::size_t(width), recv.data() + pos,
                sizeof(double) * std::size_t(width));
    pos += sizeof(double) * std::size_t(width);
  }
  for (char s : seen) bad |= s == 0;
  int any = 0;
  MPI_Allreduce(&bad, &any, 1, MPI_INT, MPI_MAX, comm);
  CCDM_CHECK(!any, "cell fields: every global cell must be owned by exactly one rank");
  return block;
}

std::vector<double> cells_from_blocks(std::span<const std::int64_t> owned_cells, std::span<const double> block,
                                      int width, std::int64_t n_cells, MPI_Comm comm) {
  const int size = comm_size(comm), rank = comm_rank(comm);
  // 1. requests: cell indices to the block owners
  std::vector<std::vector<char>> req(static_cast<std::size_t>(size));
  for (const std::int64_t c : owned_cells) {
    CCDM_CHECK(c >= 0 && c < n_cells, "cell index out of range");
    append_bytes(req[std::size_t(block_owner(n_cells, size, c))], c);
  }
  // receive requests per source: need the source of every request, so exchange counts first
  std::vector<int> scount(static_cast<std::size_t>(size)), rcount(static_cast<std::size_t>(size));
  for (int r = 0; r < size; ++r) scount[std::size_t(r)] = int(req[std::size_t(r)].size());
  MPI_Alltoall(scount.data(), 1, MPI_INT, rcount.data(), 1, MPI_INT, comm);
  const std::vector<char> got = alltoallv(req, comm);
  // 2. answers in request order, back to each source
  const std::int64_t lo = block_lo(n_cells, size, rank);
  std::vector<std::vector<char>> ans(static_cast<std::size_t>(size));
  std::size_t pos = 0;
  for (int r = 0; r < size; ++r) {
    const std::size_t end = pos + std::size_t(rcount[std::size_t(r)]);
    while (pos < end) {
      const auto c = take_bytes<std::int64_t>(got.data(), pos);
      const auto* p = reinterpret_cast<const char*>(block.data() + std::size_t(c - lo) * std::size_t(width));
      ans[std::size_t(r)].insert(ans[std::size_t(r)].end(), p, p + sizeof(double) * std::size_t(width));
    }
  }
  const std::vector<char> back = alltoallv(ans, comm);
  // 3. answers arrive grouped by block owner, each group in my request order
  std::vector<std::size_t> start(std::size_t(size) + 1, 0);
  for (int r = 0; r < size; ++r)
    start[std::size_t(r) + 1] = start[std::size_t(r)] + req[std::size_t(r)].size() / sizeof(std::int64_t);
  std::vector<std::size_t> next(start.begin(), start.end() - 1);
  std::vector<double> out(owned_cells.size() * std::size_t(width));
  for (std::size_t i = 0; i < owned_cells.size(); ++i) {
    const int r = block_owner(n_cells, size, owned_cells[i]);
    const std::size_t k = next[std::size_t(r)]++;
    std::memcpy(out.data() + i * std::size_t(width), back.data() + k * sizeof(double) * std::size_t(width),
                sizeof(double) * std::size_t(width));
  }
  return out;
}

}  // namespace ccdm::io::detail
