// Probe (issue 13): PCG with an algebraic multigrid preconditioner on the DEM static system,
// against today's direct solve (solve_static: CHOLMOD supernodal LL^T + one refinement step),
// in one process, on the fixed-beam lattices of tests/bench_dem.cc (n cells across the depth).
//
// The system: K of the beam lattice with every DOF kept (3 per particle, so ML / BoomerAMG see
// a constant block size) and the held DOFs made Dirichlet rows (their row and column zeroed, the
// diagonal kept, right-hand side 0): the same solution on the free DOFs as the reduced system.
//
// Stop rule and error bar. PCG from x0 = 0 minimises the energy error; with rho_k = r_k^T M^-1 r_k
// and mu_min the smallest eigenvalue of M^-1 K,
//   ||e_k||_K^2 = r_k^T K^-1 r_k <= rho_k / mu_min,
// and ||x||_K^2 = ||x_k||_K^2 + ||e_k||_K^2 >= b^T x_k (CG from zero: x_k^T K x_k = b^T x_k).
// So eps_k = sqrt(rho_k / (mu_min b^T x_k)) bounds the relative energy error. mu_min is taken as
// the smallest Ritz value of CG's Lanczos tridiagonal (an estimate from above, so eps_k is an
// estimate, checked here against the direct solution).
//
// Not built by CMake (it links hypre, which the suite does not use); the README's "Performance"
// table came from it. Build against a Release build of the suite:
//   mpicxx -std=c++17 -O3 -DNDEBUG -fopenmp -I. -Itests -I/usr/include/eigen3 \
//     -I/usr/include/trilinos -I/usr/include/hypre -I/usr/include/suitesparse \
//     tests/probes/static_amg_probe.cc -o probe build/libbbm_dem.a build/libbbm_scene.a \
//     -ltrilinos_ml -ltrilinos_epetra -ltrilinos_teuchosparameterlist -ltrilinos_teuchoscore \
//     -ltrilinos_teuchoscomm -ltrilinos_teuchosnumerics -ltrilinos_amesos -ltrilinos_ifpack \
//     -ltrilinos_aztecoo -ltrilinos_epetraext -lHYPRE -lcholmod -ltomlplusplus -ldl
// and run with OMP_NUM_THREADS=1 (every solver on one thread; times are process CPU seconds).
// usage: probe [ml|hypre|both] n1 n2 ... [--tol 1e-10] [--impl] [--smoother S] [--sweeps k]
//   --impl: also time solve_static with dem.static_solver = "amg" (the committed path) in this
//   process.
#include <mpi.h>

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "Epetra_CrsMatrix.h"
#include "Epetra_Map.h"
#include "Epetra_MpiComm.h"
#include "Epetra_MultiVector.h"
#include "HYPRE.h"
#include "HYPRE_parcsr_ls.h"
#include "_hypre_parcsr_mv.h"
#include "dem/model.h"
#include "dem/spd_factor.h"
#include "ml_MultiLevelPreconditioner.h"
#include "test_util.h"

using namespace bbm;
using namespace bbm::dem;
// Process CPU time: both solvers run on one thread (CHOLMOD with the serial OpenBLAS, ML and
// BoomerAMG serial, OMP_NUM_THREADS=1), and the machine is shared, so CPU seconds are the
// comparable measure; wall seconds are printed beside them.
#include <ctime>
struct Clock {
  struct time_point { double cpu, wall; };
  static time_point now() {
    timespec c, w;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c);
    clock_gettime(CLOCK_MONOTONIC, &w);
    return {c.tv_sec + 1e-9 * c.tv_nsec, w.tv_sec + 1e-9 * w.tv_nsec};
  }
};
static double g_wall = 0;  // wall seconds of the last since()
static double since(Clock::time_point t0) {
  const Clock::time_point t = Clock::now();
  g_wall = t.wall - t0.wall;
  return t.cpu - t0.cpu;
}

struct Csr {  // full symmetric, row-major
  int n = 0;
  std::vector<int> ptr, col;
  std::vector<double> val;
  void apply(const double* x, double* y) const {

    for (int i = 0; i < n; ++i) {
      double s = 0;
      for (int k = ptr[i]; k < ptr[i + 1]; ++k) s += val[k] * x[col[k]];
      y[i] = s;
    }
  }
};

