#include "envs/core/camera_rig.h"

#include "envs/core/mujoco_util.h"
#include "plex/core/error.h"

namespace plex::envs {

void CameraRig::SetViews(mjModel* m, const std::vector<std::string>& cameras, int image_size,
                         const std::vector<std::string>& known) {
  if (image_size <= 0 || image_size > 2048)
    throw plex::UserError(label_ + ": image_size " + std::to_string(image_size) + " is outside 1..2048");
  ids_.clear();
  for (const auto& c : cameras) {
    const int id = mj_name2id(m, mjOBJ_CAMERA, c.c_str());
    if (id < 0) {
      std::string names;
      for (const auto& n : known) names += (names.empty() ? "" : ", ") + n;
      throw plex::UserError(label_ + ": unknown camera '" + c + "' (cameras: " + names + ")");
    }
    ids_.push_back(id);
  }
  size_ = image_size;
  renderer_ = std::make_unique<Renderer>(m, image_size, image_size);
}

void CameraRig::Observe(mjModel* m, mjData* d, std::vector<Image>* out) {
  if (!renderer_) return;
  out->resize(ids_.size());
  for (size_t c = 0; c < ids_.size(); ++c) renderer_->Render(m, d, ids_[c], size_, size_, &(*out)[c]);
}

Image CameraRig::Render(mjModel* m, mjData* d, const std::string& camera, int height, int width) {
  const int id = RequireId(m, mjOBJ_CAMERA, camera, label_);
  Image img;
  if (renderer_ && width <= size_ && height <= size_) {
    renderer_->Render(m, d, id, width, height, &img);
    return img;
  }
  if (!display_ || display_w_ < width || display_h_ < height) {
    display_.reset();
    display_ = std::make_unique<Renderer>(m, width, height);
    display_w_ = width, display_h_ = height;
  }
  display_->Render(m, d, id, width, height, &img);
  return img;
}

std::vector<double> FlatSimState(const mjModel* m, const mjData* d) {
  std::vector<double> s;
  s.reserve(1 + m->nq + m->nv + m->na + 7 * m->nmocap);
  s.push_back(d->time);
  s.insert(s.end(), d->qpos, d->qpos + m->nq);
  s.insert(s.end(), d->qvel, d->qvel + m->nv);
  s.insert(s.end(), d->act, d->act + m->na);
  s.insert(s.end(), d->mocap_pos, d->mocap_pos + 3 * m->nmocap);
  s.insert(s.end(), d->mocap_quat, d->mocap_quat + 4 * m->nmocap);
  return s;
}

}  // namespace plex::envs
