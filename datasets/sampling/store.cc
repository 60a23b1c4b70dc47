#include "datasets/sampling/store.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "datasets/io/frame_file.h"
#include "datasets/io/mw_layout.h"
#include "datasets/io/robomimic.h"
#include "plex/core/error.h"

namespace plex::datasets {
namespace {

namespace fs = std::filesystem;

// env_args.env_name (robomimic) or metadata.task / env_name (mw); "" if absent. A null or other
// non-string value counts as absent (the caller then names the task after the file). JSON that
// does not parse is an error naming where it came from: the task name would silently change.
std::string TaskFromJson(const std::string& json, const std::string& where) {
  if (json.empty()) return "";
  nlohmann::json n = nlohmann::json::parse(json, nullptr, /*allow_exceptions=*/false);
  if (n.is_discarded()) throw plex::UserError(where + ": not valid JSON: '" + json.substr(0, 60) + "'");
  for (const char* k : {"env_name", "task"})
    if (n.is_object() && n.contains(k) && n[k].is_string()) return n[k].get<std::string>();
  return "";
}

std::string CameraName(const std::string& key) {
  if (key == "observations") return "corner";
  const std::string suffix = "_image";
  if (key.size() > suffix.size() && key.compare(key.size() - suffix.size(), suffix.size(), suffix) == 0)
    return key.substr(0, key.size() - suffix.size());
  return key;
}

// A lazy store reads windows from the file's frame file when there is one. One that is stale,
// corrupt or lacks a key the config reads is an error, not a quiet fall back to HDF5: that
// would hide a tenfold slower path, or a damaged file, from the person who built it.
std::unique_ptr<FrameFile> OpenFrameFile(const std::string& path, const std::vector<std::string>& keys,
                                         const std::vector<std::string>& names, const std::vector<int64_t>& lengths) {
  const std::string frames = FrameFilePath(path);
  std::error_code ec;
  if (!fs::exists(frames, ec)) return nullptr;
  auto f = std::make_unique<FrameFile>(frames);
  f->CheckSource(path, names, lengths);
  for (const auto& key : keys) {
    if (f->KeyIndex(key) >= 0) continue;
    std::string held, asked;
    for (const auto& k : f->header().keys) held += (held.empty() ? "" : ", ") + k;
    for (const auto& k : keys) asked += (asked.empty() ? "" : ",") + k;
    throw plex::UserError(frames + ": holds the image keys " + held + ", not " + key +
                          ", which the dataset config reads; rebuild it with `plex frames --data " + path +
                          " --cameras " + asked + "` (or delete it to read frames from the HDF5 file)");
  }
  return f;
}

}  // namespace

TrajectoryStore::~TrajectoryStore() = default;

std::shared_ptr<TrajectoryStore> TrajectoryStore::Load(const DatasetConfig& config) {
  config.Validate("dataset '" + config.path + "'");
  std::shared_ptr<TrajectoryStore> s(new TrajectoryStore());
  s->config_ = config;
  const std::vector<std::string> files = DatasetFiles(config.path);
  std::error_code ec;
  for (const auto& f : files) s->LoadFile(f);
  if (s->trajs_.empty()) throw plex::UserError(config.path + ": no trajectories selected");
  std::ostringstream id;
  id << "modality=" << config.modality << ";filter=" << config.filter_key << ";task=" << config.task << ";keys=";
  for (const auto& k : s->config_.image_keys) id << k << ",";
  for (const auto& k : s->config_.proprio_keys) id << k << ",";
  for (const auto& f : files) {
    const auto size = fs::file_size(f, ec);
    const auto mtime = fs::last_write_time(f, ec).time_since_epoch().count();
    id << ";" << fs::path(f).filename().string() << ":" << size << ":" << mtime;
  }
  for (const auto& t : s->trajs_) id << ";" << t.name << "=" << t.length;
  s->identity_ = id.str();
  return s;
}

std::shared_ptr<TrajectoryStore> TrajectoryStore::FromEpisodes(const std::vector<Episode>& episodes,
                                                               const DatasetConfig& config, const std::string& task) {
  std::shared_ptr<TrajectoryStore> s(new TrajectoryStore());
  s->config_ = config;
  s->config_.lazy = false;
  if (s->config_.image_keys.empty()) s->config_.image_keys = {"corner_image"};
  if (s->config_.proprio_keys.empty()) s->config_.proprio_keys = {"proprio"};
  std::ostringstream id;
  id << "memory:" << task << ":" << config.modality;
  for (const auto& e : episodes) {
    Episode copy = e;
    s->AddEpisode(std::move(copy), task, "(memory)", -1, 0);
    id << ";" << e.name << "=" << e.length;
  }
  s->identity_ = id.str();
  return s;
}

void TrajectoryStore::LoadFile(const std::string& path) {
  DatasetConfig& c = config_;
  std::string format = c.format;
  if (format == "auto") format = IsMwLayout(path) ? "mw" : "robomimic";
  if (c.image_keys.empty()) c.image_keys = {format == "mw" ? "observations" : "corner_image"};
  if (c.proprio_keys.empty()) c.proprio_keys = {format == "mw" ? "proprio_states" : "proprio"};
  const bool video = c.modality == "video";
  const int reader = static_cast<int>(reader_kind_.size());
  if (format == "mw") {
    if (c.image_keys != std::vector<std::string>{"observations"})
      throw plex::UserError(path + ": the Meta-World layout has one image key, 'observations'");
    auto r = std::make_unique<MwLayoutReader>(path);
    std::string task = c.task.empty() ? TaskFromJson(r->metadata(), path + ": metadata") : c.task;
    if (task.empty()) task = fs::path(path).stem().string();
    for (size_t i = 0; i < r->size(); ++i) {
      Episode e = r->Read(i, !c.lazy);
      if (video) {
        e.actions = LowDim{};
        e.lowdim.clear();
      }
      AddEpisode(std::move(e), task, path, reader, i);
    }
    reader_kind_.push_back(1);
    reader_slot_.push_back(mw_.size());
    std::vector<int64_t> lengths;
    for (size_t i = 0; i < r->size(); ++i) lengths.push_back(r->length(i));
    frame_files_.push_back(c.lazy ? OpenFrameFile(path, c.image_keys, r->names(), lengths) : nullptr);
    mw_.push_back(std::move(r));
    return;
  }
  auto r = std::make_unique<RobomimicReader>(path);
  std::string task = c.task.empty() ? TaskFromJson(r->info().env_args, path + ": data attribute env_args") : c.task;
  if (task.empty()) task = fs::path(path).stem().string();
  ReadOptions o;
  o.image_keys = c.image_keys;
  if (!video) o.lowdim_keys = c.proprio_keys;
  o.require_actions = !video;
  o.read_images = !c.lazy;
  std::vector<size_t> indices;
  if (c.filter_key.empty()) {
    for (size_t i = 0; i < r->size(); ++i) indices.push_back(i);
  } else {
    indices = r->MaskIndices(c.filter_key);
  }
  std::vector<size_t> train, valid;
  if (c.split == "file") {
    train = r->MaskIndices("train");
    valid = r->MaskIndices("valid");
  }
  for (size_t i : indices) {
    Episode e = r->Read(i, o);
    if (video) e.actions = LowDim{};
    AddEpisode(std::move(e), task, path, reader, i);
    trajs_.back().file_train = std::count(train.begin(), train.end(), i) > 0;
    trajs_.back().file_valid = std::count(valid.begin(), valid.end(), i) > 0;
  }
  reader_kind_.push_back(0);
  reader_slot_.push_back(rm_.size());
  std::vector<std::string> names;
  std::vector<int64_t> lengths;
  for (const auto& d : r->info().demos) {
    names.push_back(d.name);
    lengths.push_back(d.num_samples);
  }
  frame_files_.push_back(c.lazy ? OpenFrameFile(path, c.image_keys, names, lengths) : nullptr);
  rm_.push_back(std::move(r));
}

void TrajectoryStore::AddEpisode(Episode&& e, const std::string& task, const std::string& source, int reader,
                                 size_t index) {
  const std::string where = source + ": " + e.name;
  const DatasetConfig& c = config_;
  if (cameras_.empty()) {
    if (!c.camera_names.empty() && c.camera_names.size() != c.image_keys.size())
      throw plex::UserError("dataset '" + c.path + "': camera_names has " + std::to_string(c.camera_names.size()) +
                            " entries, image_keys " + std::to_string(c.image_keys.size()));
    for (size_t k = 0; k < c.image_keys.size(); ++k)
      cameras_.push_back(c.camera_names.empty() ? CameraName(c.image_keys[k]) : c.camera_names[k]);
  }
  // a window needs a frame to show (the sampler reads frame length - 1); the Robomimic reader
  // refuses empty demos itself, this covers every other source
  if (e.length < 1) throw plex::UserError(where + ": an empty trajectory (0 steps); remove it from the file");
  StoredTrajectory t;
  t.task = task;
  t.source = source;
  t.name = e.name;
  t.length = e.length;
  t.reader = reader;
  t.reader_index = index;
  for (const auto& key : c.image_keys) {
    auto it = e.images.find(key);
    if (it == e.images.end()) throw plex::UserError(where + ": missing image key 'obs/" + key + "'");
    const ImageSeq& im = it->second;
    if (height_ == 0) {
      height_ = im.height;
      width_ = im.width;
    } else if (im.height != height_ || im.width != width_) {
      throw plex::UserError(where + ": obs/" + key + ": images are " + std::to_string(im.height) + "x" +
                            std::to_string(im.width) + ", earlier ones " + std::to_string(height_) + "x" +
                            std::to_string(width_));
    }
    if (!c.lazy) {
      if (im.frames() != e.length) throw plex::UserError(where + ": obs/" + key + ": frames missing");
      t.frames.push_back(std::move(e.images[key].data));
      t.frames.back().shrink_to_fit();
    }
  }
  // proprio: the low-dim keys concatenated in config order
  int64_t P = 0;
  bool has_proprio = !e.lowdim.empty();
  for (const auto& key : c.proprio_keys) {
    auto it = e.lowdim.find(key);
    if (it == e.lowdim.end()) {
      has_proprio = false;
      break;
    }
    P += it->second.dim;
  }
  if (has_proprio && P > 0) {
    t.proprio.resize(static_cast<size_t>(e.length * P));
    int64_t off = 0;
    for (const auto& key : c.proprio_keys) {
      const LowDim& v = e.lowdim.at(key);
      for (int64_t s = 0; s < e.length; ++s)
        for (int64_t d = 0; d < v.dim; ++d) t.proprio[s * P + off + d] = static_cast<float>(v.data[s * v.dim + d]);
      off += v.dim;
    }
  } else {
    P = 0;
  }
  if (proprio_dim_ < 0)
    proprio_dim_ = P;
  else if (proprio_dim_ != P)
    throw plex::UserError(where + ": proprio has " + std::to_string(P) + " dims, earlier trajectories " +
                          std::to_string(proprio_dim_));
  const int64_t A = e.actions.dim;
  if (action_dim_ < 0)
    action_dim_ = A;
  else if (action_dim_ != A)
    throw plex::UserError(where + ": actions have " + std::to_string(A) + " dims, earlier trajectories " +
                          std::to_string(action_dim_));
  t.actions.assign(e.actions.data.begin(), e.actions.data.end());
  // rewards as stored: the sampler's return convention (datasets/io/returns.h) is applied there
  if (static_cast<int64_t>(e.rewards.size()) == e.length && e.length > 0) t.rewards = std::move(e.rewards);
  t.has_success_flags = static_cast<int64_t>(e.successes.size()) == e.length && e.length > 0;
  for (int64_t s = 0; s < static_cast<int64_t>(e.successes.size()); ++s)
    if (e.successes[s]) t.success_steps.push_back(s);
  total_frames_ += t.length;
  trajs_.push_back(std::move(t));
}

void TrajectoryStore::CopyFrames(size_t t, size_t cam, int64_t start, int64_t count, uint8_t* out) const {
  const StoredTrajectory& tr = trajs_.at(t);
  const int64_t fb = height_ * width_ * 3;
  if (!config_.lazy) {
    std::memcpy(out, tr.frames.at(cam).data() + start * fb, static_cast<size_t>(count * fb));
    return;
  }
  if (const FrameFile* f = frame_files_.at(tr.reader).get()) {
    // one pread into `out`, no lock (the key was checked when the store was loaded)
    f->ReadFrames(tr.reader_index, static_cast<size_t>(f->KeyIndex(config_.image_keys[cam])), start, count, out);
    return;
  }
  if (reader_kind_.at(tr.reader) == 0)
    rm_[reader_slot_[tr.reader]]->ReadFrames(tr.reader_index, config_.image_keys[cam], start, count, out);
  else
    mw_[reader_slot_[tr.reader]]->ReadFrames(tr.reader_index, start, count, out);
}

const uint8_t* TrajectoryStore::Frame(size_t t, size_t cam, int64_t step) const {
  if (config_.lazy) return nullptr;
  return trajs_.at(t).frames.at(cam).data() + step * height_ * width_ * 3;
}

int64_t TrajectoryStore::ResidentBytes() const {
  int64_t b = 0;
  for (const auto& t : trajs_) {
    for (const auto& f : t.frames) b += static_cast<int64_t>(f.capacity());
    b += static_cast<int64_t>((t.proprio.capacity() + t.actions.capacity()) * sizeof(float) +
                              t.rewards.capacity() * sizeof(double) + t.success_steps.capacity() * sizeof(int64_t));
  }
  return b;
}

std::string TrajectoryStore::Identity() const { return identity_; }

}  // namespace plex::datasets
