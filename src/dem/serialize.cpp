#include "mhbs/dem/serialize.hpp"

#include <sstream>

#include "mhbs/core/checkpoint.hpp"

namespace mhbs::dem {

std::string save_dem(DemSystem& s) {
  BinaryWriter w;
  const Particles& p = s.particles;
  for (const auto* v : {&p.x, &p.y, &p.vx, &p.vy, &p.theta, &p.omega, &p.fx, &p.fy, &p.tq, &p.ffx,
                        &p.ffy, &p.r, &p.volume, &p.mass, &p.inertia})
    w.put_vec(*v);
  w.put<uint64_t>(s.walls.size());
  for (const auto& wl : s.walls) {
    w.put_str(wl.name);
    for (double v : {wl.x0, wl.y0, wl.x1, wl.y1, wl.nx, wl.ny, wl.vx, wl.vy, wl.kn, wl.ks, wl.friction,
                     wl.rolling_beta, wl.damping_ratio, wl.loaded_length, wl.servo.target_stress,
                     wl.servo.relaxation, wl.servo.max_speed, wl.servo.extra_stress, wl.servo.extra_stiffness,
                     wl.force_x, wl.force_y})
      w.put(v);
    w.put<int32_t>(wl.servo.active ? 1 : 0);
    w.put<int64_t>(wl.servo.update_every);
    w.put<int32_t>(wl.contacts);
  }
  const models::ContactParams& c = s.contact;
  for (double v : {c.kn, c.ks, c.friction, c.rolling_beta, c.damping_ratio, s.thickness, s.gx, s.gy, s.dt,
                   s.local_damping, s.skin, s.time})
    w.put(v);
  w.put<int32_t>(static_cast<int32_t>(s.model));
  for (int b : s.box) w.put<int32_t>(b);
  w.put<int64_t>(s.steps);
  const PairList& pl = s.pairs();
  w.put_vec(pl.i); w.put_vec(pl.j);
  for (const auto* v : {&pl.fs, &pl.mr, &pl.fx, &pl.fy, &pl.ti, &pl.tj, &pl.fn}) w.put_vec(*v);
  const WallPairs& wp = s.wall_pairs();
  w.put_vec(wp.w); w.put_vec(wp.p);
  for (const auto* v : {&wp.fs, &wp.mr, &wp.fx, &wp.fy, &wp.tq, &wp.fn, &wp.nx, &wp.ny, &wp.dist}) w.put_vec(*v);
  w.put_vec(s.ref_x()); w.put_vec(s.ref_y()); w.put_vec(s.ref_wall());
  w.put_vec(s.load_x); w.put_vec(s.load_y);
  w.put_vec(pl.bond);
  w.put_vec(s.bonds);
  w.put<int32_t>(static_cast<int32_t>(s.envelope));
  w.put(s.rolling_length_factor);
  std::ostringstream rng;
  rng << s.rng;
  w.put_str(rng.str());
  // force-evaluation statistics, so output rows written before the first step match
  for (long v : {s.stats.rebuilds, s.stats.contacts, s.stats.wall_contacts, s.stats.sliding}) w.put<int64_t>(v);
  // appended later (older blobs end above): the servos' feed-forward and integral state
  for (const auto& wl : s.walls)
    for (double v : {wl.servo.feedforward, wl.servo.integral_gain, wl.servo.integral}) w.put(v);
  return w.data();
}

void load_dem(const std::string& blob, DemSystem& s, const std::string& what) {
  BinaryReader r(blob, what);
  Particles& p = s.particles;
  for (auto* v : {&p.x, &p.y, &p.vx, &p.vy, &p.theta, &p.omega, &p.fx, &p.fy, &p.tq, &p.ffx, &p.ffy,
                  &p.r, &p.volume, &p.mass, &p.inertia})
    *v = r.get_vec<double>();
  const size_t n = p.x.size();
  for (const auto* v : {&p.y, &p.vx, &p.r, &p.mass, &p.inertia})
    if (v->size() != n) throw Error(what + ": inconsistent particle arrays (corrupt checkpoint)");
  const auto nw = r.get<uint64_t>();
  s.walls.clear();
  for (uint64_t k = 0; k < nw; ++k) {
    Wall wl;
    wl.name = r.get_str();
    for (double* v : {&wl.x0, &wl.y0, &wl.x1, &wl.y1, &wl.nx, &wl.ny, &wl.vx, &wl.vy, &wl.kn, &wl.ks,
                      &wl.friction, &wl.rolling_beta, &wl.damping_ratio, &wl.loaded_length,
                      &wl.servo.target_stress, &wl.servo.relaxation, &wl.servo.max_speed,
                      &wl.servo.extra_stress, &wl.servo.extra_stiffness, &wl.force_x, &wl.force_y})
      *v = r.get<double>();
    wl.servo.active = r.get<int32_t>() != 0;
    wl.servo.update_every = r.get<int64_t>();
    wl.contacts = r.get<int32_t>();
    s.walls.push_back(wl);
  }
  models::ContactParams& c = s.contact;
  for (double* v : {&c.kn, &c.ks, &c.friction, &c.rolling_beta, &c.damping_ratio, &s.thickness, &s.gx,
                    &s.gy, &s.dt, &s.local_damping, &s.skin, &s.time})
    *v = r.get<double>();
  s.model = static_cast<models::ContactModel>(r.get<int32_t>());
  for (int& b : s.box) b = r.get<int32_t>();
  s.steps = r.get<int64_t>();
  PairList& pl = s.pairs_mut();
  pl.i = r.get_vec<uint32_t>(); pl.j = r.get_vec<uint32_t>();
  for (auto* v : {&pl.fs, &pl.mr, &pl.fx, &pl.fy, &pl.ti, &pl.tj, &pl.fn}) *v = r.get_vec<double>();
  WallPairs& wp = s.wall_pairs_mut();
  wp.w = r.get_vec<uint32_t>(); wp.p = r.get_vec<uint32_t>();
  for (auto* v : {&wp.fs, &wp.mr, &wp.fx, &wp.fy, &wp.tq, &wp.fn, &wp.nx, &wp.ny, &wp.dist}) *v = r.get_vec<double>();
  s.ref_x() = r.get_vec<double>(); s.ref_y() = r.get_vec<double>(); s.ref_wall() = r.get_vec<double>();
  s.load_x = r.get_vec<double>(); s.load_y = r.get_vec<double>();
  if ((!s.load_x.empty() && s.load_x.size() != n) || s.load_x.size() != s.load_y.size())
    throw Error(what + ": applied loads do not match the particles (corrupt checkpoint)");
  pl.bond = r.get_vec<int32_t>();
  s.bonds = r.get_vec<Bond>();
  s.envelope = static_cast<models::EnvelopeReading>(r.get<int32_t>());
  s.rolling_length_factor = r.get<double>();
  if (pl.bond.size() != pl.i.size()) throw Error(what + ": pair bond table does not match (corrupt checkpoint)");
  for (const auto& b : s.bonds) {
    if (b.i >= n || b.j >= n) throw Error(what + ": a bond refers to a missing particle (corrupt checkpoint)");
    // The pair list, which lists every intact bond, is sorted by (i, j) with i < j.
    if (b.i >= b.j) throw Error(what + ": a bond's particles are not in the order i < j (corrupt checkpoint)");
  }
  for (int32_t bi : pl.bond)
    if (bi >= static_cast<int32_t>(s.bonds.size())) throw Error(what + ": a pair refers to a missing bond (corrupt checkpoint)");
  std::istringstream rng(r.get_str());
  rng >> s.rng;
  if (!r.done())  // absent in checkpoints written before the statistics were saved
    for (long* v : {&s.stats.rebuilds, &s.stats.contacts, &s.stats.wall_contacts, &s.stats.sliding}) *v = r.get<int64_t>();
  if (!r.done())  // absent in checkpoints written before the servo integral
    for (auto& wl : s.walls)
      for (double* v : {&wl.servo.feedforward, &wl.servo.integral_gain, &wl.servo.integral}) *v = r.get<double>();
  for (uint32_t a : pl.i) if (a >= n) throw Error(what + ": contact refers to a missing particle (corrupt checkpoint)");
  for (uint32_t b : pl.j) if (b >= n) throw Error(what + ": contact refers to a missing particle (corrupt checkpoint)");
  for (uint32_t b : wp.p) if (b >= n) throw Error(what + ": wall contact refers to a missing particle (corrupt checkpoint)");
  for (uint32_t b : wp.w) if (b >= s.walls.size()) throw Error(what + ": contact refers to a missing wall (corrupt checkpoint)");
  // The gather tables are rebuilt on the next step; the pair state above carries the history.
  s.mark_restored();
  if (!r.done()) throw Error(what + ": unexpected data after the DEM state (corrupt checkpoint)");
}

size_t saved_particle_count(const std::string& blob, const std::string& what) {
  BinaryReader r(blob, what);
  return r.get<uint64_t>();  // the length of the first array, x
}

}  // namespace mhbs::dem
