// 2D disk porosity to a 3D-equivalent porosity for the drag laws (model.md §4.3).
#pragma once

namespace mhbs::models {

/// Xu & Yu (1997): n3 = 1 - 2/sqrt(pi sqrt 3) (1 - n2)^(3/2).
double xu_yu_porosity(double n2d);

}  // namespace mhbs::models
