// Private helpers of the I/O layer: HDF5 handles (RAII), checked calls, element-type traits
// of the ParticleStore fields, collective row I/O, attributes, and the MPI exchanges that
// move rows between "owner" order and contiguous blocks of a global numbering.
#pragma once
#include <hdf5.h>
#include <mpi.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "ccdm/core/error.hpp"
#include "ccdm/core/vec3.hpp"
#include "ccdm/particles/particle_store.hpp"

namespace ccdm::io::detail {

// Throw ccdm::Error (exit 1) with `what` and the HDF5 error stack.
[[noreturn]] void h5_fail(const std::string& what);
// Removes the partial file (rank 0) and throws ccdm::Error (exit 1) naming it (guarded_write).
[[noreturn]] void rethrow_write_error(const std::string& path, MPI_Comm comm, const std::string& what);
// Switch off HDF5's automatic error printing (called before the first file operation).
void quiet_hdf5_errors();
// Runs write(), which creates and fills the file `path`. On an error (a full disk, a quota,
// EFBIG) rank 0 removes the partial file and the error is rethrown naming it; files written
// before stay as they are.
template <class F>
auto guarded_write(const std::string& path, MPI_Comm comm, F&& write) -> decltype(write()) {
  try {
    return write();
  } catch (const Error& e) {
    rethrow_write_error(path, comm, e.what());
  }
}
inline hid_t h5_check(hid_t id, const char* what) {
  if (id < 0) h5_fail(what);
  return id;
}
inline void h5_check_err(herr_t e, const char* what) {
  if (e < 0) h5_fail(what);
}

// Owning handle; closes with the matching H5?close.
class H5 {
 public:
  using Closer = herr_t (*)(hid_t);
  H5() = default;
  H5(hid_t id, Closer c, const char* what) : id_(h5_check(id, what)), close_(c) {}
  H5(const H5&) = delete;
  H5& operator=(const H5&) = delete;
  H5(H5&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  H5& operator=(H5&& o) noexcept {
    reset();
    id_ = o.id_;
    close_ = o.close_;
    o.id_ = -1;
    return *this;
  }
  ~H5() { reset(); }
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = -1;
  }
  operator hid_t() const { return id_; }

