#include "envs/tissue/tissue_scene.h"

#include <cmath>
#include <numbers>
#include <sstream>

namespace surgym::envs::tissue {
namespace {

// How far the kidney's poles bend towards its hilum, as a fraction of its width.
constexpr double kBend = 0.3;

// Contacts act on the particles alone: spheres of 0.4 spacing keep the sheet between them from
// sagging through the tumour (the skin rests up to ~2 mm above what it lies on).
double contact_radius(int n) { return 0.4 * Layout::kFatSize / (n - 1); }

// Skin vertices per particle spacing: the rendered fat is a bilinear refinement of the particle
// grid (each skin vertex bound to up to four particles), smooth enough for the camera without
// simulating more particles.
constexpr int kSkinRefine = 2;

// The kidney, in its own frame (long axis x, hilum +y; the geom turns it): an ellipsoid bent
// towards its hilum and indented there.
void write_kidney_mesh(std::ostringstream& x) {
  constexpr int kRings = 14, kSegments = 28;
  const double a = Layout::kKidneyLong, b = Layout::kKidneyWide, c = Layout::kKidneyTall;
  x << "    <mesh name=\"kidney\" vertex=\"";
  // Poles on the long axis, rings around it.
  auto vertex = [&](double u, double v) {
    const double px = a * std::cos(u), r = std::sin(u);
    double py = b * r * std::cos(v), pz = c * r * std::sin(v);
    const double along = px / a;
    py += kBend * b * along * along;  // the poles bend towards the hilum
    if (py > 0) py -= 0.35 * b * std::exp(-along * along / 0.12) * (py / b);  // the hilum
    x << px << ' ' << py << ' ' << pz << ' ';
  };
  vertex(0, 0);
  for (int i = 1; i < kRings; ++i)
    for (int j = 0; j < kSegments; ++j)
      vertex(std::numbers::pi * i / kRings, 2 * std::numbers::pi * j / kSegments);
  vertex(std::numbers::pi, 0);
  x << "\" face=\"";
  const int last = 1 + (kRings - 1) * kSegments;
  auto ring = [&](int i, int j) { return 1 + (i - 1) * kSegments + (j % kSegments); };
  for (int j = 0; j < kSegments; ++j) x << 0 << ' ' << ring(1, j + 1) << ' ' << ring(1, j) << ' ';
  for (int i = 1; i < kRings - 1; ++i)
    for (int j = 0; j < kSegments; ++j) {
      x << ring(i, j) << ' ' << ring(i, j + 1) << ' ' << ring(i + 1, j) << ' ';
      x << ring(i, j + 1) << ' ' << ring(i + 1, j + 1) << ' ' << ring(i + 1, j) << ' ';
    }
  for (int j = 0; j < kSegments; ++j)
    x << last << ' ' << ring(kRings - 1, j) << ' ' << ring(kRings - 1, j + 1) << ' ';
  x << "\"/>\n";
}

// Height of the kidney's upper surface at world (x, y) (the bent ellipsoid, without the hilum,
// which only lowers it), or its centre height off its footprint.
double kidney_top(double wx, double wy) {
  const double along = wy / Layout::kKidneyLong;
  const double across = (wx - kBend * Layout::kKidneyWide * along * along) / Layout::kKidneyWide;
  const double inside = 1 - along * along - across * across;
  return Layout::kKidneyCentre[2] + (inside > 0 ? Layout::kKidneyTall * std::sqrt(inside) : 0);
}

// Particle (i, j)'s start: on a regular grid over the kidney, a few millimetres above its
// surface, so the patch settles from a nearly draped shape (it would slide off from a flat one).
void particle_position(int n, int i, int j, double p[3]) {
  const double spacing = Layout::kFatSize / (n - 1);
  p[0] = -Layout::kFatSize / 2 + i * spacing;
  p[1] = -Layout::kFatSize / 2 + j * spacing;
  p[2] = kidney_top(p[0], p[1]) + contact_radius(n) + 0.004;
}

void write_fat_bodies(std::ostringstream& x, const FatParameters& f) {
  const int n = f.grid;
  const double particle_mass = f.mass / (n * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double p[3];
      particle_position(n, i, j, p);
      x << "    <body name=\"fat_" << i << '_' << j << "\" pos=\"" << p[0] << ' ' << p[1] << ' '
        << p[2] << "\">\n";
      // The attachment row has no joints: pinned where it starts.
      if (j != n - 1)
        for (const char* axis : {"1 0 0", "0 1 0", "0 0 1"})
          x << "      <joint type=\"slide\" axis=\"" << axis << "\" damping=\"" << f.damping
            << "\" group=\"" << kHiddenGroup << "\"/>\n";
      x << "      <geom class=\"fat\" size=\"" << contact_radius(n) << "\" mass=\"" << particle_mass
        << "\" friction=\"" << f.friction << " 0.005 0.0001\"/>\n";
      x << "      <site name=\"fat_" << i << '_' << j << "\" group=\"" << kHiddenGroup << "\"/>\n";
      x << "    </body>\n";
    }
}

void write_fat_springs(std::ostringstream& x, const FatParameters& f) {
  const int n = f.grid;
  auto spring = [&](int i0, int j0, int i1, int j1, double k) {
    if (i1 >= n || j1 >= n || i1 < 0 || k <= 0) return;
    x << "    <spatial stiffness=\"" << k << "\" group=\"" << kHiddenGroup << "\"><site site=\"fat_"
      << i0 << '_' << j0 << "\"/><site site=\"fat_" << i1 << '_' << j1 << "\"/></spatial>\n";
  };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      spring(i, j, i + 1, j, f.stiffness);
      spring(i, j, i, j + 1, f.stiffness);
      spring(i, j, i + 1, j + 1, f.stiffness / 2);
      spring(i, j, i - 1, j + 1, f.stiffness / 2);
      spring(i, j, i + 2, j, f.bend_stiffness);
      spring(i, j, i, j + 2, f.bend_stiffness);
    }
}

// Two layers of a refined grid (top and bottom faces, each vertex bound bilinearly to the
// particles around it); `inflate` pushes them apart to the fat's thickness.
void write_fat_skin(std::ostringstream& x, const FatParameters& f) {
  const int n = f.grid, m = (n - 1) * kSkinRefine + 1;
  x << "    <skin name=\"fat\" material=\"fat\" inflate=\"" << Layout::kFatThickness / 2
    << "\" group=\"" << kFatSkinGroup << "\" vertex=\"";
  // Each skin vertex bilinear in the particles' start positions, as its bones weigh them.
  for (int layer = 0; layer < 2; ++layer)
    for (int a = 0; a < m; ++a)
      for (int b = 0; b < m; ++b) {
        const int i = std::min(a / kSkinRefine, n - 2), j = std::min(b / kSkinRefine, n - 2);
        const double u = double(a) / kSkinRefine - i, v = double(b) / kSkinRefine - j;
        double p00[3], p10[3], p01[3], p11[3];
        particle_position(n, i, j, p00);
        particle_position(n, i + 1, j, p10);
        particle_position(n, i, j + 1, p01);
        particle_position(n, i + 1, j + 1, p11);
        for (int k = 0; k < 3; ++k)
          x << (1 - u) * (1 - v) * p00[k] + u * (1 - v) * p10[k] + (1 - u) * v * p01[k] +
                   u * v * p11[k]
            << ' ';
      }
  x << "\" face=\"";
  auto id = [&](int layer, int a, int b) { return layer * m * m + a * m + b; };
  for (int a = 0; a + 1 < m; ++a)
    for (int b = 0; b + 1 < m; ++b) {
      // Top faces counter-clockwise seen from +z, bottom ones the other way.
      x << id(0, a, b) << ' ' << id(0, a + 1, b) << ' ' << id(0, a + 1, b + 1) << ' ';
      x << id(0, a, b) << ' ' << id(0, a + 1, b + 1) << ' ' << id(0, a, b + 1) << ' ';
      x << id(1, a, b) << ' ' << id(1, a + 1, b + 1) << ' ' << id(1, a + 1, b) << ' ';
      x << id(1, a, b) << ' ' << id(1, a, b + 1) << ' ' << id(1, a + 1, b + 1) << ' ';
    }
  x << "\">\n";
  // Bones: each particle, with the skin vertices whose bilinear cell corner it is.
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double p[3];
      particle_position(n, i, j, p);
      std::ostringstream ids, weights;
      for (int a = std::max(0, (i - 1) * kSkinRefine + 1);
           a <= std::min(m - 1, (i + 1) * kSkinRefine - 1); ++a)
        for (int b = std::max(0, (j - 1) * kSkinRefine + 1);
             b <= std::min(m - 1, (j + 1) * kSkinRefine - 1); ++b) {
          const double wu = 1 - std::abs(double(a) / kSkinRefine - i);
          const double wv = 1 - std::abs(double(b) / kSkinRefine - j);
          for (int layer = 0; layer < 2; ++layer) {
            ids << id(layer, a, b) << ' ';
            weights << wu * wv << ' ';
          }
        }
      x << "      <bone body=\"fat_" << i << '_' << j << "\" bindpos=\"" << p[0] << ' ' << p[1]
        << ' ' << p[2] << "\" bindquat=\"1 0 0 0\" vertid=\"" << ids.str() << "\" vertweight=\""
        << weights.str() << "\"/>\n";
    }
  x << "    </skin>\n";
}

