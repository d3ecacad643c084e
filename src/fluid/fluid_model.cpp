#include "mhbs/fluid/fluid_model.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "mhbs/core/error.hpp"

namespace mhbs::fluid {

void SolidFields::resize(int nc) {
  const auto n = static_cast<size_t>(nc);
  n_start.assign(n, 1.0);
  n_end.assign(n, 1.0);
  vx.assign(n, 0.0);
  vy.assign(n, 0.0);
  diameter.assign(n, 0.0);
}

FluidModel::FluidModel(const Grid& grid, const std::array<Boundary, 4>& bc, const models::TaitEos& eos,
                       const FluidParams& params)
    : grid_(grid), ref_(grid), bc_(bc), eos_(eos), params_(params) {
  nc_ = grid_.ncells();
  nfx_ = grid_.nfx();
  nfy_ = grid_.nfy();
  solid_.resize(nc_);
  m_ref_.assign(static_cast<size_t>(nc_), eos_.rho0());
  const auto nc = static_cast<size_t>(nc_);
  m_.resize(nc); n_.resize(nc); P_.resize(nc); s_.resize(nc); ucx_.resize(nc); ucy_.resize(nc);
  for (int d = 0; d < 2; ++d) {
    const auto nf = static_cast<size_t>(d == 0 ? nfx_ : nfy_);
    mf_[d].resize(nf); nf_[d].resize(nf); uf_[d].resize(nf); jf_[d].resize(nf);
  }
}

void FluidModel::set_motion(const GridBox& b0, double t0, const GridBox& b1, double t1) {
  for (const auto& b : {b0, b1})
    if (!(b.lx > 0) || !(b.ly > 0)) throw SolverError("fluid: the moving box collapsed (non-positive size)");
  for (const auto& bc : bc_)
    if (bc.type == BoundaryType::Pressure)
      throw ConfigError("fluid: a moving grid needs wall boundaries on all four sides");
  motion_ = true;
  box0_ = b0;
  box1_ = b1;
  mt0_ = t0;
  mt1_ = t1;
}

Grid FluidModel::grid_at(double t) const {
  set_geometry(t);
  return grid_;
}

double FluidModel::face_volume(int D, int a) const {
  const Grid& g = grid_;
  const int na = D == 0 ? g.nx : g.ny;
  const double da = D == 0 ? g.dx : g.dy, db = D == 0 ? g.dy : g.dx;
  return ((a == 0 || a == na) ? 0.5 * da : da) * db * g.thickness;
}

void FluidModel::set_uniform_drag(double beta) {
  for (int D = 0; D < 2; ++D) {
    const int na = D == 0 ? grid_.nx : grid_.ny, nb = D == 0 ? grid_.ny : grid_.nx;
    solid_.drag_c[D].assign(static_cast<size_t>(D == 0 ? nfx_ : nfy_), 0.0);
    solid_.drag_d[D].assign(solid_.drag_c[D].size(), 0.0);
    for (int b = 0; b < nb; ++b)
      for (int a = 0; a <= na; ++a)
        solid_.drag_c[D][static_cast<size_t>(D == 0 ? grid_.fx(a, b) : grid_.fy(b, a))] = beta * face_volume(D, a);
  }
}

void FluidModel::set_geometry(double t) const {
  if (!motion_) return;
  const double T = mt1_ - mt0_;
  const double w = T > 0 ? std::clamp((t - mt0_) / T, 0.0, 1.0) : 1.0;
  auto lerp = [w](double a, double b) { return a + w * (b - a); };
  grid_.x0 = lerp(box0_.x0, box1_.x0);
  grid_.y0 = lerp(box0_.y0, box1_.y0);
  grid_.dx = lerp(box0_.lx, box1_.lx) / grid_.nx;
  grid_.dy = lerp(box0_.ly, box1_.ly) / grid_.ny;
  gvx0_ = T > 0 ? (box1_.x0 - box0_.x0) / T : 0.0;
  gvy0_ = T > 0 ? (box1_.y0 - box0_.y0) / T : 0.0;
  gvlx_ = T > 0 ? (box1_.lx - box0_.lx) / T : 0.0;
  gvly_ = T > 0 ? (box1_.ly - box0_.ly) / T : 0.0;
}

double FluidModel::porosity(int c, double t) const {
  const auto k = static_cast<size_t>(c);
  double n = solid_.n_end[k];
  if (solid_.t_end > solid_.t_start) {
    const double w = std::clamp((t - solid_.t_start) / (solid_.t_end - solid_.t_start), 0.0, 1.0);
    n = solid_.n_start[k] + w * (solid_.n_end[k] - solid_.n_start[k]);
  }
  return std::max(n, params_.porosity_floor);
}

void FluidModel::face_fields(double t, const double* y) const {
  set_geometry(t);
  const Grid& g = grid_;
  const double vr = ref_.cell_volume() / g.cell_volume();  // reference / current cell volume
  for (int c = 0; c < nc_; ++c) {
    const auto k = static_cast<size_t>(c);
    const double m = (m_ref_[k] + y[k]) * vr;
    if (!(m > 0.0) || !std::isfinite(m)) throw RecoverableRhsError{"non-positive fluid mass", c};
    m_[k] = m;
    n_[k] = porosity(c, t);
    s_[k] = 1.0 - n_[k];
    P_[k] = eos_.pressure(m / n_[k]);
    if (!std::isfinite(P_[k])) throw RecoverableRhsError{"non-finite pressure", c};
  }
  for (int D = 0; D < 2; ++D) {
    const int na = D == 0 ? g.nx : g.ny, nb = D == 0 ? g.ny : g.nx;
    const Boundary& lo = bc_[D == 0 ? kLeft : kBottom];
    const Boundary& hi = bc_[D == 0 ? kRight : kTop];
    const double* J = params_.darcy ? nullptr : y + (D == 0 ? offset_fx() : offset_fy());
    for (int b = 0; b < nb; ++b)
      for (int a = 0; a <= na; ++a) {
        const int f = D == 0 ? g.fx(a, b) : g.fy(b, a);
        const auto fk = static_cast<size_t>(f);
        auto C = [&](int aa) { return static_cast<size_t>(D == 0 ? g.cell(aa, b) : g.cell(b, aa)); };
        double mf, nf;
        if (a == 0) { mf = m_[C(0)]; nf = n_[C(0)]; }
        else if (a == na) { mf = m_[C(na - 1)]; nf = n_[C(na - 1)]; }
        else { mf = 0.5 * (m_[C(a - 1)] + m_[C(a)]); nf = 0.5 * (n_[C(a - 1)] + n_[C(a)]); }
        const bool wall = (a == 0 && lo.type == BoundaryType::Wall) ||
                          (a == na && hi.type == BoundaryType::Wall);
        if (!solid_.face_solid[D].empty()) {
          // The grains' own solid share of the face (SolidFields::face_solid), at the fluid
          // density of its cells: n_f grad P = n_f rho g stays the hydrostatic balance. A
          // wall face has no equation: its n_f only books the wall's share (not floored).
          const double rho = mf / nf;
          nf = 1.0 - solid_.face_solid[D][fk] / face_volume(D, a);
          if (!wall) nf = std::max(params_.porosity_floor, nf);
          mf = nf * rho;
        }
        // Grid velocity normal to this face (moving boxes): U = J_rel / m + U_g.
        const double ug = D == 0 ? gvx0_ + gvlx_ * a / na : gvy0_ + gvly_ * a / na;
        mf_[D][fk] = mf;
        nf_[D][fk] = nf;
        if (params_.darcy && !wall) {
          const double U = darcy_velocity(D, a, fk, face_pressure_gradient(D, a, b), mf, nf, ug);
          jf_[D][fk] = mf * (U - ug);
          uf_[D][fk] = U;
          continue;
        }
        jf_[D][fk] = wall ? 0.0 : J[fk];
        uf_[D][fk] = (wall ? 0.0 : J[fk] / mf) + ug;
      }
  }
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      const auto c = static_cast<size_t>(g.cell(i, j));
      ucx_[c] = 0.5 * (uf_[0][static_cast<size_t>(g.fx(i, j))] + uf_[0][static_cast<size_t>(g.fx(i + 1, j))]);
      ucy_[c] = 0.5 * (uf_[1][static_cast<size_t>(g.fy(i, j))] + uf_[1][static_cast<size_t>(g.fy(i, j + 1))]);
    }
}

