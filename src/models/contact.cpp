#include "mhbs/models/contact.hpp"

#include <cmath>

#include "mhbs/core/error.hpp"

namespace mhbs::models {

const Registry<ContactModel>& contact_models() {
  static const Registry<ContactModel> r{"contact model", {{"rolling_resistance", [] { return ContactModel::JiangRolling; }},
                                                          {"linear", [] { return ContactModel::Linear; }}}};
  return r;
}

// Overlap u(t) = (v0/w) e^{-a t} sin(w t), a = zeta w0, w = w0 sqrt(1 - zeta^2). The force
// m u'' + ... vanishes when u'' = 0, i.e. tan(w t) = 2 a w / (a^2 - w^2); e = -u'(t*)/v0.
double restitution_no_tension(double zeta) {
  if (zeta <= 0) return 1.0;
  const double w0 = 1.0, a = zeta * w0, w = w0 * std::sqrt(1.0 - zeta * zeta);
  const double wt = M_PI - std::atan2(2.0 * a * w, w * w - a * a);
  const double t = wt / w;
  return -std::exp(-a * t) * (w * std::cos(wt) - a * std::sin(wt)) / w;
}

}  // namespace mhbs::models
