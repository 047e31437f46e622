// BandCholesky (src/gas/band_cholesky.hpp): the band factor of the single-rank pressure
// preconditioner. Solves checked by their residual against the matrix itself, on the pressure
// system's own structure (a five-point stencil) and on a random band matrix; failure on a
// matrix that is not positive definite. The factor is computed in double and stored in float
// for the solves (a preconditioner: CG takes it to the tolerance), so one solve leaves a
// residual of float size times the conditioning, and a few steps of iterative refinement with
// it reach double precision.
#include "../../src/gas/band_cholesky.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

using ccdm::gas::detail::BandCholesky;

namespace {
struct Csr {
  int n = 0;
  std::vector<int> ptr{0}, col;
  std::vector<double> val;
  void add(int j, double v) {
    col.push_back(j);
    val.push_back(v);
  }
  void end_row() { ptr.push_back(int(col.size())); }
  std::vector<double> mult(const std::vector<double>& x) const {
    std::vector<double> y(std::size_t(n), 0.0);
    for (int i = 0; i < n; ++i)
      for (int p = ptr[i]; p < ptr[i + 1]; ++p) y[i] += val[p] * x[col[p]];
    return y;
  }
};

// -div(k grad p) on an nx x nz grid, x fastest, Dirichlet at the top (as the outlet), a
// coefficient varying by orders of magnitude (as 1/beta does between a packed bed and free gas).
Csr five_point(int nx, int nz, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-3, 0);
  std::vector<double> kx(std::size_t((nx + 1) * nz)), kz(std::size_t(nx * (nz + 1)));
  for (auto& k : kx) k = std::pow(10.0, u(rng));
  for (auto& k : kz) k = std::pow(10.0, u(rng));
  Csr a;
  a.n = nx * nz;
  for (int z = 0; z < nz; ++z)
    for (int x = 0; x < nx; ++x) {
      const int i = x + nx * z;
      const double w = x > 0 ? kx[std::size_t(x + (nx + 1) * z)] : 0,
                   e = x + 1 < nx ? kx[std::size_t(x + 1 + (nx + 1) * z)] : 0;
      const double s = z > 0 ? kz[std::size_t(x + nx * z)] : 0;
      const double t = kz[std::size_t(x + nx * (z + 1))];  // z = nz - 1: the Dirichlet face
      if (z > 0) a.add(i - nx, -s);
      if (x > 0) a.add(i - 1, -w);
      a.add(i, w + e + s + (z + 1 < nz ? t : 2 * t));
      if (x + 1 < nx) a.add(i + 1, -e);
      if (z + 1 < nz) a.add(i + nx, -t);
      a.end_row();
    }
  return a;
}

// x = A^-1 b by iterative refinement with the factor: x += F^-1 (b - A x), `steps` times
std::vector<double> refine(const Csr& a, const BandCholesky& f, const std::vector<double>& b, int steps) {
  std::vector<double> x(b.size(), 0.0), r = b, dx(b.size());
  for (int s = 0; s < steps; ++s) {
    f.solve(r.data(), dx.data());
    for (std::size_t i = 0; i < x.size(); ++i) x[i] += dx[i];
    const auto ax = a.mult(x);
    for (std::size_t i = 0; i < x.size(); ++i) r[i] = b[i] - ax[i];
  }
  return x;
}

double rel_residual(const Csr& a, const std::vector<double>& x, const std::vector<double>& b) {
  const auto ax = a.mult(x);
  double r = 0, bn = 0;
  for (int i = 0; i < a.n; ++i) {
    r += (ax[i] - b[i]) * (ax[i] - b[i]);
    bn += b[i] * b[i];
  }
  return std::sqrt(r / bn);
}
}  // namespace