// grad P across the D-face (a, b) from its cells' pressures [Pa/m]: one-sided over half a cell at
// a pressure face (a wall face has no pressure equation: not called for it).
double FluidModel::face_pressure_gradient(int D, int a, int b) const {
  const Grid& g = grid_;
  const int na = D == 0 ? g.nx : g.ny;
  const double da = D == 0 ? g.dx : g.dy;
  auto C = [&](int aa) { return static_cast<size_t>(D == 0 ? g.cell(aa, b) : g.cell(b, aa)); };
  if (a == 0) return (P_[C(0)] - bc_[D == 0 ? kLeft : kBottom].pressure) / (0.5 * da);
  if (a == na) return (bc_[D == 0 ? kRight : kTop].pressure - P_[C(na - 1)]) / (0.5 * da);
  return (P_[C(a)] - P_[C(a - 1)]) / da;
}

// fluid.model = "darcy": U of the quasi-static face balance 0 = -n_f grad P + m_f g - (C_f U - D_f)/V_f
// (eq. 2 without inertia, advection and viscosity), absolute (the drag sees U - v_s).
// Before the first exchange (drag_c empty; evaluate only, rhs refuses it) the water moves with the grid.
double FluidModel::darcy_velocity(int D, int a, size_t f, double gradP, double mf, double nf, double ug) const {
  const auto& C = solid_.drag_c[D];
  if (C.empty()) return ug;
  if (!(C[f] > 0.0))
    throw SolverError(fmt::format("fluid.model = \"darcy\": {}-face {} has no grains' drag (C_f = 0), so Darcy's law "
                                  "gives it no velocity; use fluid.model = \"navier_stokes\" for water without grains",
                                  D == 0 ? "x" : "y", f));
  return (solid_.drag_d[D][f] + face_volume(D, a) * (mf * params_.gravity[D] - nf * gradP)) / C[f];
}

