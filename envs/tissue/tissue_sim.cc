#include "envs/tissue/tissue_sim.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <mutex>
#include <string>

namespace surgym::envs::tissue {

// Simulated time the flat patch gets to settle: its particles then move < 0.1 mm/s.
constexpr int kSettleSteps = 2500;

struct TissueSim::Settled {
  ModelPtr
      model;  // as compiled: every TissueSim of the scene gets a copy (each toggles its grasps)
  std::vector<mjtNum> qpos, qvel, qacc_warmstart, mocap_pos, mocap_quat;
  std::vector<double> particle_z;
};

namespace {

ModelPtr load_scene(const std::string& xml) {
  // The VFS is a large struct (thousands of file slots): keep it off the stack.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  // 2.2.2 opens `filename` as given (the directory argument is not prepended) and files it
  // under its base name, which the scene's <include file="psm.xml"/> then finds.
  const std::string psm = std::string(SURGYM_MODELS_DIR) + "/tissue/psm.xml";
  if (mj_addFileVFS(vfs.get(), "", psm.c_str()) != 0)
    throw ModelError(psm + ": cannot read the PSM model");
  const char* name = "tissue.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0)
    throw ModelError("tissue.xml: cannot create an in-memory model file");
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), name)], xml.data(), xml.size());
  char error[1000] = "";
  mjModel* m = mj_loadXML(name, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (m == nullptr)
    throw ModelError(std::string("tissue scene: ") +
                     (error[0] ? error : "MuJoCo could not compile it"));
  return ModelPtr(m);
}

