// Small MJCF scenes for the OCT tests: a flat wall at a known distance from a probe on the
// world z axis, a patch of wall with a polyp, and a tube of ring meshes like the colon
// generator's.
#pragma once

#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

#include "envs/core/mujoco_model.h"
#include "envs/oct/oct_scanner.h"

namespace surgym::envs::oct::testing {

// A box whose face y = distance faces the probe (axis z through the origin, angle 0 along +x:
// A-line alines / 4 hits it at normal incidence), tilted by `tilt` about the z axis around the
// point (0, distance, 0). Group 0; a body "probe" with a group-1 sheath geom at the origin.
inline std::string wall_scene(double distance, double tilt = 0) {
  std::ostringstream xml;
  xml.precision(17);
  const double c = std::cos(tilt / 2), s = std::sin(tilt / 2);
  xml << "<mujoco><worldbody>"
      << "<body name='wall' pos='0 " << distance << " 0' quat='" << c << " 0 0 " << s << "'>"
      << "<geom name='wall' type='box' pos='0 0.01 0' size='0.05 0.01 0.05'/></body>"
      << "<body name='probe'><geom name='sheath' type='cylinder' size='0.00175 0.01' "
         "group='1'/></body>"
      << "</worldbody></mujoco>";
  return xml.str();
}

// The wall at `distance` with a polyp: a sphere of radius `polyp_radius` standing out of it by
// `height` towards the probe, centred on the A-line at angle pi / 2 (+y).
inline std::string polyp_scene(double distance, double polyp_radius, double height) {
  std::ostringstream xml;
  xml.precision(17);
  const double centre = distance - height + polyp_radius;
  xml << "<mujoco><worldbody>"
      << "<geom name='wall' type='box' pos='0 " << distance + 0.01 << " 0' size='0.05 0.01 0.05'/>"
      << "<geom name='polyp' type='sphere' pos='0 " << centre << " 0' size='" << polyp_radius
      << "'/></worldbody></mujoco>";
  return xml.str();
}

// A straight tube along z of `rings` ring meshes (inline vertices, `around` x `along` quads
// each, two triangles per quad, the radius wavy like haustral folds), one body per ring.
inline std::string tube_scene(int rings, double radius, double ring_length, int around, int along) {
  std::ostringstream xml;
  xml.precision(9);
  xml << "<mujoco><asset>";
  for (int r = 0; r < rings; ++r) {
    xml << "<mesh name='ring" << r << "' vertex='";
    for (int j = 0; j <= along; ++j) {
      const double z = ring_length * j / along;
      const double fold = 1 - 0.08 * std::sin(std::numbers::pi * j / along);
      for (int i = 0; i < around; ++i) {
        const double phi = 2 * std::numbers::pi * i / around;
        xml << radius * fold * std::cos(phi) << ' ' << radius * fold * std::sin(phi) << ' ' << z
            << ' ';
      }
    }
    xml << "' face='";
    for (int j = 0; j < along; ++j)
      for (int i = 0; i < around; ++i) {
        const int a = j * around + i, b = j * around + (i + 1) % around;
        xml << a << ' ' << b << ' ' << b + around << ' ' << a << ' ' << b + around << ' '
            << a + around << ' ';
      }
    xml << "'/>";
  }
  xml << "</asset><worldbody>";
  for (int r = 0; r < rings; ++r)
    xml << "<body name='ring" << r << "' pos='0 0 " << r * ring_length << "'><geom type='mesh' "
        << "mesh='ring" << r << "'/></body>";
  xml << "</worldbody></mujoco>";
  return xml.str();
}

// A compiled scene with its data after mj_forward.
struct Scene {
  explicit Scene(const std::string& xml)
      : model(load_model_string(xml, "oct_test.xml")), data(make_data(model.get())) {
    mj_forward(model.get(), data.get());
  }
  ModelPtr model;
  DataPtr data;
};

// The probe on the world z axis at the origin, angle 0 along +x.
inline ProbePose origin_probe() { return {{0, 0, 0}, {0, 0, 1}, {1, 0, 0}}; }

}  // namespace surgym::envs::oct::testing
