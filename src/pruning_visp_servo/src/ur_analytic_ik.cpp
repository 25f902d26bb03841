#include "pruning_visp_servo/ur_analytic_ik.h"

#include <algorithm>
#include <cmath>

namespace pruning_visp_servo {
namespace {

constexpr double kAlpha[6] = {M_PI / 2, 0.0, 0.0, M_PI / 2, -M_PI / 2, 0.0};

// Standard DH link transform Rz(theta) Tz(d) Tx(a) Rx(alpha).
Eigen::Isometry3d DhLink(double theta, double d, double a, double alpha) {
  const double ct = std::cos(theta), st = std::sin(theta);
  const double ca = std::cos(alpha), sa = std::sin(alpha);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() << ct, -st * ca, st * sa,  //
      st, ct * ca, -ct * sa,            //
      0.0, sa, ca;
  t.translation() << a * ct, a * st, d;
  return t;
}

double Wrap(double angle) {
  angle = std::remainder(angle, 2.0 * M_PI);
  return angle <= -M_PI ? angle + 2.0 * M_PI : angle;
}

}  // namespace

Eigen::Isometry3d UrDhFk(const UrDhParameters& dh, const Vector6d& q) {
  const double d[6] = {dh.d1, 0.0, 0.0, dh.d4, dh.d5, dh.d6};
  const double a[6] = {0.0, dh.a2, dh.a3, 0.0, 0.0, 0.0};
  Eigen::Isometry3d baseMtool = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 6; ++i) baseMtool = baseMtool * DhLink(q[i], d[i], a[i], kAlpha[i]);
  return baseMtool;
}

int UrAnalyticIk(const UrDhParameters& dh, const Eigen::Isometry3d& baseMtool0, double q6_hint,
                 std::array<Vector6d, 8>* solutions, double singular_threshold) {
  const Eigen::Matrix3d& r = baseMtool0.linear();
  const Eigen::Vector3d& p = baseMtool0.translation();
  const Eigen::Vector3d z6 = r.col(2);
  // Wrist centre (origin of frame 5): p05 . z1 = d4 with z1 = (s1, -c1, 0).
  const Eigen::Vector3d p05 = p - dh.d6 * z6;
  const double radius = std::hypot(p05.x(), p05.y());
  if (radius < std::abs(dh.d4) || radius < 1e-12) return 0;
  const double phi = std::atan2(p05.y(), p05.x());
  const double psi = std::asin(std::clamp(dh.d4 / radius, -1.0, 1.0));
  const double theta1_candidates[2] = {phi + psi, phi + M_PI - psi};
  int count = 0;
  for (double theta1 : theta1_candidates) {
    const double s1 = std::sin(theta1), c1 = std::cos(theta1);
    const Eigen::Vector3d z1(s1, -c1, 0.0);
    const double c5 = std::clamp(z6.dot(z1), -1.0, 1.0);
    const double theta5_base = std::acos(c5);
    for (double theta5 : {theta5_base, -theta5_base}) {
      const double s5 = std::sin(theta5);
      // z1 seen in frame 6 is (c6 s5, -s6 s5, c5).
      double theta6 = q6_hint;
      if (std::abs(s5) > singular_threshold) {
        const Eigen::Vector3d w = r.transpose() * z1;
        theta6 = std::atan2(-w.y() / s5, w.x() / s5);
      }
      // Planar 3R chain (joints 2, 3, 4 about z1) in frame 1.
      const Eigen::Isometry3d t01 = DhLink(theta1, dh.d1, 0.0, kAlpha[0]);
      const Eigen::Isometry3d t45 = DhLink(theta5, dh.d5, 0.0, kAlpha[4]);
      const Eigen::Isometry3d t56 = DhLink(theta6, dh.d6, 0.0, kAlpha[5]);
      const Eigen::Isometry3d t14 = t01.inverse() * baseMtool0 * (t45 * t56).inverse();
      const double px = t14.translation().x(), py = t14.translation().y();
      const double c3 = (px * px + py * py - dh.a2 * dh.a2 - dh.a3 * dh.a3) / (2.0 * dh.a2 * dh.a3);
      if (c3 > 1.0 + 1e-9 || c3 < -1.0 - 1e-9) continue;  // out of reach for this branch
      const double theta3_base = std::acos(std::clamp(c3, -1.0, 1.0));
      const double theta234 = std::atan2(t14.linear()(1, 0), t14.linear()(0, 0));
      for (double theta3 : {theta3_base, -theta3_base}) {
        const double theta2 = std::atan2(py, px) - std::atan2(dh.a3 * std::sin(theta3),
                                                              dh.a2 + dh.a3 * std::cos(theta3));
        const double theta4 = theta234 - theta2 - theta3;
        Vector6d& q = (*solutions)[count++];
        q << Wrap(theta1), Wrap(theta2), Wrap(theta3), Wrap(theta4), Wrap(theta5), Wrap(theta6);
      }
    }
  }
  return count;
}

}  // namespace pruning_visp_servo
