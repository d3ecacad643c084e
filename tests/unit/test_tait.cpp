// Seawater Tait EOS against the tables of model.md §4.2.
#include <doctest/doctest.h>

#include <cmath>
#include <initializer_list>

#include "mhbs/models/tait.hpp"

using mhbs::models::TaitEos;

TEST_CASE("tait: B* at S = 35 against model.md table") {
  // B* (bar) at S = 35: -5 C 2821.2, 1 C 2928.1, 10 C 3058.4.
  CHECK(mhbs::models::tait_bstar_Pa(35, -5) / 1e5 == doctest::Approx(2821.2).epsilon(1e-4));
  CHECK(mhbs::models::tait_bstar_Pa(35, 1) / 1e5 == doctest::Approx(2928.1).epsilon(1e-4));
  CHECK(mhbs::models::tait_bstar_Pa(35, 10) / 1e5 == doctest::Approx(3058.4).epsilon(1e-4));
}

TEST_CASE("tait: tangent bulk modulus at 10 MPa, S = 35 (manuscript density form)") {
  struct Row { double t_C, K_GPa; };
  const Row rows[] = {{-5, 2.223}, {1, 2.304}, {2, 2.316}, {4, 2.340}, {5, 2.351},
                      {6, 2.362}, {8, 2.383}, {10, 2.403}};
  for (const auto& r : rows) {
    TaitEos eos(1000.0, 0.0, r.t_C + 273.15, 35.0);
    CAPTURE(r.t_C);
    CHECK(eos.bulk_modulus(10e6) / 1e9 == doctest::Approx(r.K_GPa).epsilon(5e-4));
  }
}

TEST_CASE("tait: density rise at 5 C and the natural-log misreading is detectable") {
  TaitEos eos(1000.0, 0.0, 278.15, 35.0);
  CHECK((eos.density(10e6) - 1000.0) / 1000.0 == doctest::Approx(4.342e-3).epsilon(1e-3));
  CHECK((eos.density(5e6) - 1000.0) / 1000.0 == doctest::Approx(2.189e-3).epsilon(1e-3));
  CHECK((eos.density(20e6) - 1000.0) / 1000.0 == doctest::Approx(8.546e-3).epsilon(1e-3));
  // A natural-log EOS would give K near 1.0 GPa; ours is above 2 GPa.
  CHECK(eos.bulk_modulus(10e6) > 2.2e9);
}

TEST_CASE("tait: pressure() inverts density() and dP/drho matches a finite difference") {
  TaitEos eos(1000.0, 101325.0, 268.15, 35.0);
  for (double P : {1e5, 1e6, 5e6, 10e6, 20e6}) {
    const double rho = eos.density(P);
    CHECK(eos.pressure(rho) == doctest::Approx(P).epsilon(1e-12));
    const double h = 1e-6;
    const double fd = (eos.pressure(rho + h) - eos.pressure(rho - h)) / (2 * h);
    CHECK(eos.dP_drho(rho) == doctest::Approx(fd).epsilon(1e-6));
    // K = rho dP/drho against a difference of density(P), independent of dP_drho()
    const double hp = 1e2;
    const double K_fd = rho * 2 * hp / (eos.density(P + hp) - eos.density(P - hp));
    CHECK(eos.bulk_modulus(P) == doctest::Approx(K_fd).epsilon(1e-7));
  }
}