TEST(GasBandCholesky, FivePointStencilOfThePapersGrid) {
  std::mt19937 rng(7);
  const Csr a = five_point(20, 80, rng);
  const int w = BandCholesky::bandwidth(a.n, a.ptr.data(), a.col.data());
  EXPECT_EQ(w, 20);
  BandCholesky f;
  ASSERT_TRUE(f.factor(a.n, w, a.ptr.data(), a.col.data(), a.val.data()));
  EXPECT_EQ(f.stored_entries(), std::int64_t(a.n) * 21);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> b(static_cast<std::size_t>(a.n)), x(static_cast<std::size_t>(a.n));
  for (auto& v : b) v = u(rng);
  f.solve(b.data(), x.data());
  // float storage (2^-24 relative per entry) times the conditioning of coefficients spread over
  // three decades
  EXPECT_LT(rel_residual(a, x, b), 1e-4);
  EXPECT_LT(rel_residual(a, refine(a, f, b, 3), b), 1e-12);
  // in place (x aliasing b) gives the same answer, bit for bit
  std::vector<double> y = b;
  f.solve(y.data(), y.data());
  EXPECT_EQ(x, y);
}

TEST(GasBandCholesky, RandomBandMatrixAnyWidth) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (const int n : {150, 13, 8, 5, 1})  // and matrices smaller than a row group or two
    for (const int w0 : {0, 1, 3, 7, 40}) {
      const int w = std::min(w0, n - 1);
      // symmetric, strictly diagonally dominant: positive definite; both triangles given
      std::vector<double> dense(std::size_t(n * n), 0.0);
      for (int i = 0; i < n; ++i)
        for (int j = std::max(0, i - w); j < i; ++j)
          dense[std::size_t(i * n + j)] = dense[std::size_t(j * n + i)] = u(rng);
      for (int i = 0; i < n; ++i) {
        double s = 0;
        for (int j = 0; j < n; ++j) s += std::abs(dense[std::size_t(i * n + j)]);
        dense[std::size_t(i * n + i)] = s + 0.5;
      }
      Csr a;
      a.n = n;
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j)
          if (dense[std::size_t(i * n + j)] != 0) a.add(j, dense[std::size_t(i * n + j)]);
        a.end_row();
      }
      EXPECT_EQ(BandCholesky::bandwidth(n, a.ptr.data(), a.col.data()), w);
      BandCholesky f;
      ASSERT_TRUE(f.factor(n, w, a.ptr.data(), a.col.data(), a.val.data())) << "n " << n << " w " << w;
      std::vector<double> b(static_cast<std::size_t>(n)), x(static_cast<std::size_t>(n));
      for (auto& v : b) v = u(rng);
      f.solve(b.data(), x.data());
      EXPECT_LT(rel_residual(a, x, b), 1e-6) << "n " << n << " w " << w;  // well conditioned: float size
      EXPECT_LT(rel_residual(a, refine(a, f, b, 2), b), 1e-13) << "n " << n << " w " << w;
      // a wider band than the matrix needs gives the same solution to rounding
      BandCholesky g;
      ASSERT_TRUE(g.factor(n, w + 5, a.ptr.data(), a.col.data(), a.val.data()));
      std::vector<double> x2(static_cast<std::size_t>(n));
      g.solve(b.data(), x2.data());
      for (int i = 0; i < n; ++i) EXPECT_NEAR(x2[i], x[i], 1e-12 * (1 + std::abs(x[i]))) << "n " << n << " w " << w;
    }
}

TEST(GasBandCholesky, RefusesAMatrixThatIsNotPositiveDefinite) {
  // [[1, 2], [2, 1]]: eigenvalues 3 and -1
  const std::vector<int> ptr{0, 2, 4}, col{0, 1, 0, 1};
  const std::vector<double> val{1, 2, 2, 1};
  BandCholesky f;
  EXPECT_FALSE(f.factor(2, 1, ptr.data(), col.data(), val.data()));
  // a singular one (the pure-Neumann pressure matrix's kind) is refused too
  const std::vector<double> sing{1, -1, -1, 1};
  EXPECT_FALSE(f.factor(2, 1, ptr.data(), col.data(), sing.data()));
}