// Momentum balance of the D-faces (D = 0: x, 1: y) in local axes: a along the face normal,
// b along the face. Each face's control volume spans one cell width (half at the box).
template <int D>
void FluidModel::momentum_rhs(double* dJ, Terms terms) const {
  const Grid& g = grid_;
  const int na = D == 0 ? g.nx : g.ny, nb = D == 0 ? g.ny : g.nx;
  const double da = D == 0 ? g.dx : g.dy, db = D == 0 ? g.dy : g.dx;
  const Boundary& lo_a = bc_[D == 0 ? kLeft : kBottom];
  const Boundary& hi_a = bc_[D == 0 ? kRight : kTop];
  const Boundary& lo_b = bc_[D == 0 ? kBottom : kLeft];
  const Boundary& hi_b = bc_[D == 0 ? kTop : kRight];
  const double g_a = params_.gravity[D];
  const double mu = params_.viscosity;
  const auto& uf = uf_[D];
  auto F = [&](int a, int b) { return static_cast<size_t>(D == 0 ? g.fx(a, b) : g.fy(b, a)); };
  const bool slip_lo_b = lo_b.type == BoundaryType::Pressure;
  const bool slip_hi_b = hi_b.type == BoundaryType::Pressure;

  for (int b = 0; b < nb; ++b)
    for (int a = 0; a <= na; ++a) {
      const size_t f = F(a, b);
      const bool lo = a == 0, hi = a == na;
      if ((lo && lo_a.type == BoundaryType::Wall) || (hi && hi_a.type == BoundaryType::Wall)) {
        dJ[f] = 0.0;
        continue;
      }
      const double U = uf[f], mf = mf_[D][f], nf = nf_[D][f];
      double r = 0.0;
      if (terms != Terms::Advection) {  // the stiff terms (all but advection)
        // -n grad P (eq. 2)
        r = -nf * face_pressure_gradient(D, a, b) + mf * g_a;

        // Drag (eq. 14-16): the reaction of the grains' drag, -(C_f U - D_f) / V_f, from the
        // coefficients the coupler built from the grains of this face (SolidFields).
        if (!solid_.drag_c[D].empty()) {
          r -= (solid_.drag_c[D][f] * U - solid_.drag_d[D][f]) / face_volume(D, a);
        }

        // n mu lap U; no-slip ghost across walls, zero gradient across pressure faces.
        {
          const double uW = a >= 1 ? uf[F(a - 1, b)] : U;
          const double uE = a + 1 <= na ? uf[F(a + 1, b)] : U;
          const double uS = b >= 1 ? uf[F(a, b - 1)] : (slip_lo_b ? U : -U);
          const double uN = b + 1 < nb ? uf[F(a, b + 1)] : (slip_hi_b ? U : -U);
          r += nf * mu * ((uE - 2 * U + uW) / (da * da) + (uN - 2 * U + uS) / (db * db));
        }
      }

      // -div(J U), first-order upwind (the explicit part of the IMEX split: non-stiff at the
      // pore-water speeds of these tests, |U| dt_f / dx << 1).
      if (params_.advection && terms != Terms::Stiff) r -= advection<D>(a, b);
      dJ[f] = r;
    }
}