void sub3(const double* a, const double* b, double* out) {
  for (int k = 0; k < 3; ++k) out[k] = a[k] - b[k];
}
double dot3(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Squared distance from p to triangle abc (the closest-point regions of Ericson's Real-Time
// Collision Detection, 5.1.5).
double point_triangle_distance2(const double* p, const double* a, const double* b,
                                const double* c) {
  double ab[3], ac[3], ap[3], closest[3];
  sub3(b, a, ab);
  sub3(c, a, ac);
  sub3(p, a, ap);
  auto at = [&](double v, double w) {
    for (int k = 0; k < 3; ++k) closest[k] = a[k] + v * ab[k] + w * ac[k];
    double d[3];
    sub3(p, closest, d);
    return dot3(d, d);
  };
  const double d1 = dot3(ab, ap), d2 = dot3(ac, ap);
  if (d1 <= 0 && d2 <= 0) return at(0, 0);
  double bp[3];
  sub3(p, b, bp);
  const double d3 = dot3(ab, bp), d4 = dot3(ac, bp);
  if (d3 >= 0 && d4 <= d3) return at(1, 0);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return at(d1 / (d1 - d3), 0);
  double cp[3];
  sub3(p, c, cp);
  const double d5 = dot3(ab, cp), d6 = dot3(ac, cp);
  if (d6 >= 0 && d5 <= d6) return at(0, 1);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return at(0, d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return at(1 - w, w);
  }
  const double denom = 1 / (va + vb + vc);
  return at(vb * denom, vc * denom);
}

}  // namespace

TissueSim::TissueSim(const SceneConfig& config) : grid_(config.fat.grid) {
  // One compilation and one settling per distinct scene (the MJCF is the key): compiling takes
  // about 0.5 s, copying the compiled model a millisecond.
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const Settled>> cache;
  const std::string xml = tissue_scene_xml(config);
  {
    const std::lock_guard lock(mutex);
    if (auto it = cache.find(xml); it != cache.end()) settled_ = it->second;
  }
  model_ = settled_ ? ModelPtr(mj_copyModel(nullptr, settled_->model.get())) : load_scene(xml);
  if (!model_) throw ModelError("tissue scene: MuJoCo could not copy the compiled model");
  data_ = make_data(model_.get());
  grasp_body_ = require_id(model_.get(), mjOBJ_BODY, "grasp");
  grasp_mocap_ = model_->body_mocapid[grasp_body_];
  first_grasp_eq_ = require_id(model_.get(), mjOBJ_EQUALITY, "grasp_0_0");
  particle_body_.resize(static_cast<std::size_t>(grid_ * grid_));
  for (int i = 0; i < grid_; ++i)
    for (int j = 0; j < grid_; ++j)
      particle_body_[i * grid_ + j] = require_id(
          model_.get(), mjOBJ_BODY, "fat_" + std::to_string(i) + "_" + std::to_string(j));
  if (!settled_) {
    settle();
    const std::lock_guard lock(mutex);
    cache.emplace(xml, settled_);
  }
  reset();
}

TissueSim::~TissueSim() = default;

void TissueSim::settle() {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  mj_resetData(m, d);
  for (int k = 0; k < kSettleSteps; ++k) mj_step(m, d);
  auto s = std::make_shared<Settled>();
  s->model = ModelPtr(mj_copyModel(nullptr, m));
  s->qpos.assign(d->qpos, d->qpos + m->nq);
  s->qvel.assign(d->qvel, d->qvel + m->nv);
  s->qacc_warmstart.assign(d->qacc_warmstart, d->qacc_warmstart + m->nv);
  s->mocap_pos.assign(d->mocap_pos, d->mocap_pos + 3 * m->nmocap);
  s->mocap_quat.assign(d->mocap_quat, d->mocap_quat + 4 * m->nmocap);
  for (int b : particle_body_) s->particle_z.push_back(d->xpos[3 * b + 2]);
  settled_ = std::move(s);
}

void TissueSim::reset() {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  release();
  mj_resetData(m, d);
  const Settled& s = *settled_;
  std::copy(s.qpos.begin(), s.qpos.end(), d->qpos);
  std::copy(s.qvel.begin(), s.qvel.end(), d->qvel);
  std::copy(s.qacc_warmstart.begin(), s.qacc_warmstart.end(), d->qacc_warmstart);
  std::copy(s.mocap_pos.begin(), s.mocap_pos.end(), d->mocap_pos);
  std::copy(s.mocap_quat.begin(), s.mocap_quat.end(), d->mocap_quat);
  mj_forward(m, d);
}

bool TissueSim::step() {
  // MuJoCo's checks of qpos, qvel and qacc reset mjData when they find a bad value.
  auto bad = [this] {
    return data_->warning[mjWARN_BADQPOS].number + data_->warning[mjWARN_BADQVEL].number +
           data_->warning[mjWARN_BADQACC].number;
  };
  const int before = bad();
  mj_step(model_.get(), data_.get());
  return bad() == before;
}

const double* TissueSim::particle(int i, int j) const {
  return data_->xpos + 3 * particle_body_[i * grid_ + j];
}

double TissueSim::distance_to_fat(const double p[3], int* nearest) const {
  double best = 1e300;
  for (int i = 0; i + 1 < grid_; ++i)
    for (int j = 0; j + 1 < grid_; ++j) {
      const double *a = particle(i, j), *b = particle(i + 1, j), *c = particle(i + 1, j + 1),
                   *e = particle(i, j + 1);
      best = std::min(
          {best, point_triangle_distance2(p, a, b, c), point_triangle_distance2(p, a, c, e)});
    }
  if (nearest != nullptr) {
    double near2 = 1e300;
    for (int k = 0; k < grid_ * grid_; ++k) {
      double v[3];
      sub3(p, data_->xpos + 3 * particle_body_[k], v);
      if (dot3(v, v) < near2) {
        near2 = dot3(v, v);
        *nearest = k;
      }
    }
  }
  return std::max(0.0, std::sqrt(best) - Layout::kFatThickness / 2);
}

double TissueSim::fat_lift() const {
  double lift = 0;
  for (std::size_t k = 0; k < particle_body_.size(); ++k)
    lift = std::max(lift, data_->xpos[3 * particle_body_[k] + 2] - settled_->particle_z[k]);
  return lift;
}

void TissueSim::set_grasp_point(const double p[3]) {
  std::copy(p, p + 3, data_->mocap_pos + 3 * grasp_mocap_);
}

bool TissueSim::grasp() {
  if (grasped()) return true;
  const double* p = data_->mocap_pos + 3 * grasp_mocap_;
  int nearest = -1;
  if (distance_to_fat(p, &nearest) > kGraspDistance) return false;
  const int i = nearest / grid_, j = nearest % grid_;
  if (j == grid_ - 1) return false;  // a pinned particle: the attachment cannot be lifted
  // The equalities are grasp_I_J for the free rows, in order.
  const int eq = first_grasp_eq_ + i * (grid_ - 1) + j;
  // Held where it is: the anchor in the grasp body's frame (unrotated) and the particle's centre.
  const double* q = particle(i, j);
  mjtNum* e = model_->eq_data + mjNEQDATA * eq;
  for (int k = 0; k < 3; ++k) {
    e[k] = q[k] - p[k];
    e[3 + k] = 0;
  }
  model_->eq_active[eq] = 1;
  grasped_eq_ = eq;
  return true;
}

void TissueSim::release() {
  if (grasped_eq_ >= 0) model_->eq_active[grasped_eq_] = 0;
  grasped_eq_ = -1;
}

}  // namespace surgym::envs::tissue
