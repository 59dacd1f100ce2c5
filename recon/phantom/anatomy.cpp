#include "recon/phantom/anatomy.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

#include "common/error.h"

namespace pm::phantom {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

Eigen::Vector3d random_direction(Rng& rng) {
  Eigen::Vector3d d(rng.normal(), rng.normal(), rng.normal());
  return d.norm() > 1e-9 ? d.normalized() : Eigen::Vector3d::UnitZ();
}

Eigen::Matrix3d rotation_about_x(double deg) {
  return Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::UnitX()).toRotationMatrix();
}

// Uterus centreline (1 mm steps) and semi-axes at unit scale, in a frame with the os at 0.
struct UterusCore {
  geo::MatX3d C;
  Eigen::VectorXd a, b;
  double cap0, cap1;
};

UterusCore uterus_core(const UterusParams& p) {
  const double Lc = p.cervix_length_mm, Lb = p.body_length_mm, L = Lc + Lb;
  const int K = static_cast<int>(std::ceil(L)) + 1;
  const double ds = L / (K - 1);
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(p.lateral_tilt_deg * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix();
  UterusCore u;
  u.C.resize(K, 3);
  u.a.resize(K);
  u.b.resize(K);
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  for (int i = 0; i < K; ++i) {
    const double s = i * ds;
    // The flexion bends the axis over 30 mm around the isthmus (cervix-body junction).
    const double theta = (p.version_deg + p.flexion_deg * smoothstep((s - Lc + 12.0) / 30.0)) * kDeg;
    if (i > 0) x += ds * (tilt * Eigen::Vector3d(0, std::sin(theta), std::cos(theta)));
    u.C.row(i) = x.transpose();
    const double widen = smoothstep((s - 0.5 * Lc) / (0.5 * Lc + 0.75 * Lb));
    u.a[i] = p.cervix_half_depth + (p.fundus_half_depth - p.cervix_half_depth) * widen;
    u.b[i] = p.cervix_half_width + (p.fundus_half_width - p.cervix_half_width) * widen;
  }
  u.cap0 = 0.6 * p.cervix_half_depth;
  u.cap1 = 0.9 * p.fundus_half_depth;
  return u;
}

}  // namespace

const char* organ_name(Organ organ) {
  switch (organ) {
    case Organ::bladder: return "bladder";
    case Organ::uterus: return "uterus";
    case Organ::rectum: return "rectum";
  }
  return "?";
}

StarShape make_bladder(const BladderParams& p, const Eigen::Vector3d& dent_direction_world) {
  const Eigen::Matrix3d axes = rotation_about_x(p.tilt_deg);
  std::vector<RadialBump> bumps = p.asymmetries;
  // Trigone: the base funnels towards the urethral outlet, antero-inferior in the local frame.
  bumps.push_back({Eigen::Vector3d(0, std::sin(20 * kDeg), -std::cos(20 * kDeg)), p.trigone_height, 0.35});
  bumps.push_back({axes.transpose() * dent_direction_world, -p.dent_depth, p.dent_width});
  StarShape shape(p.centre, axes, p.shape_ratios, bumps);
  shape.scale(std::cbrt(p.target_volume_ml * 1000.0 / shape.volume()));
  return shape;
}

SweptTube make_uterus(const UterusParams& p) {
  UterusCore u = uterus_core(p);
  const double k = p.scale;
  geo::MatX3d C = (k * u.C).rowwise() + p.external_os.transpose();
  SweptTube tube(C, k * u.a, k * u.b, k * u.cap0, k * u.cap1);
  if (p.fibroid) {
    const int K = static_cast<int>(C.rows());
    const double s = (p.cervix_length_mm + p.fibroid_position * p.body_length_mm) / (p.cervix_length_mm + p.body_length_mm);
    const int i = std::clamp(static_cast<int>(std::lround(s * (K - 1))), 0, K - 1);
    const double psi = p.fibroid_angle_deg * kDeg;
    const Eigen::Vector3d dir = std::cos(psi) * tube.normal(i) + std::sin(psi) * tube.binormal(i);
    // Radius of the cross-section ellipse in that direction.
    const double a = tube.half_n(i), b = tube.half_b(i);
    const double rad = 1.0 / std::sqrt(std::pow(std::cos(psi) / a, 2) + std::pow(std::sin(psi) / b, 2));
    const double r = std::min(p.fibroid_radius_mm, 0.8 * rad);
    // The centre sits inside the wall so that half the fibroid protrudes.
    tube.add_bulge(C.row(i).transpose() + (rad - 0.5 * r) * dir, r, 3.0);
  }
  return tube;
}