// div(J U) of the D-face (a, b) by first-order upwinding, over its control volume.
template <int D>
double FluidModel::advection(int a, int b) const {
  const Grid& g = grid_;
  const int na = D == 0 ? g.nx : g.ny, nb = D == 0 ? g.ny : g.nx;
  const double da = D == 0 ? g.dx : g.dy, db = D == 0 ? g.dy : g.dx;
  const auto& uf = uf_[D];
  const auto& jf = jf_[D];
  const auto& jo = jf_[1 - D];  // other-direction face fluxes
  auto F = [&](int aa, int bb) { return static_cast<size_t>(D == 0 ? g.fx(aa, bb) : g.fy(bb, aa)); };
  // Other-direction face with normal index a2 (along b) and tangential index b2 (along a).
  auto O = [&](int a2, int b2) { return static_cast<size_t>(D == 0 ? g.fy(b2, a2) : g.fx(a2, b2)); };
  const size_t f = F(a, b);
  const bool lo = a == 0, hi = a == na;
  const double U = uf[f];
  double Fe, Fw;
  if (hi) Fe = jf[f] * U;
  else {
    const double G = 0.5 * (jf[f] + jf[F(a + 1, b)]);
    Fe = G * (G >= 0 ? U : uf[F(a + 1, b)]);
  }
  if (lo) Fw = jf[f] * U;
  else {
    const double G = 0.5 * (jf[F(a - 1, b)] + jf[f]);
    Fw = G * (G >= 0 ? uf[F(a - 1, b)] : U);
  }
  auto corner_flux = [&](int a2) {  // mass flux along b through the corner row a2
    double G = 0;
    int cnt = 0;
    if (a - 1 >= 0) { G += jo[O(a2, a - 1)]; ++cnt; }
    if (a <= na - 1) { G += jo[O(a2, a)]; ++cnt; }
    return cnt ? G / cnt : 0.0;
  };
  const double Gn = corner_flux(b + 1), Gs = corner_flux(b);
  const double uUpN = b + 1 < nb ? uf[F(a, b + 1)] : U;
  const double uUpS = b >= 1 ? uf[F(a, b - 1)] : U;
  const double Fn = Gn * (Gn >= 0 ? U : uUpN);
  const double Fs = Gs * (Gs >= 0 ? uUpS : U);
  const double width = (lo || hi) ? 0.5 * da : da;
  return (Fe - Fw) / width + (Fn - Fs) / db;
}

void FluidModel::rhs(double t, const double* y, double* ydot, Terms terms) const {
  ++counters.evals;
  if (params_.darcy && solid_.drag_c[0].empty())
    throw SolverError("fluid.model = \"darcy\" needs the grains' drag on the faces (a coupled scene); "
                      "use fluid.model = \"navier_stokes\"");
  face_fields(t, y);
  const Grid& g = grid_;
  if (terms == Terms::Advection) {
    std::fill(ydot, ydot + size(), 0.0);  // continuity and outflow are wholly implicit
  } else {
    // Continuity (eq. 1): d(m V)/dt = -sum_faces J_rel A, per reference volume V_ref.
    const double ax = g.dy / (ref_.dx * ref_.dy), ay = g.dx / (ref_.dx * ref_.dy);
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const auto c = static_cast<size_t>(g.cell(i, j));
        ydot[c] = -(jf_[0][static_cast<size_t>(g.fx(i + 1, j))] - jf_[0][static_cast<size_t>(g.fx(i, j))]) * ax -
                  (jf_[1][static_cast<size_t>(g.fy(i, j + 1))] - jf_[1][static_cast<size_t>(g.fy(i, j))]) * ay;
      }
    if (params_.track_outflow) ydot[offset_outflow()] = boundary_outflow();
  }
  if (!params_.darcy) {
    momentum_rhs<0>(ydot + offset_fx(), terms);
    momentum_rhs<1>(ydot + offset_fy(), terms);
  }
  for (size_t k = 0; k < size(); ++k)
    if (!std::isfinite(ydot[k])) throw RecoverableRhsError{"non-finite rate", static_cast<long>(k)};
}

