#include "mhbs/coupling/coupler.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <fmt/format.h>

#include "mhbs/core/error.hpp"
#include "mhbs/core/simd.hpp"
#include "mhbs/models/porosity.hpp"

namespace mhbs::coupling {

Coupler::Coupler(fluid::FluidModel& model, dem::DemSystem& dem, const models::DragLaw& drag,
                 const CouplingSettings& s)
    : model_(model), dem_(dem), drag_(drag), settings_(s) {
  if (s.dem_substeps < 0) throw ConfigError("coupling.dem_substeps must be >= 1 (or 0 = automatic)");
  dem_.external = this;
}

void Coupler::map(double dt_predict, const fluid::Grid& g) {
  if (settings_.cic) map_particles_cic(dem_.particles, g, dt_predict, cells_);
  else map_particles(dem_.particles, g, dt_predict, cells_, settings_.smoothing_radius);
}

fluid::GridBox Coupler::wall_box(double dt_ahead) const {
  const auto& w = dem_.walls;
  const auto& b = dem_.box;
  const auto& L = w[static_cast<size_t>(b[0])];
  const auto& R = w[static_cast<size_t>(b[1])];
  const auto& B = w[static_cast<size_t>(b[2])];
  const auto& T = w[static_cast<size_t>(b[3])];
  fluid::GridBox g;
  g.x0 = L.x0 + dt_ahead * L.vx;
  g.y0 = B.y0 + dt_ahead * B.vy;
  g.lx = (R.x0 + dt_ahead * R.vx) - g.x0;
  g.ly = (T.y0 + dt_ahead * T.vy) - g.y0;
  return g;
}

void Coupler::warn_porosity_floor() {
  // Overlapping or crowded grains can fill a cell; the fluid model clamps n at the floor
  // (fluid.porosity_floor) so 1/n stays finite. Say so once, with the worst cell.
  if (floor_warned_) return;
  const double floor = model_.params().porosity_floor;
  size_t worst = 0, below = 0;
  for (size_t c = 0; c < cells_.porosity.size(); ++c) {
    if (cells_.porosity[c] < floor) ++below;
    if (cells_.porosity[c] < cells_.porosity[worst]) worst = c;
  }
  if (!below) return;
  floor_warned_ = true;
  const auto& g = model_.grid();
  log::warn(fmt::format("coupling: void fraction {:.4g} in cell ({}, {}) at t = {:.6g} s is below fluid.porosity_floor = {:.3g} "
                   "({} cells): clamped to the floor (warned once)",
                   cells_.porosity[worst], static_cast<int>(worst) % g.nx, static_cast<int>(worst) / g.nx, dem_.time,
                   floor, below));
}

void Coupler::initialize_solid(bool warn) {
  map(0.0, model_.grid());
  if (warn) warn_porosity_floor();
  auto& sf = model_.solid();
  sf.n_start = cells_.porosity;
  sf.n_end = cells_.porosity;
  sf.vx = cells_.vx;
  sf.vy = cells_.vy;
  sf.diameter = cells_.diameter;
  sf.t_start = sf.t_end = dem_.time;
}

void Coupler::start_fluid(const fluid::IntegratorSettings& is, double t0,
                          const std::vector<double>& y0) {
  integ_ = fluid::make_fluid_integrator(is, model_, t0, y0);
  model_.evaluate(t0, integ_->state());
  interpolate_to_particles();
  if (coef_.size() != dem_.particles.size() && model_.solid().face_solid[0].empty()) {
    // Forces before the first step; the face porosities follow the grains' solid share.
    // (A restart restores the shares of the interval it stopped in: U = J / m_f as before.)
    build_exchange(model_.grid());
    model_.evaluate(t0, integ_->state());
    interpolate_to_particles();
  }
  if (settings_.dem_substeps == 0) {
    // Automatic: the largest interval that keeps omega_f * fluid dt below auto_stability (0.5 by
    // default: the undrained CU test's grains gain energy without bound from about 0.7).
    const double w = grain_fluid_frequency();
    settings_.dem_substeps =
        static_cast<int>(std::clamp(std::floor(settings_.auto_stability / (w * dem_.dt)), 1.0, 100.0));
    log::info(fmt::format("coupling: dem_substeps = auto -> {} (omega_f = {:.3g} rad/s, DEM dt = {:.3g} s)",
                     settings_.dem_substeps, w, dem_.dt));
  }
}

void Coupler::step() {
  const double t0 = dem_.time;
  const double dtf = fluid_dt();
  const double t1 = t0 + dtf;
  // 1. Map: porosity ramps from the last interval's end value to the predicted one.
  timers.coupling.start();
  auto& sf = model_.solid();
  if (follow_walls_) model_.set_motion(wall_box(0.0), t0, wall_box(dtf), t1);
  const fluid::Grid g1 = model_.grid_at(t1);
  map(settings_.predict_porosity ? dtf : 0.0, g1);
  sf.n_start = sf.n_end;
  sf.n_end = cells_.porosity;
  warn_porosity_floor();
  // A cell the grains are leaving still has solid while n ramps up: keep its last
  // particle velocity and diameter until the ramp ends.
  for (size_t c = 0; c < sf.n_end.size(); ++c) {
    if (cells_.porosity[c] >= 1.0 && sf.n_start[c] < 1.0) continue;
    sf.vx[c] = cells_.vx[c];
    sf.vy[c] = cells_.vy[c];
    sf.diameter[c] = cells_.diameter[c];
  }
  sf.t_start = t0;
  sf.t_end = t1;
  build_exchange(g1);  // the grains' drag coefficients at t0, on the faces of the t1 grid
  u0x_ = model_.ufx;    // U_f(t0), from the last evaluation (the previous interval's end or the start)
  u0y_ = model_.ufy;
  timers.coupling.stop();
  // 2. Fluid over [t0, t1] with particle fields frozen.
  timers.fluid.start();
  integ_->advance(t1);
  timers.fluid.stop();
  // 3. Fluid fields at t1, interpolated to the particles.
  timers.coupling.start();
  model_.evaluate(t1, integ_->state());
  interpolate_to_particles();
  measure_exchange();
  timers.coupling.stop();
  // 4. DEM substeps.
  timers.dem.start();
  calls_.clear();
  in_substeps_ = true;
  dem_.refresh_external_forces();
  dem_.advance(settings_.dem_substeps);
  in_substeps_ = false;
  dem_.check_finite();
  dem_.check_contained();
  timers.dem.stop();
  timers.coupling.start();
  measure_impulse(dtf);
  timers.coupling.stop();
}

namespace {
// The porosity a grain's drag and frequency see stays below 1, so 1/(1 - n) is finite.
constexpr double kBelowOne = 1.0 - 1e-9;
using detail::Lattice;

// Bilinear weights of every grain on a lattice of `nodes` nodes at origin + k h, clamped at the
// ends: the lower node k0 and the weight w of k0 + 1 (a NaN position takes node 0). Branch-free,
// and restrict lets the loop vectorize.
__attribute__((always_inline)) inline void axis_weights_body(size_t n, const double* __restrict s, double origin,
                                                             double h, int nodes, int* __restrict k0,
                                                             double* __restrict w) {
  if (nodes <= 1) {
    std::fill(k0, k0 + n, 0);
    std::fill(w, w + n, 0.0);
    return;
  }
  const double last = nodes - 1;
  for (size_t k = 0; k < n; ++k) clamped_node((s[k] - origin) / h, last, k0[k], w[k]);
}
// Whether (s - origin)/h - 0.5 lies strictly between the first and last of `cells` centres.
__attribute__((always_inline)) inline void between_centres_body(size_t n, const double* __restrict s, double origin,
                                                                double h, int cells, int* __restrict free) {
  if (cells <= 1) {
    std::fill(free, free + n, 0);
    return;
  }
  const double last = cells - 1;
  for (size_t k = 0; k < n; ++k) {
    const double f = (s[k] - origin) / h - 0.5;
    free[k] = (f > 0) & (f < last);
  }
}
MHBS_ISA_DISPATCH(void, axis_weights,
                  (size_t n, const double* __restrict s, double origin, double h, int nodes, int* __restrict k0,
                   double* __restrict w),
                  (n, s, origin, h, nodes, k0, w))
MHBS_ISA_DISPATCH(void, between_centres,
                  (size_t n, const double* __restrict s, double origin, double h, int cells, int* __restrict free),
                  (n, s, origin, h, cells, free))
// Grain k's lattice on axes a (nodes na) and b (nodes nb).
inline Lattice lattice(const detail::Axis& a, int na, const detail::Axis& b, int nb, size_t k) {
  const int i0 = a.k0[k], j0 = b.k0[k];
  return Lattice{i0, std::min(i0 + 1, na - 1), j0, std::min(j0 + 1, nb - 1), a.w[k], b.w[k]};
}
// The x-face, y-face and cell lattices of grain k (the x-faces' y axis is the cells' y axis,
// the y-faces' x axis the cells' x axis).
inline Lattice face_x_lattice(const detail::GrainAxes& A, const fluid::Grid& g, size_t k) {
  return lattice(A.xf, g.nx + 1, A.yc, g.ny, k);
}
inline Lattice face_y_lattice(const detail::GrainAxes& A, const fluid::Grid& g, size_t k) {
  return lattice(A.xc, g.nx, A.yf, g.ny + 1, k);
}
inline Lattice cell_lattice(const detail::GrainAxes& A, const fluid::Grid& g, size_t k) {
  return lattice(A.xc, g.nx, A.yc, g.ny, k);
}

// U, n, rho_f and grad P at every grain (interpolate_to_particles), one grain per vector lane:
// the node indices are clamped as in lattice(), so every load is inside its array, and each
// value is the scalar expression (bilinear()), so the bits do not depend on the lane width.
// Axes: x-faces (xf, yc), y-faces (xc, yf), cells (xc, yc).
struct FieldsAtGrains {
  const double *ufx, *ufy, *n, *rho, *gpx, *gpy;
};
struct GrainFields {
  double *ux, *uy, *n, *rho, *gpx, *gpy, *px, *py;
};
template <bool Cic>
__attribute__((always_inline)) inline void interpolate_loop(
    size_t m, const int* __restrict xf0, const double* __restrict xfw, const int* __restrict xc0,
    const double* __restrict xcw, const int* __restrict yf0, const double* __restrict yfw, const int* __restrict yc0,
    const double* __restrict ycw, const int* __restrict freex, const int* __restrict freey, int nx, int ny,
    const double* __restrict ufx, const double* __restrict ufy, const double* __restrict nc,
    const double* __restrict rho, const double* __restrict gpx, const double* __restrict gpy,
    const double* __restrict V, double* __restrict oux, double* __restrict ouy, double* __restrict on,
    double* __restrict orho, double* __restrict ogx, double* __restrict ogy, double* __restrict opx,
    double* __restrict opy) {
  const int sx = nx + 1;  // x-face row length (Grid::fx); y-faces and cells: nx
  for (size_t k = 0; k < m; ++k) {
    const int xi0 = xf0[k], xi1 = std::min(xi0 + 1, nx), ci0 = xc0[k], ci1 = std::min(ci0 + 1, nx - 1);
    const int yj0 = yf0[k], yj1 = std::min(yj0 + 1, ny), cj0 = yc0[k], cj1 = std::min(cj0 + 1, ny - 1);
    const double wxf = xfw[k], wxc = xcw[k], wyf = yfw[k], wyc = ycw[k];
    const int a00 = xi0 + sx * cj0, a10 = xi1 + sx * cj0, a01 = xi0 + sx * cj1, a11 = xi1 + sx * cj1;
    const int b00 = ci0 + nx * yj0, b10 = ci1 + nx * yj0, b01 = ci0 + nx * yj1, b11 = ci1 + nx * yj1;
    const int c00 = ci0 + nx * cj0, c10 = ci1 + nx * cj0, c01 = ci0 + nx * cj1, c11 = ci1 + nx * cj1;
    oux[k] = detail::bilinear(wxf, wyc, ufx[a00], ufx[a10], ufx[a01], ufx[a11]);
    ouy[k] = detail::bilinear(wxc, wyf, ufy[b00], ufy[b10], ufy[b01], ufy[b11]);
    on[k] = detail::bilinear(wxc, wyc, nc[c00], nc[c10], nc[c01], nc[c11]);
    orho[k] = detail::bilinear(wxc, wyc, rho[c00], rho[c10], rho[c01], rho[c11]);
    double gx, gy;
    if constexpr (Cic) {
      // the face between the bracketing centres, weighted along it (interpolate_to_particles)
      const double fx = (1 - wyc) * gpx[ci1 + sx * cj0] + wyc * gpx[ci1 + sx * cj1];
      const double fy = (1 - wxc) * gpy[ci0 + nx * cj1] + wxc * gpy[ci1 + nx * cj1];
      gx = freex[k] ? fx : 0.0;
      gy = freey[k] ? fy : 0.0;
    } else {
      gx = detail::bilinear(wxf, wyc, gpx[a00], gpx[a10], gpx[a01], gpx[a11]);
      gy = detail::bilinear(wxc, wyf, gpy[b00], gpy[b10], gpy[b01], gpy[b11]);
    }
    ogx[k] = gx;
    ogy[k] = gy;
    opx[k] = -V[k] * gx;  // -V_p grad P [N]
    opy[k] = -V[k] * gy;
  }
}
__attribute__((always_inline)) inline void interpolate_grains_body(size_t m, const detail::GrainAxes* A, int nx,
                                                                   int ny, bool cic, FieldsAtGrains f,
                                                                   const double* V, GrainFields o) {
#define MHBS_INTERPOLATE_ARGS                                                                                  \
  m, A->xf.k0.data(), A->xf.w.data(), A->xc.k0.data(), A->xc.w.data(), A->yf.k0.data(), A->yf.w.data(),           \
      A->yc.k0.data(), A->yc.w.data(), A->free_x.data(), A->free_y.data(), nx, ny, f.ufx, f.ufy, f.n, f.rho, f.gpx, \
      f.gpy, V, o.ux, o.uy, o.n, o.rho, o.gpx, o.gpy, o.px, o.py
  if (cic) interpolate_loop<true>(MHBS_INTERPOLATE_ARGS);
  else interpolate_loop<false>(MHBS_INTERPOLATE_ARGS);
#undef MHBS_INTERPOLATE_ARGS
}
MHBS_ISA_DISPATCH(void, interpolate_grains,
                  (size_t m, const detail::GrainAxes* A, int nx, int ny, bool cic, FieldsAtGrains f, const double* V,
                   GrainFields o),
                  (m, A, nx, ny, cic, f, V, o))

bool same_grid(const fluid::Grid& a, const fluid::Grid& b) {
  return a.nx == b.nx && a.ny == b.ny && a.x0 == b.x0 && a.y0 == b.y0 && a.dx == b.dx && a.dy == b.dy;
}
}  // namespace

void Coupler::compute_axes(const fluid::Grid& g) {
  const auto& p = dem_.particles;
  const size_t n = p.size();
  for (auto* a : {&ax_.xf, &ax_.xc, &ax_.yf, &ax_.yc}) {
    a->k0.resize(n);
    a->w.resize(n);
  }
  ax_.free_x.resize(n);
  ax_.free_y.resize(n);
  axis_weights(n, p.x.data(), g.x0, g.dx, g.nx + 1, ax_.xf.k0.data(), ax_.xf.w.data());
  axis_weights(n, p.x.data(), g.x0 + 0.5 * g.dx, g.dx, g.nx, ax_.xc.k0.data(), ax_.xc.w.data());
  axis_weights(n, p.y.data(), g.y0, g.dy, g.ny + 1, ax_.yf.k0.data(), ax_.yf.w.data());
  axis_weights(n, p.y.data(), g.y0 + 0.5 * g.dy, g.dy, g.ny, ax_.yc.k0.data(), ax_.yc.w.data());
  between_centres(n, p.x.data(), g.x0, g.dx, g.nx, ax_.free_x.data());
  between_centres(n, p.y.data(), g.y0, g.dy, g.ny, ax_.free_y.data());
  lat_grid_ = g;
}

void Coupler::interpolate_to_particles() {
  const auto& g = model_.grid();
  const auto& p = dem_.particles;
  const size_t n = p.size();
  for (auto* v : {&at.ux, &at.uy, &at.gpx, &at.gpy, &at.n, &at.rho}) v->resize(n);
  drag_x.assign(n, 0.0);
  drag_y.assign(n, 0.0);
  pgrad_x.resize(n);
  pgrad_y.resize(n);
  // the lattices build_exchange computed this interval, if the grains and the grid are the same
  if (!(lat_valid_ && ax_.size() == n && same_grid(lat_grid_, g))) compute_axes(g);
  lat_valid_ = false;
  // x-faces: nodes (x0 + i dx, yc(j)); y-faces: (xc(i), y0 + j dy); cells: (xc, yc).
  // deposit_solid gives each face the solid share these weights take, so the grains'
  // V_p gradP and the water's -n_f gradP add up to -gradP exactly.
  // Cloud-in-cell: the gradient of the bilinear interpolant of the cell pressures, the exact
  // derivative of the fluid energy with respect to the grain position, so the grain-pore-water
  // exchange is conservative (a bilinear interpolation of the face gradients is not: the
  // 6000-disk CU test blew up at 14 % strain). -V_p grad P [N] is frozen over the interval.
  interpolate_grains(n, &ax_, g.nx, g.ny, settings_.cic,
                     {model_.ufx.data(), model_.ufy.data(), model_.n.data(), model_.rho.data(), model_.gpx.data(),
                      model_.gpy.data()},
                     p.volume.data(),
                     {at.ux.data(), at.uy.data(), at.n.data(), at.rho.data(), at.gpx.data(), at.gpy.data(),
                      pgrad_x.data(), pgrad_y.data()});
  if (on_fluid_update) on_fluid_update();
}

namespace {
// A grain's four lattice corners (i0,j0), (i1,j0), (i0,j1), (i1,j1) as one value: GCC's
// vector extension, lane-wise IEEE arithmetic (the scalar products and sums, bit for bit).
typedef double Corners __attribute__((vector_size(32)));
typedef double CornerPair __attribute__((vector_size(16)));  // two corners (cloud-in-cell solid)

// Sums onto the four corner faces of A arrays kept in registers while successive grains
// deposit on the same faces (most do: a lattice spans a cell of ~8 grain diameters), stored
// when the faces change: the same additions in the same order as adding to memory, without each
// face's chain of store-to-load forwarding. The N corners are f[0] + off[q]; on a grid one
// cell wide some coincide (clamped), and every grain adds to memory at once (`distinct` false).
template <int A, int N, class Vec>
struct FaceRun {
  std::array<double*, A> arr;
  std::array<int, N> off;
  bool distinct;
  int base = -1;
  Vec s[A];
  __attribute__((always_inline)) void flush() {
    if (base < 0) return;
    for (int a = 0; a < A; ++a)
      for (int q = 0; q < N; ++q) arr[a][base + off[q]] = s[a][q];
    base = -1;
  }
  // f: the corner faces (f[q] = f[0] + off[q] when distinct); v: each array's terms
  __attribute__((always_inline)) void add(const int (&f)[N], const Vec (&v)[A]) {
    if (!distinct) {
      for (int q = 0; q < N; ++q)
        for (int a = 0; a < A; ++a) arr[a][f[q]] += v[a][q];
      return;
    }
    if (f[0] != base) {
      flush();
      base = f[0];
      for (int a = 0; a < A; ++a)
        for (int q = 0; q < N; ++q) s[a][q] = arr[a][base + off[q]];
    }
    for (int a = 0; a < A; ++a) s[a] += v[a];
  }
};

// The grains' exchange coefficients c w and c v w on the face lattices (the weights that
// interpolate U to them: equal and opposite), and the solid share of the faces: V_p spread
// with the weights that interpolate_to_particles gives each face's pressure gradient (so
// sum_f S_f gradP_f = sum_i V_p gradP(x_i)). In grain order, corners in lattice order.
template <bool Cic>
__attribute__((always_inline)) inline void deposit_grains(const fluid::Grid& g, const detail::GrainAxes& A,
                                                          const double* coef, const double* vx, const double* vy,
                                                          const double* V, fluid::SolidFields& sf) {
  // nx, ny >= 2: no corner is clamped onto another, and f[q] = f[0] + off[q]
  const bool distinct = g.nx >= 2 && g.ny >= 2;
  auto ifx = [&](int i, int j) { return g.fx(i, j); };
  auto ify = [&](int i, int j) { return g.fy(i, j); };
  // corner faces and bilinear weights w_q = (1 - wx or wx) (1 - wy or wy), as Lattice does
  auto corners = [](const Lattice& L, auto idx, int (&f)[4], Corners& w) {
    f[0] = idx(L.i0, L.j0), f[1] = idx(L.i1, L.j0), f[2] = idx(L.i0, L.j1), f[3] = idx(L.i1, L.j1);
    const Corners ax = {1 - L.wx, L.wx, 1 - L.wx, L.wx}, ay = {1 - L.wy, 1 - L.wy, L.wy, L.wy};
    w = ax * ay;
  };
  // Exact mapping: the solid share on the face lattices too. A wall face keeps its share: it has
  // no momentum equation, so the wall carries that band's reaction (as for the drag); moved onto
  // the interior neighbour it overfilled that face (S_f > V_f next to the base of a column).
  constexpr int NA = Cic ? 2 : 3;
  FaceRun<NA, 4, Corners> xr{}, yr{};
  if constexpr (Cic) {
    xr.arr = {sf.drag_c[0].data(), sf.drag_d[0].data()};
    yr.arr = {sf.drag_c[1].data(), sf.drag_d[1].data()};
  } else {
    xr.arr = {sf.drag_c[0].data(), sf.drag_d[0].data(), sf.face_solid[0].data()};
    yr.arr = {sf.drag_c[1].data(), sf.drag_d[1].data(), sf.face_solid[1].data()};
  }
  xr.off = {0, 1, g.nx + 1, g.nx + 2};
  yr.off = {0, 1, g.nx, g.nx + 1};
  // Cloud-in-cell: the x-faces (i1, j0), (i1, j1) and the y-faces (i0, j1), (i1, j1) of the cell
  // lattice, weighted along the face; nothing outside the first and last centres, where the
  // force is zero. A band with more solid than its face volume (cells smaller than a grain) is
  // floored: reported.
  FaceRun<1, 2, CornerPair> sxr{}, syr{};
  sxr.arr = {sf.face_solid[0].data()};
  syr.arr = {sf.face_solid[1].data()};
  sxr.off = {0, g.nx + 1};
  syr.off = {0, 1};
  xr.distinct = yr.distinct = sxr.distinct = syr.distinct = distinct;
  const size_t n = A.size();
  for (size_t k = 0; k < n; ++k) {
    const double c = coef[k];
    int f[4];
    Corners w, v[NA];
    corners(face_x_lattice(A, g, k), ifx, f, w);
    v[0] = w * c;
    v[1] = w * (c * vx[k]);
    if constexpr (!Cic) v[2] = w * V[k];
    xr.add(f, v);
    corners(face_y_lattice(A, g, k), ify, f, w);
    v[0] = w * c;
    v[1] = w * (c * vy[k]);
    if constexpr (!Cic) v[2] = w * V[k];
    yr.add(f, v);
    if constexpr (Cic) {
      const Lattice lc = cell_lattice(A, g, k);
      if (A.free_x[k]) {
        const int fs[2] = {ifx(lc.i1, lc.j0), ifx(lc.i1, lc.j1)};
        sxr.add(fs, {CornerPair{(1 - lc.wy) * V[k], lc.wy * V[k]}});
      }
      if (A.free_y[k]) {
        const int fs[2] = {ify(lc.i0, lc.j1), ify(lc.i1, lc.j1)};
        syr.add(fs, {CornerPair{(1 - lc.wx) * V[k], lc.wx * V[k]}});
      }
    }
  }
  xr.flush();
  yr.flush();
  sxr.flush();
  syr.flush();
}
// Built for each instruction set: scalar code, but AVX-512 has 32 registers for the runs' sums.
__attribute__((always_inline)) inline void deposits_body(const fluid::Grid* g, const detail::GrainAxes* A, bool cic,
                                                         const double* coef, const double* vx, const double* vy,
                                                         const double* V, fluid::SolidFields* sf) {
  if (cic) deposit_grains<true>(*g, *A, coef, vx, vy, V, *sf);
  else deposit_grains<false>(*g, *A, coef, vx, vy, V, *sf);
}
MHBS_ISA_DISPATCH(void, deposits,
                  (const fluid::Grid* g, const detail::GrainAxes* A, bool cic, const double* coef, const double* vx,
                   const double* vy, const double* V, fluid::SolidFields* sf),
                  (g, A, cic, coef, vx, vy, V, sf))

// The drag law's inputs per grain: |U - v| [m/s], d = 2 r [m], n below 1; restrict lets the
// loop vectorize (each grain's arithmetic is unchanged).
__attribute__((always_inline)) inline void drag_inputs_body(size_t n, const double* __restrict ux,
                                                            const double* __restrict uy, const double* __restrict vx,
                                                            const double* __restrict vy, const double* __restrict r,
                                                            const double* __restrict nf, double* __restrict slip,
                                                            double* __restrict d, double* __restrict nd) {
  for (size_t k = 0; k < n; ++k) {
    const double sx = ux[k] - vx[k], sy = uy[k] - vy[k];
    slip[k] = std::sqrt(sx * sx + sy * sy);
    d[k] = 2.0 * r[k];
    nd[k] = std::min(nf[k], kBelowOne);
  }
}
// c_i = beta V_p / (1 - n) [kg/s]: the 2D solid fraction, so the sum over a cell is beta V_cell.
__attribute__((always_inline)) inline void grain_coefficients_body(size_t n, const double* __restrict V,
                                                                   const double* __restrict nf, double* __restrict c) {
  for (size_t k = 0; k < n; ++k) c[k] = c[k] * V[k] / (1.0 - std::min(nf[k], kBelowOne));
}
MHBS_ISA_DISPATCH(void, drag_inputs,
                  (size_t n, const double* __restrict ux, const double* __restrict uy, const double* __restrict vx,
                   const double* __restrict vy, const double* __restrict r, const double* __restrict nf,
                   double* __restrict slip, double* __restrict d, double* __restrict nd),
                  (n, ux, uy, vx, vy, r, nf, slip, d, nd))
MHBS_ISA_DISPATCH(void, grain_coefficients,
                  (size_t n, const double* __restrict V, const double* __restrict nf, double* __restrict c),
                  (n, V, nf, c))
}  // namespace

void Coupler::build_exchange(const fluid::Grid& g) {
  const auto& p = dem_.particles;
  const size_t n = p.size();
  const double mu = model_.params().viscosity;
  coef_.resize(n);
  v0x_ = p.vx;
  v0y_ = p.vy;
  auto& sf = model_.solid();
  sf.drag_c[0].assign(static_cast<size_t>(g.nfx()), 0.0);
  sf.drag_d[0].assign(static_cast<size_t>(g.nfx()), 0.0);
  sf.drag_c[1].assign(static_cast<size_t>(g.nfy()), 0.0);
  sf.drag_d[1].assign(static_cast<size_t>(g.nfy()), 0.0);
  sf.face_solid[0].assign(static_cast<size_t>(g.nfx()), 0.0);
  sf.face_solid[1].assign(static_cast<size_t>(g.nfy()), 0.0);
  // Three passes, each over all grains: the drag inputs and c_i, then the lattices (both free
  // of cross-grain dependences, so successive grains' divisions and square roots overlap), then
  // the deposits, in grain order as before (the same sums, bit for bit).
  nd_.resize(n);
  d_.resize(n);
  slip_.resize(n);
  drag_inputs(n, at.ux.data(), at.uy.data(), p.vx.data(), p.vy.data(), p.r.data(), at.n.data(), slip_.data(),
              d_.data(), nd_.data());
  if (settings_.xu_yu)
    for (size_t k = 0; k < n; ++k) nd_[k] = models::xu_yu_porosity(nd_[k]);
  drag_.beta_all(n, nd_.data(), d_.data(), at.rho.data(), mu, slip_.data(), coef_.data());
  grain_coefficients(n, p.volume.data(), at.n.data(), coef_.data());
  compute_axes(g);
  deposits(&g, &ax_, settings_.cic, coef_.data(), p.vx.data(), p.vy.data(), p.volume.data(), &sf);
  lat_valid_ = true;
}

namespace {
// The grains' drag summed in grain order: sum c (u - v) and sum |c (u - v)| [N].
__attribute__((always_inline)) inline void drag_sums_body(size_t n, const double* __restrict c,
                                                          const double* __restrict ux, const double* __restrict uy,
                                                          const double* __restrict vx, const double* __restrict vy,
                                                          double& gx_out, double& gy_out, double& ga_out) {
  double gx = gx_out, gy = gy_out, ga = ga_out;  // in registers: the references could alias the arrays
  for (size_t k = 0; k < n; ++k) {
    const double dx = c[k] * (ux[k] - vx[k]), dy = c[k] * (uy[k] - vy[k]);
    gx += dx;
    gy += dy;
    ga += std::sqrt(dx * dx + dy * dy);  // not hypot: per grain per interval, and a norm of N-sized forces cannot overflow
  }
  gx_out = gx;
  gy_out = gy;
  ga_out = ga;
}
MHBS_ISA_DISPATCH(void, drag_sums,
                  (size_t n, const double* __restrict c, const double* __restrict ux, const double* __restrict uy,
                   const double* __restrict vx, const double* __restrict vy, double& gx, double& gy, double& ga),
                  (n, c, ux, uy, vx, vy, gx, gy, ga))
}  // namespace

void Coupler::measure_exchange() {
  // At this interval's state (U at its end, the grains where the fluid saw them): the
  // grains' drag plus the fluid's reaction, over all faces (a no-flux wall face's share is
  // carried by the wall, its fluid velocity being the wall's).
  const auto& sf = model_.solid();
  double gx = 0, gy = 0, ga = 0, fx = 0, fy = 0;
  drag_sums(coef_.size(), coef_.data(), at.ux.data(), at.uy.data(), v0x_.data(), v0y_.data(), gx, gy, ga);
  for (size_t f = 0; f < sf.drag_c[0].size(); ++f) fx -= sf.drag_c[0][f] * model_.ufx[f] - sf.drag_d[0][f];
  for (size_t f = 0; f < sf.drag_c[1].size(); ++f) fy -= sf.drag_c[1][f] * model_.ufy[f] - sf.drag_d[1][f];
  exch_diff_ += std::hypot(gx + fx, gy + fy);
  exch_abs_ += ga;
  exch_last_abs_ = ga;
  // Pressure: the grains' sum V_p gradP(x_i) against the solid share the fluid leaves,
  // sum_f S_f gradP_f (Model A: the two add up to the whole -grad P), wall faces included
  // (the wall's share, as for the drag).
  double px = 0, py = 0, pa = 0, sx = 0, sy = 0;
  const auto& p = dem_.particles;
  for (size_t k = 0; k < at.gpx.size(); ++k) {
    px += p.volume[k] * at.gpx[k];
    py += p.volume[k] * at.gpy[k];
    pa += p.volume[k] * std::sqrt(at.gpx[k] * at.gpx[k] + at.gpy[k] * at.gpy[k]);
  }
  const auto& g = model_.grid();
  for (int D = 0; D < 2; ++D) {
    const int na = D == 0 ? g.nx : g.ny, nb = D == 0 ? g.ny : g.nx;
    const auto& gp = D == 0 ? model_.gpx : model_.gpy;
    for (int b = 0; b < nb; ++b)
      for (int a = 0; a <= na; ++a) {
        const auto f = static_cast<size_t>(D == 0 ? g.fx(a, b) : g.fy(b, a));
        (D == 0 ? sx : sy) += (1.0 - model_.face_porosity(D)[f]) * model_.face_volume(D, a) * gp[f];
      }
  }
  pres_diff_ += std::hypot(px - sx, py - sy);
  pres_abs_ += pa;
  if (!pres_warned_ && std::hypot(px - sx, py - sy) > 1e-9 * pa) {
    pres_warned_ = true;
    log::warn(fmt::format("coupling: the grains' pressure force and the solid share of the faces differ by {:.3g} of it at "
                          "t = {:.6g} s: some faces hold more solid than volume (floored at fluid.porosity_floor; "
                          "cloud-in-cell on cells smaller than ~2 grain diameters): coarser cells or "
                          "coupling.void_fraction = \"exact\"", std::hypot(px - sx, py - sy) / pa, dem_.time));
  }
}

namespace {
// F_drag = c (u_f - v_p) [N] (model.md §4), plus the frozen -V_p grad P and the boundary
// share bx, by (null when there is none); restrict lets the loop vectorize.
void fluid_forces(size_t n, const double* __restrict coef, const double* __restrict ux, const double* __restrict uy,
                  const double* __restrict vx, const double* __restrict vy, const double* __restrict gx,
                  const double* __restrict gy, const double* __restrict bx, const double* __restrict by,
                  double* __restrict dx, double* __restrict dy, double* __restrict ffx, double* __restrict ffy,
                  double* __restrict fx, double* __restrict fy) {
  for (size_t k = 0; k < n; ++k) {
    dx[k] = coef[k] * (ux[k] - vx[k]);
    dy[k] = coef[k] * (uy[k] - vy[k]);
    double sx = dx[k] + gx[k], sy = dy[k] + gy[k];
    if (bx) {
      sx += bx[k];
      sy += by[k];
    }
    ffx[k] = sx;
    ffy[k] = sy;
    fx[k] += sx;
    fy[k] += sy;
  }
}
}  // namespace

void Coupler::add_forces(dem::Particles& p, double) {
  const bool b = !boundary_fx.empty();
  fluid_forces(p.size(), coef_.data(), at.ux.data(), at.uy.data(), p.vx.data(), p.vy.data(), pgrad_x.data(),
               pgrad_y.data(), b ? boundary_fx.data() : nullptr, b ? boundary_fy.data() : nullptr, drag_x.data(),
               drag_y.data(), p.ffx.data(), p.ffy.data(), p.fx.data(), p.fy.data());
  if (!in_substeps_ || v0x_.size() != p.size()) return;
  double sx = 0, sy = 0, sb = 0;  // in grain order: the same sums at any thread count
  for (size_t k = 0; k < p.size(); ++k) {
    sx += drag_x[k];
    sy += drag_y[k];
    sb += coef_[k] * (std::abs(p.vx[k] - v0x_[k]) + std::abs(p.vy[k] - v0y_[k]));
  }
  calls_.push_back({sx, sy, sb});
}

// Highest frequency of the grains on the pore water (undrained): the water's stiffness K/n
// against the grains' inertia gives a wave speed c_u = sqrt((1-n)/n K / rho_p), and the
// shortest porosity wavelength the mapping resolves is about 2 l (l = cell size for
// cloud-in-cell, else the grain or smoothing diameter, if smaller), so omega = 2 c_u / l.
// The operator split (pressure frozen over a fluid step) is stable, measured on the 6000-disk CU
// test, for omega dt_f <= 0.59 and grows slowly from 0.71 (the estimate misses the fastest mode
// by about 2x); it blows up within a few intervals above 2.
double Coupler::grain_fluid_frequency() const {
  const auto& g = model_.grid();
  const auto& p = dem_.particles;
  double wmax = 0;
  const double K = model_.eos().bulk_modulus(model_.P.empty() ? model_.eos().P0() : model_.P[0]);
  for (size_t k = 0; k < p.size(); ++k) {
    const double n = std::clamp(at.n.empty() ? 1.0 : at.n[k], model_.params().porosity_floor, kBelowOne);
    double ell = std::min(g.dx, g.dy);
    if (!settings_.cic) ell = std::min(ell, 2.0 * std::max(p.r[k], settings_.smoothing_radius));
    const double rho_p = p.mass[k] / p.volume[k];
    const double cu = std::sqrt((1.0 - n) / n * K / rho_p);
    wmax = std::max(wmax, 2.0 * cu / ell);
  }
  return wmax;
}

void Coupler::report_rules_of_thumb() const {
  const auto& g = model_.grid();
  const auto& p = dem_.particles;
  if (p.size() == 0) return;
  double dmax = 0, tau_min = 1e300;
  const double mu = model_.params().viscosity;
  for (size_t k = 0; k < p.size(); ++k) {
    const double d = 2 * p.r[k];
    dmax = std::max(dmax, d);
    const double n2 = std::min(at.n.empty() ? 1.0 : at.n[k], kBelowOne);
    const double rho = at.rho.empty() ? model_.eos().rho0() : at.rho[k];
    // Viscous-limit relaxation time m / (beta V_p/(1-n)) at zero slip.
    const double c = drag_.beta(settings_.xu_yu ? models::xu_yu_porosity(n2) : n2, d, rho, mu, 0.0) / (1 - n2);
    tau_min = std::min(tau_min, p.mass[k] / (c * p.volume[k]));
  }
  const double dtc = dem_.critical_timestep();
  log::info(fmt::format("coupling: DEM dt = {:.3g} s ({:.3g} of the critical {:.3g} s), fluid dt = {} x DEM dt = {:.3g} s",
                   dem_.dt, dem_.dt / dtc, dtc, settings_.dem_substeps, fluid_dt()));
  const double cell_over_d = std::min(g.dx, g.dy) / dmax;
  const double ppc = static_cast<double>(p.size()) / g.ncells();
  log::info(fmt::format("coupling: cell size / particle diameter = {:.3g}, particles per cell = {:.3g}, "
                   "fluid dt / particle relaxation time = {:.3g} (tau_p = {:.3g} s)",
                   cell_over_d, ppc, fluid_dt() / tau_min, tau_min));
  if (cell_over_d < 3.0) log::warn("coupling: cells are smaller than 3 particle diameters (averaging unreliable)");
  if (fluid_dt() / tau_min > 0.005)
    log::warn(fmt::format("coupling: fluid dt / particle relaxation time = {:.3g} exceeds 0.005 "
                     "(reduce coupling.dem_substeps)", fluid_dt() / tau_min));
  if (dem_.dt * 2.0 / tau_min > 1.0)
    log::warn("coupling: explicit drag is unstable with this DEM time step (dt > tau_p / 2)");
  const double w = grain_fluid_frequency();
  log::info(fmt::format("coupling: grain-pore-water stiffness: omega_f * fluid dt = {:.3g} (omega_f = {:.3g} rad/s; "
                   "the explicit coupling blows up near 2; undrained, the grains gain energy slowly from about 0.7)", w * fluid_dt(), w));

  if (w * fluid_dt() > 2.0)
    log::warn("coupling: omega_f * fluid dt > 2: the pore-pressure response to grain motion will likely "
              "blow up; lower coupling.dem_substeps or raise coupling.smoothing_radius");
}

void Coupler::measure_impulse(double dtf) {
  // Velocity Verlet kicks with F(t0) for h = dt/2, F(t1..t_{N-1}) for dt, F(t_N) for h: N + 1
  // evaluations (another count means forces were recomputed mid-interval: not measured).
  const size_t N = static_cast<size_t>(settings_.dem_substeps);
  if (calls_.size() != N + 1 || u0x_.size() != model_.ufx.size() || u0y_.size() != model_.ufy.size()) {
    if (!imp_warned_) {
      imp_warned_ = true;
      log::warn(fmt::format("coupling: {} force evaluations in an interval of {} DEM steps at t = {:.6g} s: the "
                            "exchanged impulse is not measured for such intervals (warned once)",
                            calls_.size(), N, dem_.time));
    }
    return;
  }
  const double dt = dem_.dt;
  double gx = 0, gy = 0, bound = 0;
  for (size_t k = 0; k < calls_.size(); ++k) {
    const double w = (k == 0 || k == N) ? 0.5 * dt : dt;
    gx += w * calls_[k][0];
    gy += w * calls_[k][1];
    bound += w * calls_[k][2];
  }
  // -(C_f U_f - D_f) dt_f per face; a face is one velocity component.
  const auto& sf = model_.solid();
  const auto& g = model_.grid();
  const auto& bc = model_.boundaries();
  double fx = 0, fy = 0, wx = 0, wy = 0, fa = 0;
  for (int D = 0; D < 2; ++D) {
    const int na = D == 0 ? g.nx : g.ny, nb = D == 0 ? g.ny : g.nx;
    const bool lo = bc[D == 0 ? fluid::kLeft : fluid::kBottom].type == fluid::BoundaryType::Wall;
    const bool hi = bc[D == 0 ? fluid::kRight : fluid::kTop].type == fluid::BoundaryType::Wall;
    const auto& u1 = D == 0 ? model_.ufx : model_.ufy;
    const auto& u0 = D == 0 ? u0x_ : u0y_;
    double& fluid = D == 0 ? fx : fy;
    double& wall = D == 0 ? wx : wy;
    for (int b = 0; b < nb; ++b)
      for (int a = 0; a <= na; ++a) {
        const auto f = static_cast<size_t>(D == 0 ? g.fx(a, b) : g.fy(b, a));
        const double imp = -dtf * (sf.drag_c[D][f] * 0.5 * (u0[f] + u1[f]) - sf.drag_d[D][f]);
        const bool on_wall = (a == 0 && lo) || (a == na && hi);
        (on_wall ? wall : fluid) += imp;
        fa += std::abs(imp);
      }
  }
  // The U(t1) - U(t0) part of the bound, per grain on its interpolation lattices.
  double du = 0;
  for (size_t f = 0; f < u0x_.size(); ++f) u0x_[f] = model_.ufx[f] - u0x_[f];  // U(t0) is not needed again: dU in place
  for (size_t f = 0; f < u0y_.size(); ++f) u0y_[f] = model_.ufy[f] - u0y_[f];
  for (size_t k = 0; k < coef_.size(); ++k)
    du += coef_[k] * (std::abs(face_x_lattice(ax_, lat_grid_, k)(u0x_, [&](int i, int j) { return lat_grid_.fx(i, j); })) +
                      std::abs(face_y_lattice(ax_, lat_grid_, k)(u0y_, [&](int i, int j) { return lat_grid_.fy(i, j); })));
  const double ga = exch_last_abs_ * dtf;
  imp_diff_ += std::hypot(gx + fx + wx, gy + fy + wy);
  imp_abs_ += std::max(ga, fa);
  imp_bound_ += 0.5 * dtf * du + bound;
  imp_wall_ += std::hypot(wx, wy);
}

}  // namespace mhbs::coupling