 private:
  hid_t id_ = -1;
  Closer close_ = nullptr;
};

// Element type of a ParticleStore field: HDF5 base type and the dimensions after the first.
template <class T>
struct H5Elem;
template <>
struct H5Elem<std::int64_t> {
  static hid_t type() { return H5T_NATIVE_INT64; }
  static std::vector<hsize_t> inner() { return {}; }
  static constexpr bool integer = true;
};
template <>
struct H5Elem<std::int32_t> {
  static hid_t type() { return H5T_NATIVE_INT32; }
  static std::vector<hsize_t> inner() { return {}; }
  static constexpr bool integer = true;
};
template <>
struct H5Elem<double> {
  static hid_t type() { return H5T_NATIVE_DOUBLE; }
  static std::vector<hsize_t> inner() { return {}; }
  static constexpr bool integer = false;
};
template <>
struct H5Elem<Vec3> {
  static_assert(sizeof(Vec3) == 3 * sizeof(double));
  static hid_t type() { return H5T_NATIVE_DOUBLE; }
  static std::vector<hsize_t> inner() { return {3}; }
  static constexpr bool integer = false;
};
template <>
struct H5Elem<WallHistory> {
  static_assert(sizeof(WallHistory) == 18 * sizeof(double));
  static hid_t type() { return H5T_NATIVE_DOUBLE; }
  static std::vector<hsize_t> inner() { return {6, 3}; }
  static constexpr bool integer = false;
};

// Files: parallel (MPI-IO, collective metadata) create/open; serial open for reading.
H5 create_file(const std::string& path, MPI_Comm comm);
H5 open_file(const std::string& path, MPI_Comm comm);
H5 open_file_serial(const std::string& path);
H5 collective_dxpl();
H5 make_group(hid_t loc, const std::string& name);
H5 open_group(hid_t loc, const std::string& name);
bool exists(hid_t loc, const std::string& name);

// Create dataset `name` of shape (n_total, inner...) and write rows [offset, offset + n_local)
// from `data` (collective).
void write_rows(hid_t loc, const std::string& name, hid_t type, const void* data, std::int64_t n_local,
                std::int64_t offset, std::int64_t n_total, const std::vector<hsize_t>& inner);
// Read rows [offset, offset + n_local) of dataset `name` into data (collective). Checks the
// inner dimensions.
void read_rows(hid_t loc, const std::string& name, hid_t type, void* data, std::int64_t n_local, std::int64_t offset,
               const std::vector<hsize_t>& inner);
// Shape of a dataset.
std::vector<hsize_t> shape_of(hid_t loc, const std::string& name);

// Attributes (all ranks call with the same values).
void write_attr(hid_t obj, const std::string& name, std::span<const double> v);
void write_attr(hid_t obj, const std::string& name, std::span<const std::int64_t> v);
void write_attr(hid_t obj, const std::string& name, const std::string& s);
// A scalar attribute (h5py: f.attrs[name] is a number, not an array).
void write_attr_scalar(hid_t obj, const std::string& name, double v);
void write_attr_scalar(hid_t obj, const std::string& name, std::int64_t v);
// Read an attribute (scalar or 1-D) as a vector.
std::vector<double> read_attr_doubles(hid_t obj, const std::string& name);
std::vector<std::int64_t> read_attr_ints(hid_t obj, const std::string& name);
std::string read_attr_string(hid_t obj, const std::string& name);
// A string as a scalar fixed-length string dataset (written by rank 0, read by all).
void write_string_dataset(hid_t loc, const std::string& name, const std::string& s, int rank);
std::string read_string_dataset(hid_t loc, const std::string& name);

// ---- MPI ----
int comm_rank(MPI_Comm comm);
int comm_size(MPI_Comm comm);
// Exclusive prefix sum and total of n over the ranks.
std::pair<std::int64_t, std::int64_t> offset_and_total(std::int64_t n, MPI_Comm comm);
// send[r] goes to rank r; the result is everything received, concatenated in source-rank order.
std::vector<char> alltoallv(const std::vector<std::vector<char>>& send, MPI_Comm comm);

// Balanced contiguous blocks of [0, total) over `size` ranks: rank r holds [lo(r), lo(r+1)).
inline std::int64_t block_lo(std::int64_t total, int size, int r) {
  const std::int64_t base = total / size, rem = total % size;
  return r * base + std::min<std::int64_t>(r, rem);
}
inline int block_owner(std::int64_t total, int size, std::int64_t idx) {
  const std::int64_t base = total / size, rem = total % size;
  if (idx < rem * (base + 1)) return int(idx / (base + 1));
  return int(rem + (idx - rem * (base + 1)) / base);
}

// Move per-cell values from owner order to blocks: on return, block[(c - lo) * width + w] holds
// value w of global cell c for the caller's block [lo, hi) (lo = block_lo(n_cells, size, rank)).
// `values[i * width + w]` belongs to owned_cells[i]. Checks that every cell arrives exactly once.
std::vector<double> cells_to_blocks(std::span<const std::int64_t> owned_cells, const double* values, int width,
                                    std::int64_t n_cells, MPI_Comm comm);
// The inverse: values of the caller's owned cells from the blocks.
std::vector<double> cells_from_blocks(std::span<const std::int64_t> owned_cells, std::span<const double> block,
                                      int width, std::int64_t n_cells, MPI_Comm comm);

template <class T>
void append_bytes(std::vector<char>& buf, const T& v) {
  static_assert(std::is_trivially_copyable_v<T>);
  const auto* p = reinterpret_cast<const char*>(&v);
  buf.insert(buf.end(), p, p + sizeof(T));
}
template <class T>
T take_bytes(const char* buf, std::size_t& pos) {
  T v;
  std::memcpy(static_cast<void*>(&v), buf + pos, sizeof(T));
  pos += sizeof(T);
  return v;
}

}  // namespace ccdm::io::detail