void write_anatomy(std::ostringstream& x) {
  // The spinal column: vertebral bodies along y, medial to the kidney (+x).
  const double sx = Layout::kSpineX, sz = Layout::kSpineZ;
  for (int k = -4; k <= 4; ++k)
    x << "    <geom name=\"vertebra_" << k + 4
      << "\" class=\"bone\" type=\"cylinder\" size=\"0.016 "
      << "0.011\" pos=\"" << sx << ' ' << 0.026 * k << ' ' << sz << "\" zaxis=\"0 1 0\"/>\n";
  // Two ribs from the column arching laterally (-x) over the kidney's upper pole (+y).
  for (int r = 0; r < 2; ++r) {
    const double ry = Layout::kRibY + 0.022 * r;
    const double pts[4][3] = {{sx, ry, sz + 0.01},
                              {0.04, ry + 0.01, 0.07},
                              {0.0, ry + 0.015, 0.08},
                              {-0.035, ry + 0.02, 0.07}};
    for (int s = 0; s < 3; ++s)
      x << "    <geom name=\"rib_" << r << '_' << s << "\" class=\"bone\" type=\"capsule\" "
        << "size=\"0.005\" fromto=\"" << pts[s][0] << ' ' << pts[s][1] << ' ' << pts[s][2] << ' '
        << pts[s + 1][0] << ' ' << pts[s + 1][1] << ' ' << pts[s + 1][2] << "\"/>\n";
  }
}

}  // namespace