// K with all DOFs, held rows / columns zeroed but for the diagonal.
Csr assemble_dirichlet(const Model& m) {
  const int n = m.dofs();
  std::vector<int> all(n);
  for (int d = 0; d < n; ++d) all[d] = d;
  const Eigen::SparseMatrix<double> L = assemble_free_lower(m, all, n);  // column-major lower
  Csr A;
  A.n = n;
  std::vector<int> cnt(n + 1, 0);
  for (int c = 0; c < n; ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(L, c); it; ++it) {
      const int r = it.row();
      const bool keep = r == c || (!m.held[r] && !m.held[c]);
      if (!keep) continue;
      ++cnt[r + 1];
      if (r != c) ++cnt[c + 1];
    }
  for (int i = 0; i < n; ++i) cnt[i + 1] += cnt[i];
  A.ptr = cnt;
  A.col.resize(cnt[n]);
  A.val.resize(cnt[n]);
  std::vector<int> fill(cnt.begin(), cnt.end() - 1);
  // Column c of L holds rows r >= c in increasing order: visiting columns in order, row r gets
  // its entries (r, c) for c <= r in increasing c; the mirrored (c, r) entries with r > c come
  // later for row c... so sort each row afterwards.
  for (int c = 0; c < n; ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(L, c); it; ++it) {
      const int r = it.row();
      const bool keep = r == c || (!m.held[r] && !m.held[c]);
      if (!keep) continue;
      A.col[fill[r]] = c;
      A.val[fill[r]++] = it.value();
      if (r != c) {
        A.col[fill[c]] = r;
        A.val[fill[c]++] = it.value();
      }
    }
  return A;
}

struct CgResult {
  int iterations = 0;
  double eps_estimate = NAN, mu_min = NAN, mu_max = NAN, seconds = 0;
  double change_estimate = NAN;  // |x_k - x_{k-d}|_inf / |x_k|_inf * q / (1 - q)
  std::vector<double> x;
};

// PCG with the energy stop rule of the header comment.
CgResult pcg(const Csr& A, const std::vector<double>& b,
             const std::function<void(const double*, double*)>& M, double tol, int max_it) {
  const auto t0 = Clock::now();
  const int n = A.n;
  CgResult R;
  std::vector<double> x(n, 0.0), r = b, z(n), p(n), q(n);
  M(r.data(), z.data());
  double rho = 0;
  for (int i = 0; i < n; ++i) rho += r[i] * z[i];
  p = z;
  std::vector<double> alphas, betas;
  double bx = 0;
  const int d = 2;
  std::vector<std::vector<double>> hist;  // x_{k-d} .. x_{k-1}
  std::vector<double> eps_hist;
  for (int k = 0; k < max_it; ++k) {
    hist.push_back(x);
    if (static_cast<int>(hist.size()) > d) hist.erase(hist.begin());
    A.apply(p.data(), q.data());
    double pq = 0;
    for (int i = 0; i < n; ++i) pq += p[i] * q[i];
    const double alpha = rho / pq;
    for (int i = 0; i < n; ++i) {
      x[i] += alpha * p[i];
      r[i] -= alpha * q[i];
    }
    M(r.data(), z.data());
    double rho_new = 0;
    for (int i = 0; i < n; ++i) rho_new += r[i] * z[i];
    const double beta = rho_new / rho;
    alphas.push_back(alpha);
    betas.push_back(beta);
    bx = 0;
    for (int i = 0; i < n; ++i) bx += b[i] * x[i];
    // Lanczos tridiagonal of M^-1 K from the CG coefficients.
    const int m = static_cast<int>(alphas.size());
    Eigen::VectorXd diag(m), off(std::max(m - 1, 0));
    for (int j = 0; j < m; ++j) {
      diag[j] = 1.0 / alphas[j] + (j > 0 ? betas[j - 1] / alphas[j - 1] : 0.0);
      if (j + 1 < m) off[j] = std::sqrt(betas[j]) / alphas[j];
    }
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es;
    es.computeFromTridiagonal(diag, off, Eigen::EigenvaluesOnly);
    R.mu_min = es.eigenvalues()[0];
    R.mu_max = es.eigenvalues()[m - 1];
    R.iterations = k + 1;
    R.eps_estimate = std::sqrt(std::max(rho_new, 0.0) / (R.mu_min * bx));
    rho = rho_new;
    eps_hist.push_back(R.eps_estimate);
    if (R.eps_estimate <= tol) {
      const int kk = static_cast<int>(eps_hist.size()) - 1;
      if (kk >= d) {
        const double q = eps_hist[kk] / eps_hist[kk - d];
        double dn = 0, xn = 0;
        for (int i = 0; i < n; ++i) {
          dn = std::max(dn, std::abs(x[i] - hist.front()[i]));
          xn = std::max(xn, std::abs(x[i]));
        }
        R.change_estimate = dn / xn * q / (1 - q);
      }
      break;
    }
    for (int i = 0; i < n; ++i) p[i] = z[i] + beta * p[i];
  }
  R.x = x;
  R.seconds = since(t0);
  return R;
}