std::vector<double> FluidModel::hydrostatic_state(double P_top) {
  const Grid& g = grid_;
  const double gy = params_.gravity[1];
  if (params_.gravity[0] != 0.0)
    throw ConfigError("fluid: the hydrostatic initial state needs gravity along y only");
  std::vector<double> m(static_cast<size_t>(nc_));
  std::vector<double> Pc(static_cast<size_t>(nc_));
  for (int i = 0; i < g.nx; ++i) {
    // Top row: -n (P_top - P)/(dy/2) + m g_y = 0, i.e. P = P_top - rho g_y dy/2.
    const auto ct = static_cast<size_t>(g.cell(i, g.ny - 1));
    double P = P_top;
    for (int it = 0; it < 50; ++it) {
      const double Pn = P_top - eos_.density(P) * gy * 0.5 * g.dy;
      if (Pn == P) break;
      P = Pn;
    }
    Pc[ct] = P;
    // Interior faces: -(n_a+n_b)/2 (P_up - P)/dy + (m_a+m_b)/2 g_y = 0.
    for (int j = g.ny - 2; j >= 0; --j) {
      const auto c = static_cast<size_t>(g.cell(i, j));
      const auto cu = static_cast<size_t>(g.cell(i, j + 1));
      const double nl = porosity(static_cast<int>(c), solid_.t_start), nu = porosity(static_cast<int>(cu), solid_.t_start);
      const double mu_ = nu * eos_.density(Pc[cu]);
      double Pl = Pc[cu];
      for (int it = 0; it < 50; ++it) {
        const double ml = nl * eos_.density(Pl);
        const double Pn = Pc[cu] - (ml + mu_) / (nl + nu) * gy * g.dy;
        if (Pn == Pl) break;
        Pl = Pn;
      }
      Pc[c] = Pl;
    }
  }
  for (int c = 0; c < nc_; ++c) {
    const auto k = static_cast<size_t>(c);
    m[k] = porosity(c, solid_.t_start) * eos_.density(Pc[k]);
  }
  m_ref_ = m;
  return std::vector<double>(size(), 0.0);
}

