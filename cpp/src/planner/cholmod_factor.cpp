#include "hpfvva/planner/cholmod_factor.hpp"

#include <dlfcn.h>

#include <stdexcept>
#include <string>

namespace hpfvva {
namespace {
using Long = SuiteSparse_long;

void check(cholmod_common* c, const char* function) {
  if (c->status < CHOLMOD_OK)
    throw std::runtime_error(std::string(function) + ": CHOLMOD status " + std::to_string(c->status));
}
}  // namespace

CholmodCommon::CholmodCommon() {
  if (!cholmod_l_start(&c_)) throw std::runtime_error("cholmod_l_start failed");
  c_.print = 0;
  c_.error_handler = nullptr;
  c_.supernodal = CHOLMOD_SUPERNODAL;
  c_.final_ll = 1;
}

CholmodCommon::~CholmodCommon() { cholmod_l_finish(&c_); }

CholmodFactor::CholmodFactor(const SymmetricCsc& m, const std::vector<std::int64_t>& ordering) : n_(m.n) {
  cholmod_common* c = common_.get();
  const std::int64_t nnz = m.colptr.at(m.n);
  a_ = cholmod_l_allocate_sparse(m.n, m.n, nnz, /*sorted=*/1, /*packed=*/1, /*stype=*/1, CHOLMOD_REAL, c);
  if (!a_) {
    check(c, "cholmod_l_allocate_sparse");
    throw std::runtime_error("cholmod_l_allocate_sparse: out of memory");
  }
  auto* p = static_cast<Long*>(a_->p);
  auto* i = static_cast<Long*>(a_->i);
  auto* x = static_cast<double*>(a_->x);
  for (std::int64_t k = 0; k <= m.n; ++k) p[k] = m.colptr[k];
  for (std::int64_t k = 0; k < nnz; ++k) {
    i[k] = m.rowind[k];
    x[k] = m.values[k];
  }
  c->postorder = 1;
  if (!ordering.empty()) {
    if (static_cast<std::int64_t>(ordering.size()) != m.n)
      throw std::invalid_argument("CholmodFactor: ordering must be a permutation of the rows");
    std::vector<Long> perm(ordering.begin(), ordering.end());
    c->nmethods = 1;
    c->method[0].ordering = CHOLMOD_GIVEN;
    l_ = cholmod_l_analyze_p(a_, perm.data(), nullptr, 0, c);
    check(c, "cholmod_l_analyze_p");
  } else {
    c->nmethods = 1;
    c->method[0].ordering = CHOLMOD_AMD;
    l_ = cholmod_l_analyze(a_, c);
    check(c, "cholmod_l_analyze");
  }
  if (!l_) throw std::runtime_error("cholmod_l_analyze: no factor returned");
  ++analyze_count_;
  factorize();
}

CholmodFactor::~CholmodFactor() {
  cholmod_common* c = common_.get();
  if (l_) cholmod_l_free_factor(&l_, c);
  if (a_) cholmod_l_free_sparse(&a_, c);
}

namespace {
// The supernodal factorization's dense kernels are OpenBLAS's; with several threads their reduction order, and
// so the last bits of the factor, depend on the thread count (OPENBLAS_NUM_THREADS, one in a Dask worker). The
// factorization runs with one BLAS thread, so that plans are the same whatever the thread count. The symbols
// are looked up at run time: with another BLAS nothing is changed.
class SingleBlasThread {
 public:
  SingleBlasThread() {
    set_ = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
    auto get = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
    if (set_ && get) {
      saved_ = get();
      if (saved_ != 1) set_(1);
    }
  }
  ~SingleBlasThread() {
    if (set_ && saved_ > 1) set_(saved_);
  }
  SingleBlasThread(const SingleBlasThread&) = delete;
  SingleBlasThread& operator=(const SingleBlasThread&) = delete;

