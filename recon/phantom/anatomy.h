// The random anatomy of one phantom subject: parameters of the three organs, drawn from the
// literature ranges in docs/phantom.md, and the implicit shapes built from them.
//
// World frame: RAS+ mm (x to the patient's right, y anterior, z superior). The origin is near
// the bladder neck. Angles in degrees.
//   bladder  StarShape: ellipsoid flattened at low filling, a dome dent towards the uterus, a
//            trigone bulge towards the outlet (antero-inferior), small asymmetries; scaled to
//            its target volume.
//   uterus   SweptTube along a flexed centreline from the external os: cervix, then the body
//            widening to the fundus (pear); ante- or retroverted, ante- or retroflexed, a small
//            lateral tilt, optionally a fibroid bulge; scaled isotropically about the os to its
//            target volume.
//   rectum   SweptTube along a circular arc in the sagittal plane concave anteriorly (the sacral
//            curve) with a little lateral wander; radius distended at the ampulla.
// Positions are only a first guess: phantom.cpp moves organs apart until they do not overlap.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "common/json.h"
#include "common/rng.h"
#include "recon/phantom/star_shape.h"
#include "recon/phantom/swept_tube.h"

namespace pm::phantom {

enum class Organ { bladder = 0, uterus = 1, rectum = 2 };
inline constexpr std::array<Organ, 3> kOrgans{Organ::bladder, Organ::uterus, Organ::rectum};
const char* organ_name(Organ organ);

struct BladderParams {
  double target_volume_ml = 200;
  Eigen::Vector3d centre{0, 0, 30};
  Eigen::Vector3d shape_ratios{1, 0.9, 0.8};  // relative semi-axes: left-right, AP, SI
  double tilt_deg = 0;                        // rotation about the left-right axis
  double dent_depth = 0.15;                   // relative, towards the uterus
  double dent_width = 0.5;
  double trigone_height = 0.2;                // relative bulge towards the outlet
  std::vector<RadialBump> asymmetries;
};

struct UterusParams {
  double target_volume_ml = 70;
  Eigen::Vector3d external_os{0, -40, 10};
  double version_deg = 40;       // cervix axis from superior towards anterior; < 0 retroverted
  double sampled_version_deg = 40;  // as drawn, before a full bladder tipped the uterus back
  double flexion_deg = 20;       // body relative to cervix, > 0 towards anterior
  double lateral_tilt_deg = 0;   // about the AP axis
  double cervix_length_mm = 28, body_length_mm = 45;  // centreline, before volume scaling
  double cervix_half_depth = 11, cervix_half_width = 12;
  double fundus_half_depth = 16, fundus_half_width = 24;
  double scale = 1;              // isotropic factor that gives the target volume
  bool fibroid = false;
  double fibroid_position = 0.6;  // along the body, 0..1
  double fibroid_angle_deg = 0;   // around the centreline, 0 = anterior
  double fibroid_radius_mm = 10;
};

struct RectumParams {
  double length_mm = 130;          // centreline arc plus caps
  double curvature_radius_mm = 90;
  Eigen::Vector3d posterior_point{0, -80, 20};  // deepest point of the sacral curve
  double lower_fraction = 0.45;    // share of the arc below the deepest point
  double base_radius_mm = 16;
  double ampulla_gain = 0.2, ampulla_position = 0.3;
  double ripple = 0.05, ripple_phase = 0;
  double ellipticity = 0.05;       // lateral half-axis (1 + e) r, AP (1 - e) r
  double lateral_wander_mm = 4, wander_phase = 0;
};

struct AnatomyParams {
  BladderParams bladder;
  UterusParams uterus;
  RectumParams rectum;
};

AnatomyParams sample_anatomy(Rng& rng);

StarShape make_bladder(const BladderParams& p, const Eigen::Vector3d& dent_direction_world);
SweptTube make_uterus(const UterusParams& p);
SweptTube make_rectum(const RectumParams& p);

// The three shapes, the bladder's dent aimed at the uterus body. Index by int(Organ).
std::array<std::unique_ptr<Implicit>, 3> make_organs(const AnatomyParams& p);

Json to_json(const AnatomyParams& p);

}  // namespace pm::phantom