std::string tissue_scene_xml(const SceneConfig& config) {
  const FatParameters& f = config.fat;
  const int n = f.grid;
  std::ostringstream x;
  x.precision(9);
  x << "<mujoco model=\"tissue_retraction\">\n"
    << "  <compiler angle=\"radian\"/>\n"
    // 2 ms steps; the EE moves 0.5 mm per step, slow for the fat's springs.
    << "  <option timestep=\"0.002\" gravity=\"0 0 -9.81\" cone=\"pyramidal\"/>\n"
    << "  <size njmax=\"" << 12 * n * n + 200 << "\" nconmax=\"" << 3 * n * n + 50 << "\"/>\n"
    << "  <visual><global offwidth=\"640\" offheight=\"640\"/><quality shadowsize=\"1024\"/>"
    << "<headlight ambient=\"0.35 0.35 0.35\" diffuse=\"0.5 0.5 0.5\"/></visual>\n"
    << "  <default>\n"
    // Fat particles collide with the organs and the instrument, never with each other.
    << "    <default class=\"fat\"><geom type=\"sphere\" contype=\"2\" conaffinity=\"1\" "
    << "condim=\"3\" group=\"" << kHiddenGroup << "\" rgba=\"0.9 0.8 0.4 1\"/></default>\n"
    << "    <default class=\"organ\"><geom contype=\"1\" conaffinity=\"2\" condim=\"3\"/>"
    << "</default>\n"
    << "    <default class=\"bone\"><geom contype=\"0\" conaffinity=\"0\" "
    << "material=\"bone\"/></default>\n"
    << "  </default>\n"
    << "  <asset>\n"
    << "    <texture name=\"bed\" type=\"2d\" builtin=\"flat\" rgb1=\"0.55 0.3 0.28\" "
    << "width=\"8\" height=\"8\"/>\n"
    << "    <material name=\"bed\" texture=\"bed\" specular=\"0.1\"/>\n"
    << "    <material name=\"kidney\" rgba=\"0.55 0.12 0.1 1\" specular=\"0.3\" "
    << "shininess=\"0.4\"/>\n"
    // Tumour exposure finds the tumour by this hue (tumour_exposure.h).
    << "    <material name=\"tumour\" rgba=\"0.15 0.75 0.2 1\" specular=\"0.2\"/>\n"
    << "    <material name=\"fat\" rgba=\"0.93 0.78 0.35 1\" specular=\"0.25\" "
       "shininess=\"0.3\"/>\n"
    << "    <material name=\"bone\" rgba=\"0.9 0.88 0.8 1\" specular=\"0.1\"/>\n";
  write_kidney_mesh(x);
  x << "  </asset>\n  <worldbody>\n"
    << "    <light pos=\"0 -0.1 0.4\" dir=\"0 0.25 -1\" diffuse=\"0.6 0.6 0.6\"/>\n"
    << "    <geom name=\"bed\" class=\"organ\" type=\"plane\" size=\"0.25 0.25 0.01\" "
    << "material=\"bed\"/>\n"
    << "    <geom name=\"kidney\" class=\"organ\" type=\"mesh\" mesh=\"kidney\" pos=\""
    << Layout::kKidneyCentre[0] << ' ' << Layout::kKidneyCentre[1] << ' '
    << Layout::kKidneyCentre[2] << "\" axisangle=\"0 0 1 " << -std::numbers::pi / 2
    << "\" material=\"kidney\"/>\n"
    << "    <geom name=\"tumour\" class=\"organ\" type=\"sphere\" size=\"" << Layout::kTumourRadius
    << "\" pos=\"" << Layout::kTumourCentre[0] << ' ' << Layout::kTumourCentre[1] << ' '
    << Layout::kTumourCentre[2] << "\" material=\"tumour\"/>\n"
    << "    <camera name=\"front\" pos=\"" << Layout::kCameraPos[0] << ' ' << Layout::kCameraPos[1]
    << ' ' << Layout::kCameraPos[2] << "\" fovy=\"" << Layout::kCameraFovy
    << "\" mode=\"targetbody\" target=\"tumour_mark\"/>\n"
    << "    <camera name=\"side\" pos=\"-0.2 -0.14 0.16\" fovy=\"45\" mode=\"targetbody\" "
    << "target=\"tumour_mark\"/>\n"
    << "    <body name=\"tumour_mark\" pos=\"" << Layout::kTumourCentre[0] << ' '
    << Layout::kTumourCentre[1] << ' ' << Layout::kTumourCentre[2]
    << "\"/>\n"
    // The shaft's zero-joint direction (the RCM frame's -z) points 45 deg down towards the fat.
    << "    <site name=\"psm_rcm\" pos=\"" << Layout::kRcmPos[0] << ' ' << Layout::kRcmPos[1] << ' '
    << Layout::kRcmPos[2] << "\" axisangle=\"1 0 0 " << std::numbers::pi / 4 << "\" group=\""
    << kHiddenGroup << "\"/>\n"
    << "    <site name=\"target\" pos=\"" << Layout::kTarget[0] << ' ' << Layout::kTarget[1] << ' '
    << Layout::kTarget[2] << "\" size=\"0.003\" rgba=\"0.2 0.4 1 0.6\" group=\"" << kHiddenGroup
    << "\"/>\n";
  if (config.anatomy) write_anatomy(x);
  write_fat_bodies(x, f);
  // The grasp's anchor, moved with the jaw tip (mocap: the equality holds the particle to it).
  x << "    <body name=\"grasp\" mocap=\"true\" pos=\"" << Layout::kTarget[0] << ' '
    << Layout::kTarget[1] << ' ' << Layout::kTarget[2] << "\"/>\n";
  x << "    <include file=\"psm.xml\"/>\n";
  x << "  </worldbody>\n  <tendon>\n";
  write_fat_springs(x, f);
  x << "  </tendon>\n  <equality>\n";
  // The grasp: the jaw holds one particle where it was when the jaw closed (tissue_sim.h). Nearly
  // hard: a soft constraint's force scales with the particle's small mass, and the springs of a
  // stretched patch would pull the particle centimetres out of the jaw.
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n - 1; ++j)
      x << "    <connect name=\"grasp_" << i << '_' << j << "\" body1=\"grasp\" body2=\"fat_" << i
        << '_' << j << "\" anchor=\"0 0 0\" active=\"false\" solref=\"0.004 1\" "
        << "solimp=\"0.9999 0.9999 0.001\"/>\n";
  x << "  </equality>\n  <asset>\n";
  write_fat_skin(x, f);
  x << "  </asset>\n</mujoco>\n";
  return x.str();
}

}  // namespace surgym::envs::tissue