 private:
  void (*set_)(int) = nullptr;
  int saved_ = 1;
};
}  // namespace

void CholmodFactor::factorize() {
  const SingleBlasThread single;
  cholmod_common* c = common_.get();
  cholmod_l_factorize(a_, l_, c);
  check(c, "cholmod_l_factorize");
  if (c->status == CHOLMOD_NOT_POSDEF || static_cast<std::int64_t>(l_->minor) < n_)
    throw std::runtime_error("cholmod_l_factorize: matrix is not positive definite (column " +
                             std::to_string(l_->minor) + ")");
}

void CholmodFactor::refactor(const std::vector<double>& values) {
  const auto nnz = static_cast<std::size_t>(static_cast<Long*>(a_->p)[n_]);
  if (values.size() != nnz) throw std::invalid_argument("CholmodFactor::refactor: values do not match the pattern");
  std::copy(values.begin(), values.end(), static_cast<double*>(a_->x));
  factorize();
}

std::vector<double> CholmodFactor::solve(const std::vector<double>& b) {
  if (static_cast<std::int64_t>(b.size()) != n_) throw std::invalid_argument("CholmodFactor::solve: wrong size");
  cholmod_common* c = common_.get();
  cholmod_dense* bd = cholmod_l_allocate_dense(n_, 1, n_, CHOLMOD_REAL, c);
  check(c, "cholmod_l_allocate_dense");
  std::copy(b.begin(), b.end(), static_cast<double*>(bd->x));
  cholmod_dense* xd = nullptr;
  {
    const SingleBlasThread single;  // the supernodal solve's dense kernels too
    xd = cholmod_l_solve(CHOLMOD_A, l_, bd, c);
  }
  cholmod_l_free_dense(&bd, c);
  check(c, "cholmod_l_solve");
  std::vector<double> x(static_cast<double*>(xd->x), static_cast<double*>(xd->x) + n_);
  cholmod_l_free_dense(&xd, c);
  return x;
}

std::vector<XFloat> CholmodFactor::solve_extended(const std::vector<double>& b) const {
  if (static_cast<std::int64_t>(b.size()) != n_)
    throw std::invalid_argument("CholmodFactor::solve_extended: wrong size");
  if (!l_->is_super || !l_->is_ll)
    throw std::logic_error("CholmodFactor::solve_extended: needs a supernodal LL' factor");
  const auto* perm = static_cast<const Long*>(l_->Perm);
  const auto* super = static_cast<const Long*>(l_->super);
  const auto* pi = static_cast<const Long*>(l_->pi);
  const auto* px = static_cast<const Long*>(l_->px);
  const auto* s = static_cast<const Long*>(l_->s);
  const auto* lx = static_cast<const double*>(l_->x);
  const auto nsuper = static_cast<std::int64_t>(l_->nsuper);

  // P A P' = L L': solve L y = P b, then L' z = y, x = P' z.
  std::vector<XFloat> y(n_);
  for (std::int64_t k = 0; k < n_; ++k) y[k] = XFloat::from_double(b[perm[k]]);
  for (std::int64_t sn = 0; sn < nsuper; ++sn) {
    const Long c0 = super[sn], ncol = super[sn + 1] - c0, nrow = pi[sn + 1] - pi[sn];
    const Long* rows = s + pi[sn];
    const double* blk = lx + px[sn];
    for (Long cc = 0; cc < ncol; ++cc) {
      const Long j = c0 + cc;
      const double* col = blk + cc * nrow;
      y[j] = y[j].scaled(1.0 / col[cc]);
      if (y[j].m == 0.0) continue;
      for (Long r = cc + 1; r < nrow; ++r) {
        if (col[r] == 0.0) continue;
        y[rows[r]].add(y[j].scaled(-col[r]));
      }
    }
  }
  for (std::int64_t sn = nsuper - 1; sn >= 0; --sn) {
    const Long c0 = super[sn], ncol = super[sn + 1] - c0, nrow = pi[sn + 1] - pi[sn];
    const Long* rows = s + pi[sn];
    const double* blk = lx + px[sn];
    for (Long cc = ncol - 1; cc >= 0; --cc) {
      const Long j = c0 + cc;
      const double* col = blk + cc * nrow;
      XFloat acc = y[j];
      for (Long r = cc + 1; r < nrow; ++r) {
        if (col[r] == 0.0) continue;
        acc.add(y[rows[r]].scaled(-col[r]));
      }
      y[j] = acc.scaled(1.0 / col[cc]);
    }
  }
  std::vector<XFloat> x(n_);
  for (std::int64_t k = 0; k < n_; ++k) x[perm[k]] = y[k];
  return x;
}

double CholmodFactor::factor_nonzeros() const {
  const auto* super = static_cast<const Long*>(l_->super);
  const auto* pi = static_cast<const Long*>(l_->pi);
  double nz = 0.0;
  for (std::size_t sn = 0; sn < l_->nsuper; ++sn) {
    const double ncol = static_cast<double>(super[sn + 1] - super[sn]), nrow = static_cast<double>(pi[sn + 1] - pi[sn]);
    nz += ncol * nrow - ncol * (ncol - 1.0) / 2.0;
  }
  return nz;
}

double CholmodFactor::flops() const { return const_cast<CholmodCommon&>(common_).get()->fl; }

int CholmodFactor::ordering() const { return l_->ordering; }

}  // namespace hpfvva