CscPattern FluidModel::jacobian_pattern(bool compact) const {
  const Grid& g = grid_;
  // Unknowns on a half-index lattice: cells (odd, odd), x-faces (even, odd), y-faces (odd, even).
  auto index_at = [&](int hx, int hy) -> int64_t {
    if (hx < 0 || hy < 0 || hx > 2 * g.nx || hy > 2 * g.ny) return -1;
    const bool ox = hx % 2 == 1, oy = hy % 2 == 1;
    if (ox && oy) return g.cell(hx / 2, hy / 2);
    if (!ox && oy) {
      const int i = hx / 2;
      const bool wall = (i == 0 && bc_[kLeft].type == BoundaryType::Wall) ||
                        (i == g.nx && bc_[kRight].type == BoundaryType::Wall);
      return wall ? -2 : static_cast<int64_t>(offset_fx()) + g.fx(i, hy / 2);
    }
    if (ox && !oy) {
      const int j = hy / 2;
      const bool wall = (j == 0 && bc_[kBottom].type == BoundaryType::Wall) ||
                        (j == g.ny && bc_[kTop].type == BoundaryType::Wall);
      return wall ? -2 : static_cast<int64_t>(offset_fy()) + g.fy(hx / 2, j);
    }
    return -1;
  };
  std::vector<std::vector<int64_t>> rows(size());
  if (params_.darcy) {
    // Darcy: a cell's continuity sees its own P and its four neighbours' through the faces.
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        auto& row = rows[static_cast<size_t>(g.cell(i, j))];
        for (const auto& [di, dj] : {std::pair{0, -1}, {-1, 0}, {0, 0}, {1, 0}, {0, 1}}) {
          const int ii = i + di, jj = j + dj;
          if (ii >= 0 && jj >= 0 && ii < g.nx && jj < g.ny) row.push_back(g.cell(ii, jj));
        }
      }
    if (params_.track_outflow) {
      auto& row = rows[offset_outflow()];
      for (int j = 0; j < g.ny; ++j) {
        if (bc_[kLeft].type == BoundaryType::Pressure) row.push_back(g.cell(0, j));
        if (bc_[kRight].type == BoundaryType::Pressure) row.push_back(g.cell(g.nx - 1, j));
      }
      for (int i = 0; i < g.nx; ++i) {
        if (bc_[kBottom].type == BoundaryType::Pressure) row.push_back(g.cell(i, 0));
        if (bc_[kTop].type == BoundaryType::Pressure) row.push_back(g.cell(i, g.ny - 1));
      }
    }
    return CscPattern::from_rows(static_cast<int64_t>(size()), std::move(rows));
  }
  auto fill = [&](int64_t row, int hx, int hy, int wx, int wy) {
    const bool xface = hx % 2 == 0;
    for (int dy = -wy; dy <= wy; ++dy)
      for (int dx = -wx; dx <= wx; ++dx) {
        if (compact && wx + wy > 2) {
          // Face rows: the two cells beside the face and the same-direction faces at +-1 cell.
          const bool cells = xface ? (std::abs(dx) == 1 && dy == 0) : (std::abs(dy) == 1 && dx == 0);
          const bool faces = (dx == 0 && (dy == 0 || std::abs(dy) == 2)) || (dy == 0 && std::abs(dx) == 2);
          if (!cells && !faces) continue;
        }
        const int64_t c = index_at(hx + dx, hy + dy);
        if (c >= 0) rows[static_cast<size_t>(row)].push_back(c);
      }
  };
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) fill(g.cell(i, j), 2 * i + 1, 2 * j + 1, 1, 1);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i <= g.nx; ++i)
      if (index_at(2 * i, 2 * j + 1) >= 0)
        fill(static_cast<int64_t>(offset_fx()) + g.fx(i, j), 2 * i, 2 * j + 1, 3, 2);
  for (int j = 0; j <= g.ny; ++j)
    for (int i = 0; i < g.nx; ++i)
      if (index_at(2 * i + 1, 2 * j) >= 0)
        fill(static_cast<int64_t>(offset_fy()) + g.fy(i, j), 2 * i + 1, 2 * j, 2, 3);
  if (params_.track_outflow) {
    auto& row = rows[offset_outflow()];
    for (int j = 0; j < g.ny; ++j) {
      if (bc_[kLeft].type == BoundaryType::Pressure) row.push_back(static_cast<int64_t>(offset_fx()) + g.fx(0, j));
      if (bc_[kRight].type == BoundaryType::Pressure) row.push_back(static_cast<int64_t>(offset_fx()) + g.fx(g.nx, j));
    }
    for (int i = 0; i < g.nx; ++i) {
      if (bc_[kBottom].type == BoundaryType::Pressure) row.push_back(static_cast<int64_t>(offset_fy()) + g.fy(i, 0));
      if (bc_[kTop].type == BoundaryType::Pressure) row.push_back(static_cast<int64_t>(offset_fy()) + g.fy(i, g.ny));
    }
  }
  return CscPattern::from_rows(static_cast<int64_t>(size()), std::move(rows));
}

std::vector<double> FluidModel::typical_scale() const {
  std::vector<double> s(size(), 1.0);
  for (int c = 0; c < nc_; ++c) s[static_cast<size_t>(c)] = m_ref_[static_cast<size_t>(c)];
  return s;
}

