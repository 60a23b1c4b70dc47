#include "datasets/io/mw_layout.h"

#include <algorithm>
#include <sstream>

#include "plex/core/error.h"

namespace plex::datasets {
namespace {

[[noreturn]] void Fail(const std::string& where, const std::string& why) { throw plex::UserError(where + ": " + why); }

// Trailing number of a name ("traj_12" -> 12), -1 if none.
int64_t TrailingNumber(const std::string& s) {
  size_t i = s.size();
  while (i > 0 && s[i - 1] >= '0' && s[i - 1] <= '9') --i;
  if (i == s.size()) return -1;
  return std::stoll(s.substr(i, 18));
}

void BgrToRgb(uint8_t* p, size_t pixels) {
  for (size_t i = 0; i < pixels; ++i) std::swap(p[3 * i], p[3 * i + 2]);
}

}  // namespace

bool IsMwLayout(const std::string& path) {
  h5::Handle f = h5::OpenFile(path, false);
  if (h5::Exists(f.id(), "data")) return false;
  for (const auto& c : h5::Children(f.id()))
    if (h5::IsGroup(f.id(), c) && h5::Exists(f.id(), c + "/observations")) return true;
  return false;
}

MwLayoutReader::MwLayoutReader(const std::string& path) : path_(path) {
  file_ = h5::OpenFile(path, false);
  metadata_ = h5::ReadStringAttr(file_.id(), "metadata", path).value_or("");
  for (const auto& c : h5::Children(file_.id()))
    if (h5::IsGroup(file_.id(), c)) names_.push_back(c);
  std::sort(names_.begin(), names_.end(), [](const std::string& a, const std::string& b) {
    const int64_t x = TrailingNumber(a), y = TrailingNumber(b);
    return x != y ? x < y : a < b;
  });
  if (names_.empty()) Fail(path, "no trajectory groups at the root (expected the PLEX Meta-World layout)");
  for (const auto& n : names_) {
    const std::string where = path + ": " + n;
    h5::Handle g = h5::OpenGroup(file_.id(), n, where);
    h5::Handle obs = h5::OpenDataset(g.id(), "observations", where);
    const auto info = h5::Info(obs.id());
    if (info.dtype != "uint8" || info.shape.size() != 4 || info.shape[3] != 3)
      Fail(where + ": observations", "dtype " + info.dtype + " with " + std::to_string(info.shape.size()) +
                                         " dims, expected uint8 images [T,H,W,3]");
    // T >= 1, and frames the file can hold: else T * H * W * 3 overflows on made-up dimensions
    if (info.shape[0] < 1) Fail(where + ": observations", "no frames: a trajectory needs at least one step");
    h5::CheckPlausibleSize(info, where + ": observations");
    if (height_ == 0) {
      height_ = info.shape[1];
      width_ = info.shape[2];
    } else if (info.shape[1] != height_ || info.shape[2] != width_) {
      Fail(where + ": observations", "images are " + std::to_string(info.shape[1]) + "x" +
                                         std::to_string(info.shape[2]) + ", earlier trajectories " +
                                         std::to_string(height_) + "x" + std::to_string(width_));
    }
    const int64_t T = info.shape[0];
    for (const char* key : {"proprio_states", "actions", "rewards", "terminals", "full_states", "states", "successes",
                            "infos/goal", "infos/success"}) {
      if (!h5::Exists(g.id(), key)) {
        if (std::string(key) == "proprio_states" || std::string(key) == "actions")
          Fail(where, std::string("missing key '") + key + "'");
        continue;
      }
      h5::Handle ds = h5::OpenDataset(g.id(), key, where);
      const auto ki = h5::Info(ds.id());
      if (ki.shape.empty() || ki.shape[0] != T)
        Fail(where + ": " + key, "has " + std::to_string(ki.shape.empty() ? 0 : ki.shape[0]) +
                                     " rows, observations has " + std::to_string(T));
    }
    lengths_.push_back(T);
  }
}

Episode MwLayoutReader::Read(size_t i, bool read_images) const {
  const std::string& n = names_.at(i);
  const std::string where = path_ + ": " + n;
  h5::Quiet();
  h5::Handle g = h5::OpenGroup(file_.id(), n, where);
  Episode e;
  e.name = n;
  e.length = lengths_[i];
  auto lowdim = [&](const std::string& key, LowDim* out) {
    h5::Handle ds = h5::OpenDataset(g.id(), key, where);
    const auto info = h5::Info(ds.id());
    if (info.shape.size() > 2) Fail(where + ": " + key, "expected [T] or [T,D] values");
    out->dim = info.shape.size() == 2 ? info.shape[1] : 1;
    h5::ReadRowsDouble(ds.id(), 0, e.length, &out->data, where + ": " + key);
  };
  auto flags = [&](const std::string& key, std::vector<uint8_t>* out) {
    LowDim v;
    lowdim(key, &v);
    // [T, k] flags would make a per-step array of k * T entries
    if (v.dim != 1) Fail(where + ": " + key, "has " + std::to_string(v.dim) + " columns, expected one flag per step");
    out->resize(v.data.size());
    for (size_t t = 0; t < v.data.size(); ++t) (*out)[t] = v.data[t] != 0;
  };
  ImageSeq& im = e.images["observations"];
  im.height = height_;
  im.width = width_;
  if (read_images) {
    im.data.resize(static_cast<size_t>(e.length * im.frame_bytes()));
    ReadFrames(i, 0, e.length, im.data.data());
  }
  lowdim("proprio_states", &e.lowdim["proprio_states"]);
  lowdim("actions", &e.actions);
  if (h5::Exists(g.id(), "rewards")) {
    LowDim r;
    lowdim("rewards", &r);
    if (r.dim != 1)
      Fail(where + ": rewards", "has " + std::to_string(r.dim) + " columns, expected one reward per step");
    e.rewards = r.data;
  }
  if (h5::Exists(g.id(), "terminals")) flags("terminals", &e.dones);
  if (h5::Exists(g.id(), "successes"))
    flags("successes", &e.successes);
  else if (h5::Exists(g.id(), "infos/success"))
    flags("infos/success", &e.successes);
  if (h5::Exists(g.id(), "full_states"))
    lowdim("full_states", &e.states);
  else if (h5::Exists(g.id(), "states"))
    lowdim("states", &e.states);
  if (h5::Exists(g.id(), "infos/goal")) lowdim("infos/goal", &e.lowdim["goal"]);
  e.ep_meta = h5::ReadStringAttr(g.id(), "metadata", where).value_or("");
  return e;
}

void MwLayoutReader::ReadFrames(size_t i, int64_t start, int64_t count, uint8_t* out) const {
  const std::string where = path_ + ": " + names_.at(i) + ": observations";
  h5::Quiet();
  h5::Handle ds = h5::OpenDataset(file_.id(), names_[i] + "/observations", where);
  h5::ReadRowsUInt8(ds.id(), start, count, out, where);
  BgrToRgb(out, static_cast<size_t>(count * height_ * width_));
}

std::string MwLayoutReader::Inspect() const {
  std::ostringstream os;
  int64_t total = 0;
  for (auto l : lengths_) total += l;
  os << path_ << ": PLEX Meta-World layout (images stored BGR, read as RGB)\n";
  os << "trajectories: " << names_.size() << "  steps: " << total << "  images " << height_ << "x" << width_ << "\n";
  os << "metadata: " << (metadata_.empty() ? "(none)" : metadata_) << "\n";
  h5::Handle g = h5::OpenGroup(file_.id(), names_[0], path_);
  os << "keys (" << names_[0] << "):\n";
  std::vector<std::string> keys;
  for (const auto& c : h5::Children(g.id())) {
    if (h5::IsGroup(g.id(), c)) {
      h5::Handle sub = h5::OpenGroup(g.id(), c, path_);
      for (const auto& s : h5::Children(sub.id())) keys.push_back(c + "/" + s);
    } else {
      keys.push_back(c);
    }
  }
  for (const auto& k : keys) {
    h5::Handle ds = h5::OpenDataset(g.id(), k, path_);
    const auto info = h5::Info(ds.id());
    os << "  " << k << "  (";
    for (size_t j = 0; j < info.shape.size(); ++j) os << (j ? ", " : "") << info.shape[j];
    os << ")  " << info.dtype << (info.filters.empty() ? "" : "  " + info.filters) << "\n";
  }
  os << "lengths:";
  for (size_t i = 0; i < std::min<size_t>(names_.size(), 20); ++i) os << " " << names_[i] << "=" << lengths_[i];
  if (names_.size() > 20) os << " ...";
  os << "\n";
  return os.str();
}

}  // namespace plex::datasets
