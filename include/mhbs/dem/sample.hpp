// Building blocks of sample preparation: a rectangular box of walls, random placement of
// disks without overlap, and the planar void ratio (void area / solid area, [M] §2.2).
#pragma once
#include <functional>
#include <random>
#include <vector>

#include "mhbs/dem/system.hpp"

namespace mhbs::dem {

/// Four walls around [xl, xr] x [yb, yt], each extended by `margin` beyond the corners so the
/// box stays closed when walls move; sets s.box. `proto` gives stiffness, friction, damping.
void add_box(DemSystem& s, double xl, double yb, double xr, double yt, const Wall& proto, double margin);

/// Place disks of the given diameters at random, without overlap, in [xl, xr] x [yb, yt]
/// (random sequential addition on a grid; at most `tries` attempts per disk). Returns the
/// number placed. Uses s.rng, so the same seed gives the same sample.
size_t place_random(DemSystem& s, const std::vector<double>& diameters, double density,
                    double xl, double yb, double xr, double yt, int tries = 2000);

/// Total solid area of the particles [m^2] (disk cross-sections, pi r^2).
double solid_area(const Particles& p);
/// Planar void ratio of the box: (box area - solid area) / solid area.
double planar_void_ratio(const DemSystem& s);

/// Step until the unbalanced force ratio is below `ratio` (checked every 100 steps) and the
/// servo walls are within `stress_tol` of their targets, or `max_steps`. Returns the steps.
long relax(DemSystem& s, double ratio, long max_steps, double stress_tol = 0.01,
           const std::function<void()>& each = {});

}  // namespace mhbs::dem