std::vector<double> FluidModel::absolute_tolerances(double atol_P, double atol_U) const {
  std::vector<double> a(size());
  const double c2 = eos_.dP_drho(eos_.rho0());
  for (size_t k = 0; k < size(); ++k)
    a[k] = k < static_cast<size_t>(nc_) ? atol_P / c2 : atol_U * eos_.rho0();
  if (params_.track_outflow) a[offset_outflow()] = atol_U * eos_.rho0() * grid_.dx * grid_.thickness * 1e-3;
  return a;
}

void FluidModel::evaluate(double t, const double* y) {
  face_fields(t, y);
  const Grid& g = grid_;
  P = P_;
  n = n_;
  ucx = ucx_;
  ucy = ucy_;
  rho.resize(static_cast<size_t>(nc_));
  for (size_t c = 0; c < rho.size(); ++c) rho[c] = m_[c] / n_[c];
  ufx = uf_[0];
  ufy = uf_[1];
  gpx.assign(static_cast<size_t>(nfx_), 0.0);
  gpy.assign(static_cast<size_t>(nfy_), 0.0);
  auto wall = [&](int lo, int hi, int a, int na) {
    return (a == 0 && bc_[lo].type == BoundaryType::Wall) || (a == na && bc_[hi].type == BoundaryType::Wall);
  };
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i <= g.nx; ++i)
      gpx[static_cast<size_t>(g.fx(i, j))] = wall(kLeft, kRight, i, g.nx) ? NAN : face_pressure_gradient(0, i, j);
  for (int j = 0; j <= g.ny; ++j)
    for (int i = 0; i < g.nx; ++i)
      gpy[static_cast<size_t>(g.fy(i, j))] = wall(kBottom, kTop, j, g.ny) ? NAN : face_pressure_gradient(1, j, i);
  // Wall faces carry no pressure equation: take the gradient of the nearest interior face
  // (or zero on a one-cell axis), so interpolation to particles near a wall stays smooth.
  for (int j = 0; j < g.ny; ++j) {
    auto& l = gpx[static_cast<size_t>(g.fx(0, j))];
    auto& r = gpx[static_cast<size_t>(g.fx(g.nx, j))];
    if (std::isnan(l)) l = g.nx > 1 ? gpx[static_cast<size_t>(g.fx(1, j))] : 0.0;
    if (std::isnan(r)) r = g.nx > 1 ? gpx[static_cast<size_t>(g.fx(g.nx - 1, j))] : 0.0;
    if (std::isnan(l)) l = 0.0;
    if (std::isnan(r)) r = 0.0;
  }
  for (int i = 0; i < g.nx; ++i) {
    auto& b = gpy[static_cast<size_t>(g.fy(i, 0))];
    auto& t2 = gpy[static_cast<size_t>(g.fy(i, g.ny))];
    if (std::isnan(b)) b = g.ny > 1 ? gpy[static_cast<size_t>(g.fy(i, 1))] : 0.0;
    if (std::isnan(t2)) t2 = g.ny > 1 ? gpy[static_cast<size_t>(g.fy(i, g.ny - 1))] : 0.0;
    if (std::isnan(b)) b = 0.0;
    if (std::isnan(t2)) t2 = 0.0;
  }
}

double FluidModel::fluid_mass(const double* y) const {
  double s = 0;
  for (int c = 0; c < nc_; ++c) s += m_ref_[static_cast<size_t>(c)] + y[c];
  return s * ref_.cell_volume();
}

double FluidModel::boundary_outflow() const {
  const Grid& g = grid_;
  const double* Jx = jf_[0].data();
  const double* Jy = jf_[1].data();
  double q = 0;
  const double ax = g.dy * g.thickness, ay = g.dx * g.thickness;
  for (int j = 0; j < g.ny; ++j) {
    if (bc_[kLeft].type == BoundaryType::Pressure) q -= Jx[g.fx(0, j)] * ax;
    if (bc_[kRight].type == BoundaryType::Pressure) q += Jx[g.fx(g.nx, j)] * ax;
  }
  for (int i = 0; i < g.nx; ++i) {
    if (bc_[kBottom].type == BoundaryType::Pressure) q -= Jy[g.fy(i, 0)] * ay;
    if (bc_[kTop].type == BoundaryType::Pressure) q += Jy[g.fy(i, g.ny)] * ay;
  }
  return q;
}

}  // namespace mhbs::fluid
