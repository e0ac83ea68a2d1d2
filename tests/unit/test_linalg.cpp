// Small fixed-size kernels of linalg.hpp and types.hpp, each against an
// independent computation: the Cholesky-factor inverse against Eigen's
// full-pivoting LU inverse, all_finite against std::isfinite per coefficient.
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "osftde/linalg.hpp"
#include "test_util.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using osftde::test::max_abs_diff;
using osftde::test::random_spd;

namespace {
template <int M>
void check_spd_inverse(std::mt19937& rng, double min_eig) {
  for (int trial = 0; trial < 40; ++trial) {
    const Mat<double, M, M> a = random_spd<M>(rng, min_eig);
    Mat<double, M, M> inv;
    CHECK_TRUE((spd_inverse<double, M>(a, inv)));
    const Mat<double, M, M> lu = a.fullPivLu().inverse();
    // Relative to |A^-1|, scaled by the condition number (both are backward stable).
    const double cond = a.norm() * lu.norm();
    CHECK(max_abs_diff(inv, lu) < 1e-14 * cond * lu.norm());
    CHECK(max_abs_diff(inv, inv.transpose()) == 0.0);  // exactly symmetric by construction
  }
}
}  // namespace

TEST_GROUP(Linalg){};

TEST(Linalg, CholeskyFactorInverseEqualsLuInverse) {
  std::mt19937 rng(91);
  check_spd_inverse<1>(rng, 0.1);
  check_spd_inverse<2>(rng, 0.1);
  check_spd_inverse<3>(rng, 0.1);
  check_spd_inverse<3>(rng, 1e-6);  // ill-conditioned
  check_spd_inverse<6>(rng, 0.1);
  check_spd_inverse<7>(rng, 1e-3);
  check_spd_inverse<12>(rng, 0.1);
}

TEST(Linalg, CholeskyFactorInverseOfAKnownMatrix) {
  // A = L L^T with L = [[2, 0], [1, 3]]: A = [[4, 2], [2, 10]], A^-1 = [[10, -2], [-2, 4]] / 36.
  Mat<double, 2, 2> l;
  l << 2, 0, 1, 3;
  Mat<double, 2, 2> inv;
  inverse_from_cholesky_factor<double, 2>(l, inv);
  Mat<double, 2, 2> expected;
  expected << 10.0 / 36, -2.0 / 36, -2.0 / 36, 4.0 / 36;
  CHECK(max_abs_diff(inv, expected) < 1e-16);
}

TEST(Linalg, CholeskyFactorEqualsEigenLlt) {
  std::mt19937 rng(93);
  for (int trial = 0; trial < 40; ++trial) {
    const Mat<double, 7, 7> a = random_spd<7>(rng, trial < 20 ? 0.1 : 1e-8);
    Mat<double, 7, 7> l;
    CHECK_TRUE((cholesky_factor<double, 7>(a, l)));
    const Mat<double, 7, 7> eigen_l = a.llt().matrixL();
    CHECK(max_abs_diff(l, eigen_l) < 1e-13 * a.norm());
    CHECK(max_abs_diff(l * l.transpose(), a) < 1e-14 * a.norm());
  }
  Mat<double, 3, 3> lower_only = random_spd<3>(rng, 0.1);
  Mat<double, 3, 3> l_full, l_lower;
  CHECK_TRUE((cholesky_factor<double, 3>(lower_only, l_full)));
  lower_only(0, 2) = std::numeric_limits<double>::quiet_NaN();  // the upper triangle is not read
  CHECK_TRUE((cholesky_factor<double, 3>(lower_only, l_lower)));
  CHECK(max_abs_diff(l_full, l_lower) == 0.0);
  Mat<double, 2, 2> semi;
  semi << 1, 1, 1, 1;  // rank 1: the second pivot is zero (to round-off)
  Mat<double, 2, 2> l2;
  CHECK_FALSE((cholesky_factor<double, 2>(semi, l2)));
}

TEST(Linalg, SpdInverseRefusesAMatrixThatIsNotPositiveDefinite) {
  Mat<double, 3, 3> a = Mat<double, 3, 3>::Identity();
  a(2, 2) = -1.0;  // indefinite
  Mat<double, 3, 3> inv = Mat<double, 3, 3>::Zero();
  CHECK_FALSE((spd_inverse<double, 3>(a, inv)));
  CHECK_TRUE(inv.array().isNaN().all());  // cannot be used by mistake
  a(2, 2) = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE((spd_inverse<double, 3>(a, inv)));
  CHECK_FALSE((spd_inverse<double, 3>(Mat<double, 3, 3>::Zero().eval(), inv)));
}

TEST(Linalg, SpdInverseAgreesInFloat) {
  std::mt19937 rng(92);
  const Mat<double, 7, 7> a = random_spd<7>(rng, 0.5);
  Mat<float, 7, 7> inv;
  CHECK_TRUE((spd_inverse<float, 7>(a.cast<float>(), inv)));
  const Mat<double, 7, 7> lu = a.fullPivLu().inverse();
  CHECK(max_abs_diff(inv.cast<double>(), lu) < 1e-4 * lu.norm() * a.norm());
}

TEST(Linalg, AllFiniteMatchesIsFinitePerCoefficient) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const double big = std::numeric_limits<double>::max();
  const double candidates[] = {0.0, -0.0, 1.0, -3.5, big, -big, std::numeric_limits<double>::denorm_min(), nan, inf, -inf};
  for (double a : candidates) {
    for (double b : candidates) {
      for (double c : candidates) {
        const Vec<double, 3> v(a, b, c);
        const bool expected = std::isfinite(a) && std::isfinite(b) && std::isfinite(c);
        CHECK_EQUAL(expected, all_finite(v));
        Mat<double, 2, 3> m;
        m << a, b, c, 1, 2, 3;
        CHECK_EQUAL(expected, all_finite(m));
      }
    }
  }
  // A sum of the values themselves would overflow here; all_finite must not.
  CHECK_TRUE(all_finite(Vec<double, 7>::Constant(big).eval()));
  CHECK_FALSE(all_finite(Vec<float, 4>(1.0f, 2.0f, std::numeric_limits<float>::infinity(), 0.0f)));
}