TEST(GasBandCholesky, BaselineAvx2AndAvx512KernelsAgreeToTheBit) {
  std::mt19937 rng(5);
  for (const int nx : {13, 20, 3}) {        // w = 13 (one partial older block), 20 (the paper's), 3 (none)
    const Csr a = five_point(nx, 37, rng);  // n = 37 nx: the last row group is padded
    const int w = BandCholesky::bandwidth(a.n, a.ptr.data(), a.col.data());
    std::uniform_real_distribution<double> u(-1, 1);
    std::vector<double> b(static_cast<std::size_t>(a.n));
    for (auto& v : b) v = u(rng);
    std::vector<std::vector<double>> x;
    int kernels = 0;
    for (int level : {0, 1, 2}) {  // baseline, AVX2, AVX-512F
      const bool avx2 = BandCholesky::enable_avx2(level >= 1);
      const bool avx512 = BandCholesky::enable_avx512(level >= 2);
      if ((level >= 1 && !avx2) || (level == 2 && !avx512)) continue;  // not on this CPU
      BandCholesky f;
      ASSERT_TRUE(f.factor(a.n, w, a.ptr.data(), a.col.data(), a.val.data()));
      x.emplace_back(std::size_t(a.n));
      f.solve(b.data(), x.back().data());
      EXPECT_LT(rel_residual(a, x.back(), b), 1e-4) << "w " << w << " level " << level;
      ++kernels;
    }
    BandCholesky::enable_avx2(true);
    BandCholesky::enable_avx512(true);
    for (std::size_t k = 1; k < x.size(); ++k) EXPECT_EQ(x[0], x[k]) << "w " << w << " kernel " << k;
    if (kernels < 3) std::printf("note: %d of the 3 band-solve kernels ran on this CPU\n", kernels);
  }
}

TEST(GasBandCholesky, KernelsAgreeToTheBitOnWideBands) {
  // the AVX-512 factor kernel is unrolled per 8-double chunk count (w < 48; up to 6 chunks), wider
  // bands take the AVX2 loop, and the inner groups' masked reads stop at w = 64: each side of
  // those limits, on every kernel, the same answer
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-1, 1);
  for (const int w : {8, 31, 40, 47, 48, 63, 64}) {
    const int n = 203;  // not a multiple of 8
    Csr a;
    a.n = n;
    std::vector<double> lower(std::size_t(n) * std::size_t(w + 1), 0.0);  // L(i, i - k) at i (w + 1) + k
    for (int i = 0; i < n; ++i)
      for (int k = 1; k <= std::min(w, i); ++k) lower[std::size_t(i * (w + 1) + k)] = u(rng);
    for (int i = 0; i < n; ++i) {
      double s = 1.0;
      for (int j = std::max(0, i - w); j <= std::min(n - 1, i + w); ++j)
        if (j != i) s += std::abs(lower[std::size_t(std::max(i, j) * (w + 1) + std::abs(i - j))]);
      for (int j = std::max(0, i - w); j <= std::min(n - 1, i + w); ++j)
        a.add(j, j == i ? s : lower[std::size_t(std::max(i, j) * (w + 1) + std::abs(i - j))]);
      a.end_row();
    }
    std::vector<double> b(static_cast<std::size_t>(n));
    for (auto& v : b) v = u(rng);
    std::vector<std::vector<double>> x;
    for (int level : {0, 1, 2}) {
      const bool avx2 = BandCholesky::enable_avx2(level >= 1);
      const bool avx512 = BandCholesky::enable_avx512(level >= 2);
      if ((level >= 1 && !avx2) || (level == 2 && !avx512)) continue;
      BandCholesky f;
      ASSERT_TRUE(f.factor(n, w, a.ptr.data(), a.col.data(), a.val.data())) << "w " << w;
      x.emplace_back(std::size_t(n));
      f.solve(b.data(), x.back().data());
      EXPECT_LT(rel_residual(a, x.back(), b), 1e-6) << "w " << w << " level " << level;
    }
    BandCholesky::enable_avx2(true);
    BandCholesky::enable_avx512(true);
    for (std::size_t k = 1; k < x.size(); ++k) EXPECT_EQ(x[0], x[k]) << "w " << w << " kernel " << k;
  }
}