// Rigid-body modes of the particles, column-major n x 3: translation x, y; rotation about the
// centroid (u = (-(y - yc), x - xc), theta = 1).
std::vector<double> rigid_modes(const Model& m) {
  const int np = m.particles.size(), n = 3 * np;
  double xc = 0, yc = 0;
  for (int k = 0; k < np; ++k) xc += m.particles.x[k], yc += m.particles.y[k];
  xc /= np, yc /= np;
  std::vector<double> ns(3 * static_cast<size_t>(n), 0.0);
  for (int k = 0; k < np; ++k) {
    ns[3 * k] = 1.0;
    ns[n + 3 * k + 1] = 1.0;
    ns[2 * n + 3 * k] = -(m.particles.y[k] - yc);
    ns[2 * n + 3 * k + 1] = m.particles.x[k] - xc;
    ns[2 * n + 3 * k + 2] = 1.0;
  }
  return ns;
}

struct Compare {
  double err_inf = NAN, err_energy = NAN;
};
Compare compare(const Csr& A, const std::vector<double>& x, const std::vector<double>& xd) {
  const int n = A.n;
  std::vector<double> e(n), Ke(n), Kx(n);
  double einf = 0, xinf = 0;
  for (int i = 0; i < n; ++i) {
    e[i] = x[i] - xd[i];
    einf = std::max(einf, std::abs(e[i]));
    xinf = std::max(xinf, std::abs(xd[i]));
  }
  A.apply(e.data(), Ke.data());
  A.apply(xd.data(), Kx.data());
  double eKe = 0, xKx = 0;
  for (int i = 0; i < n; ++i) eKe += e[i] * Ke[i], xKx += xd[i] * Kx[i];
  return {einf / xinf, std::sqrt(eKe / xKx)};
}

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  std::string which = "ml";
  double tol = 1e-8;
  std::vector<int> ns;
  std::string smoother = "Chebyshev";
  int sweeps = 2;
  double threshold = 0.0;
  bool impl = false;
  for (int a = 1; a < argc; ++a) {
    const std::string s = argv[a];
    if (s == "ml" || s == "hypre" || s == "both") which = s;
    else if (s == "--impl") impl = true;
    else if (s == "--tol") tol = std::atof(argv[++a]);
    else if (s == "--smoother") smoother = argv[++a];
    else if (s == "--sweeps") sweeps = std::atoi(argv[++a]);
    else if (s == "--threshold") threshold = std::atof(argv[++a]);
    else ns.push_back(std::atoi(s.c_str()));
  }
  for (const int cells : ns) {
    const Model m = build_model(test::fixed_beam_scene(1.0 / cells), 0.715);
    const int n = m.dofs();
    std::printf("== n = %d cells: %d particles, %d DOFs, %d bonds\n", cells, m.particles.size(), n,
                m.bonds.size());
    // Direct: today's solve_static, whole (assembly, factorisation, solve, refinement).
    StaticSolveInfo info;
    auto t0 = Clock::now();
    const Eigen::VectorXd ud = solve_static(m, &info);
    const double t_direct = since(t0);
    std::printf("cholmod solve_static: %.3f s cpu (%.3f wall)  refinement_change %.2e  backward_error %.2e\n",
                t_direct, g_wall, info.refinement_change, info.backward_error);
    std::fflush(stdout);
    std::vector<double> xd(ud.data(), ud.data() + n);

    t0 = Clock::now();
    const Csr A = assemble_dirichlet(m);
    const double t_asm = since(t0);
    std::vector<double> b(n);
    for (int d = 0; d < n; ++d) b[d] = m.held[d] ? 0.0 : m.f_ext[d];
    const std::vector<double> nsp = rigid_modes(m);
    std::printf("assembly (all DOFs, Dirichlet rows, CSR): %.3f s, nnz %zu\n", t_asm, A.val.size());

    if (which == "ml" || which == "both") {
      Epetra_MpiComm comm(MPI_COMM_WORLD);
      t0 = Clock::now();
      Epetra_Map map(n, 0, comm);
      std::vector<int> rowlen(n);
      for (int i = 0; i < n; ++i) rowlen[i] = A.ptr[i + 1] - A.ptr[i];
      Epetra_CrsMatrix E(Copy, map, rowlen.data(), true);
      for (int i = 0; i < n; ++i)
        E.InsertGlobalValues(i, rowlen[i], const_cast<double*>(&A.val[A.ptr[i]]),
                             const_cast<int*>(&A.col[A.ptr[i]]));
      E.FillComplete();
      const double t_copy = since(t0);
      Teuchos::ParameterList list;
      ML_Epetra::SetDefaults("SA", list);
      list.set("ML output", 0);
      list.set("PDE equations", 3);
      list.set("null space: type", "pre-computed");
      list.set("null space: dimension", 3);
      list.set("null space: vectors", const_cast<double*>(nsp.data()));
      list.set("aggregation: type", "Uncoupled");
      list.set("aggregation: threshold", threshold);
      list.set("smoother: type", smoother);
      list.set("smoother: sweeps", sweeps);
      list.set("smoother: pre or post", "both");
      list.set("coarse: type", "Amesos-KLU");
      list.set("coarse: max size", 1000);
      list.set("max levels", 10);
      t0 = Clock::now();
      ML_Epetra::MultiLevelPreconditioner P(E, list, true);
      const double t_setup = since(t0);
      Epetra_MultiVector X(map, 1), Y(map, 1);
      auto M = [&](const double* r, double* z) {
        std::memcpy(X[0], r, sizeof(double) * n);
        P.ApplyInverse(X, Y);
        std::memcpy(z, Y[0], sizeof(double) * n);
      };
      const CgResult R = pcg(A, b, M, tol, 2000);
      const Compare c = compare(A, R.x, xd);
      const double total = t_asm + t_copy + t_setup + R.seconds;
      std::printf(
          "ML SA (%s x%d, thr %g): levels %d, copy %.3f s, setup %.3f s, PCG %d it %.3f s; "
          "total %.3f s; ratio cholmod/ml %.2f\n  eps_estimate %.2e (mu_min %.3e mu_max %.3f); "
          "achieved energy %.2e, inf %.2e; change estimate %.2e\n",
          smoother.c_str(), sweeps, threshold, P.GetML()->ML_num_actual_levels, t_copy, t_setup, R.iterations,
          R.seconds, total, t_direct / total, R.eps_estimate, R.mu_min, R.mu_max, c.err_energy,
          c.err_inf, R.change_estimate);
      std::fflush(stdout);
    }
    if (impl) {  // the committed path, dem.static_solver = "amg", in this same process
      Model mi = m;
      mi.static_solver = DemStaticSolver::amg;
      StaticSolveInfo ai;
      t0 = Clock::now();
      const Eigen::VectorXd ua = solve_static(mi, &ai);
      const double t_impl = since(t0);
      std::printf("impl solve_static(amg): %.3f s cpu (%.3f wall): setup %.3f iterate %.3f wall, "
                  "%d it; ratio cholmod/impl %.2f\n", t_impl, g_wall, ai.setup_s, ai.iterate_s,
                  ai.iterations, t_direct / t_impl);
      t0 = Clock::now();
      solve_static(mi, &ai);
      const double t_impl2 = since(t0);
      std::printf("impl again: %.3f s cpu (%.3f wall): setup %.3f iterate %.3f\n", t_impl2, g_wall,
                  ai.setup_s, ai.iterate_s);
      std::fflush(stdout);
    }
    if (which == "hypre" || which == "both") {
      t0 = Clock::now();
      HYPRE_IJMatrix IJ;
      HYPRE_IJMatrixCreate(MPI_COMM_WORLD, 0, n - 1, 0, n - 1, &IJ);
      HYPRE_IJMatrixSetObjectType(IJ, HYPRE_PARCSR);
      std::vector<HYPRE_Int> rows(n), ncols(n);
      for (int i = 0; i < n; ++i) rows[i] = i, ncols[i] = A.ptr[i + 1] - A.ptr[i];
      HYPRE_IJMatrixSetRowSizes(IJ, ncols.data());
      HYPRE_IJMatrixInitialize(IJ);
      std::vector<HYPRE_BigInt> cols(A.col.begin(), A.col.end());
      HYPRE_IJMatrixSetValues(IJ, n, ncols.data(), rows.data(), cols.data(), A.val.data());
      HYPRE_IJMatrixAssemble(IJ);
      HYPRE_ParCSRMatrix parA;
      HYPRE_IJMatrixGetObject(IJ, reinterpret_cast<void**>(&parA));
      HYPRE_IJVector IJb, IJx;
      for (HYPRE_IJVector* v : {&IJb, &IJx}) {
        HYPRE_IJVectorCreate(MPI_COMM_WORLD, 0, n - 1, v);
        HYPRE_IJVectorSetObjectType(*v, HYPRE_PARCSR);
        HYPRE_IJVectorInitialize(*v);
        HYPRE_IJVectorAssemble(*v);
      }
      HYPRE_ParVector pb, px;
      HYPRE_IJVectorGetObject(IJb, reinterpret_cast<void**>(&pb));
      HYPRE_IJVectorGetObject(IJx, reinterpret_cast<void**>(&px));
      double* bdata = hypre_VectorData(hypre_ParVectorLocalVector((hypre_ParVector*)pb));
      double* xdata = hypre_VectorData(hypre_ParVectorLocalVector((hypre_ParVector*)px));
      // Rigid-body modes as interpolation vectors (the rotation only: translations are
      // reproduced by the nodal interpolation itself, hypre's docs).
      std::vector<HYPRE_ParVector> iv;
      std::vector<HYPRE_IJVector> ivij;
      for (int q = 2; q < 3; ++q) {
        HYPRE_IJVector v;
        HYPRE_IJVectorCreate(MPI_COMM_WORLD, 0, n - 1, &v);
        HYPRE_IJVectorSetObjectType(v, HYPRE_PARCSR);
        HYPRE_IJVectorInitialize(v);
        HYPRE_IJVectorSetValues(v, n, rows.data(), &nsp[static_cast<size_t>(q) * n]);
        HYPRE_IJVectorAssemble(v);
        HYPRE_ParVector pv;
        HYPRE_IJVectorGetObject(v, reinterpret_cast<void**>(&pv));
        iv.push_back(pv);
        ivij.push_back(v);
      }
      const double t_copy = since(t0);
      HYPRE_Solver amg;
      HYPRE_BoomerAMGCreate(&amg);
      HYPRE_BoomerAMGSetPrintLevel(amg, 0);
      HYPRE_BoomerAMGSetMaxIter(amg, 1);
      HYPRE_BoomerAMGSetTol(amg, 0.0);
      HYPRE_BoomerAMGSetNumFunctions(amg, 3);
      HYPRE_BoomerAMGSetNodal(amg, 4);  // row-sum norm of the 3x3 blocks
      HYPRE_BoomerAMGSetStrongThreshold(amg, threshold > 0 ? threshold : 0.5);
      HYPRE_BoomerAMGSetCoarsenType(amg, 8);  // PMIS
      HYPRE_BoomerAMGSetInterpType(amg, 6);   // extended+i
      HYPRE_BoomerAMGSetPMaxElmts(amg, 4);
      HYPRE_BoomerAMGSetRelaxType(amg, 8);    // l1 symmetric Gauss-Seidel
      HYPRE_BoomerAMGSetNumSweeps(amg, 1);
      HYPRE_BoomerAMGSetInterpVecVariant(amg, 2);
      HYPRE_BoomerAMGSetInterpVectors(amg, static_cast<int>(iv.size()), iv.data());
      t0 = Clock::now();
      std::memcpy(bdata, b.data(), sizeof(double) * n);
      HYPRE_BoomerAMGSetup(amg, parA, pb, px);
      const double t_setup = since(t0);
      auto M = [&](const double* r, double* z) {
        std::memcpy(bdata, r, sizeof(double) * n);
        std::memset(xdata, 0, sizeof(double) * n);
        HYPRE_BoomerAMGSolve(amg, parA, pb, px);
        std::memcpy(z, xdata, sizeof(double) * n);
      };
      const CgResult R = pcg(A, b, M, tol, 2000);
      const Compare c = compare(A, R.x, xd);
      const double total = t_asm + t_copy + t_setup + R.seconds;
      HYPRE_Int levels = 0;
      HYPRE_BoomerAMGGetNumIterations(amg, &levels);
      std::printf(
          "BoomerAMG (nodal, GM interp): copy %.3f s, setup %.3f s, PCG %d it %.3f s; total "
          "%.3f s; ratio cholmod/hypre %.2f\n  eps_estimate %.2e (mu_min %.3e mu_max %.3f); "
          "achieved energy %.2e, inf %.2e\n",
          t_copy, t_setup, R.iterations, R.seconds, total, t_direct / total, R.eps_estimate,
          R.mu_min, R.mu_max, c.err_energy, c.err_inf);
      std::fflush(stdout);
      HYPRE_BoomerAMGDestroy(amg);
      for (auto v : ivij) HYPRE_IJVectorDestroy(v);
      HYPRE_IJVectorDestroy(IJb);
      HYPRE_IJVectorDestroy(IJx);
      HYPRE_IJMatrixDestroy(IJ);
    }
  }
  MPI_Finalize();
  return 0;
}