SweptTube make_rectum(const RectumParams& p) {
  const auto radius_at = [&](double t) {  // t in [0, 1] from the anorectal junction upwards
    const double ampulla = 1.0 + p.ampulla_gain * std::exp(-std::pow((t - p.ampulla_position) / 0.2, 2));
    const double ripple = 1.0 + p.ripple * std::sin(2.0 * std::numbers::pi * 2.5 * t + p.ripple_phase);
    return p.base_radius_mm * ampulla * ripple;
  };
  const auto clamp_r = [](double r) { return std::clamp(r, 12.5, 25.0); };
  const double cap0 = 0.8 * clamp_r(radius_at(0.0)), cap1 = 0.8 * clamp_r(radius_at(1.0));
  const double arc = p.length_mm - cap0 - cap1;
  const int K = static_cast<int>(std::ceil(arc)) + 1;
  geo::MatX3d C(K, 3);
  Eigen::VectorXd a(K), b(K);
  const double yc = p.posterior_point.y() + p.curvature_radius_mm, zc = p.posterior_point.z();
  // The lateral wander lengthens the curve a little: shrink the angular span until the 3-D
  // length matches (a few fixed-point steps).
  double span = arc / p.curvature_radius_mm;
  for (int pass = 0; pass < 4; ++pass) {
    for (int i = 0; i < K; ++i) {
      const double t = static_cast<double>(i) / (K - 1);
      const double phi = span * (t - p.lower_fraction);
      const double x = p.posterior_point.x() + p.lateral_wander_mm * std::sin(2.0 * std::numbers::pi * t + p.wander_phase);
      C.row(i) << x, yc - p.curvature_radius_mm * std::cos(phi), zc + p.curvature_radius_mm * std::sin(phi);
    }
    double length = 0.0;
    for (int i = 0; i + 1 < K; ++i) length += (C.row(i + 1) - C.row(i)).norm();
    span *= arc / length;
  }
  for (int i = 0; i < K; ++i) {
    const double r = radius_at(static_cast<double>(i) / (K - 1));
    a[i] = clamp_r((1.0 - p.ellipticity) * r);
    b[i] = clamp_r((1.0 + p.ellipticity) * r);
  }
  return SweptTube(C, a, b, cap0, cap1);
}

AnatomyParams sample_anatomy(Rng& rng) {
  AnatomyParams p;
  // Bladder: filling log-uniform so that small and large fillings are equally common.
  BladderParams& bl = p.bladder;
  bl.target_volume_ml = std::exp(rng.uniform(std::log(55.0), std::log(480.0)));
  const double fill = (bl.target_volume_ml - 50.0) / 450.0;
  bl.shape_ratios = {1.0, rng.uniform(0.8, 0.95), 0.55 + 0.35 * fill + rng.uniform(-0.05, 0.05)};
  bl.tilt_deg = rng.uniform(-10.0, 15.0);
  bl.dent_depth = (0.25 - 0.17 * fill) * rng.uniform(0.7, 1.0);
  bl.dent_width = rng.uniform(0.45, 0.6);
  bl.trigone_height = rng.uniform(0.12, 0.25);
  for (int i = 0; i < 2; ++i) bl.asymmetries.push_back({random_direction(rng), rng.uniform(-0.06, 0.06), 0.6});
  // Semi-axes of the plain ellipsoid of that volume, to place the bladder on the pelvic floor.
  const double k = std::cbrt(bl.target_volume_ml * 1000.0 / (4.0 / 3.0 * std::numbers::pi * bl.shape_ratios.prod()));
  const Eigen::Vector3d semi = k * bl.shape_ratios;
  bl.centre = {rng.normal(0.0, 2.0), rng.normal(0.0, 4.0), 0.8 * semi.z()};

  // Uterus: behind the bladder, the os near the level of the bladder base.
  UterusParams& ut = p.uterus;
  ut.target_volume_ml = rng.uniform(42.0, 110.0);
  ut.external_os = {rng.normal(0.0, 3.0), bl.centre.y() - 0.95 * semi.y() - rng.uniform(5.0, 15.0),
                    bl.centre.z() - 0.6 * semi.z() + rng.uniform(-5.0, 10.0)};
  const bool retroverted = rng.uniform() < 0.2;
  ut.version_deg = retroverted ? rng.uniform(-35.0, -5.0) : rng.uniform(20.0, 60.0);
  ut.flexion_deg = retroverted ? rng.uniform(-30.0, 10.0) : rng.uniform(0.0, 50.0);
  ut.lateral_tilt_deg = std::clamp(rng.normal(0.0, 8.0), -15.0, 15.0);
  ut.cervix_length_mm = rng.uniform(25.0, 32.0);
  ut.body_length_mm = rng.uniform(38.0, 50.0);
  ut.cervix_half_depth = rng.uniform(10.0, 13.0);
  ut.cervix_half_width = rng.uniform(11.0, 14.0);
  ut.fundus_half_depth = rng.uniform(14.0, 19.0);
  ut.fundus_half_width = rng.uniform(21.0, 27.0);
  ut.fibroid = rng.uniform() < 0.25;
  ut.fibroid_position = rng.uniform(0.3, 0.9);
  ut.fibroid_angle_deg = rng.uniform(0.0, 360.0);
  ut.fibroid_radius_mm = rng.uniform(7.0, 14.0);
  // Scale for the target volume; the fibroid's extra few mL are left out of the estimate.
  ut.scale = 1.0;
  ut.scale = std::cbrt(ut.target_volume_ml * 1000.0 / make_uterus(ut).volume_estimate());

  // A full bladder tips the uterus back: rotate it posteriorly about the os (5 degree steps)
  // until its axis stays clear of the undented bladder by 40% of its half-thickness.
  BladderParams undented = bl;
  undented.dent_depth = 0.0;
  const StarShape plain_bladder = make_bladder(undented, Eigen::Vector3d::UnitZ());
  ut.sampled_version_deg = ut.version_deg;
  const auto uterus_clear = [&] {
    const SweptTube tube = make_uterus(ut);
    for (Eigen::Index i = 0; i < tube.centreline().rows(); ++i)
      if (plain_bladder.value(tube.centreline().row(i).transpose()) < 0.4 * tube.half_n(static_cast<int>(i))) return false;
    return true;
  };
  // An anteverted uterus is tipped at most to upright; the organ separation does the rest.
  const double most_tipped = retroverted ? ut.version_deg - 20.0 : std::min(ut.version_deg, 0.0);
  while (!uterus_clear() && ut.version_deg - 5.0 >= most_tipped) ut.version_deg -= 5.0;

  // Rectum: behind the lower uterus (cervix and isthmus), along the sacral curve.
  RectumParams& re = p.rectum;
  re.length_mm = rng.uniform(100.0, 160.0);
  re.curvature_radius_mm = rng.uniform(70.0, 110.0);
  re.base_radius_mm = rng.uniform(13.0, 19.0);
  double back = ut.external_os.y();
  {
    const SweptTube tube = make_uterus(ut);
    for (Eigen::Index i = 0; i < tube.centreline().rows(); ++i)
      if (tube.centreline()(i, 2) < ut.external_os.z() + 40.0)
        back = std::min(back, tube.centreline()(i, 1) - tube.half_n(static_cast<int>(i)));
  }
  re.posterior_point = {rng.normal(0.0, 3.0), back - re.base_radius_mm - rng.uniform(5.0, 20.0),
                        ut.external_os.z() + rng.uniform(5.0, 25.0)};
  re.lower_fraction = rng.uniform(0.35, 0.55);
  re.ampulla_gain = rng.uniform(0.0, 0.35);
  re.ampulla_position = rng.uniform(0.2, 0.4);
  re.ripple = rng.uniform(0.0, 0.08);
  re.ripple_phase = rng.uniform(0.0, 2.0 * std::numbers::pi);
  re.ellipticity = rng.uniform(0.0, 0.1);
  re.lateral_wander_mm = rng.uniform(2.0, 6.0);
  re.wander_phase = rng.uniform(0.0, 2.0 * std::numbers::pi);
  return p;
}

std::array<std::unique_ptr<Implicit>, 3> make_organs(const AnatomyParams& p) {
  auto uterus = std::make_unique<SweptTube>(make_uterus(p.uterus));
  // The dent faces the middle of the uterine body.
  const geo::MatX3d& C = uterus->centreline();
  const Eigen::Vector3d body = C.row((2 * C.rows()) / 3).transpose();
  Eigen::Vector3d dent = body - p.bladder.centre;
  dent = dent.norm() > 1e-9 ? dent.normalized() : Eigen::Vector3d::UnitZ();
  std::array<std::unique_ptr<Implicit>, 3> organs;
  organs[0] = std::make_unique<StarShape>(make_bladder(p.bladder, dent));
  organs[1] = std::move(uterus);
  organs[2] = std::make_unique<SweptTube>(make_rectum(p.rectum));
  return organs;
}

namespace {
Json vec_json(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }
}  // namespace

Json to_json(const AnatomyParams& p) {
  Json j = Json::object();
  Json& b = j["bladder"];
  b = Json::object();
  b["target_volume_ml"] = p.bladder.target_volume_ml;
  b["centre_mm"] = vec_json(p.bladder.centre);
  b["shape_ratios_lr_ap_si"] = vec_json(p.bladder.shape_ratios);
  b["tilt_deg"] = p.bladder.tilt_deg;
  b["dent_depth"] = p.bladder.dent_depth;
  b["dent_width"] = p.bladder.dent_width;
  b["trigone_height"] = p.bladder.trigone_height;
  Json& u = j["uterus"];
  u = Json::object();
  u["target_volume_ml"] = p.uterus.target_volume_ml;
  u["external_os_mm"] = vec_json(p.uterus.external_os);
  u["version_deg"] = p.uterus.version_deg;
  u["sampled_version_deg"] = p.uterus.sampled_version_deg;
  u["flexion_deg"] = p.uterus.flexion_deg;
  u["lateral_tilt_deg"] = p.uterus.lateral_tilt_deg;
  u["cervix_length_mm"] = p.uterus.cervix_length_mm * p.uterus.scale;
  u["body_length_mm"] = p.uterus.body_length_mm * p.uterus.scale;
  u["fundus_width_mm"] = 2.0 * p.uterus.fundus_half_width * p.uterus.scale;
  u["fundus_depth_mm"] = 2.0 * p.uterus.fundus_half_depth * p.uterus.scale;
  u["cervix_diameter_mm"] = 2.0 * p.uterus.cervix_half_width * p.uterus.scale;
  u["scale"] = p.uterus.scale;
  u["fibroid"] = p.uterus.fibroid;
  if (p.uterus.fibroid) {
    u["fibroid_position"] = p.uterus.fibroid_position;
    u["fibroid_angle_deg"] = p.uterus.fibroid_angle_deg;
    u["fibroid_radius_mm"] = p.uterus.fibroid_radius_mm;
  }
  Json& r = j["rectum"];
  r = Json::object();
  r["length_mm"] = p.rectum.length_mm;
  r["curvature_radius_mm"] = p.rectum.curvature_radius_mm;
  r["posterior_point_mm"] = vec_json(p.rectum.posterior_point);
  r["lower_fraction"] = p.rectum.lower_fraction;
  r["base_radius_mm"] = p.rectum.base_radius_mm;
  r["ampulla_gain"] = p.rectum.ampulla_gain;
  r["ampulla_position"] = p.rectum.ampulla_position;
  r["ripple"] = p.rectum.ripple;
  r["ellipticity"] = p.rectum.ellipticity;
  r["lateral_wander_mm"] = p.rectum.lateral_wander_mm;
  return j;
}

}  // namespace pm::phantom
