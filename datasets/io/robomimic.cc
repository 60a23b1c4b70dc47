#include "datasets/io/robomimic.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <sstream>

#include "plex/core/error.h"
#include "plex/core/files.h"

namespace plex::datasets {
namespace {

[[noreturn]] void Fail(const std::string& where, const std::string& why) { throw plex::UserError(where + ": " + why); }

std::string ShapeString(const std::vector<int64_t>& s) {
  std::string out = "(";
  for (size_t i = 0; i < s.size(); ++i) out += (i ? ", " : "") + std::to_string(s[i]);
  if (s.size() == 1) out += ",";
  return out + ")";
}

void AddKeys(hid_t group, const std::string& prefix, DemoInfo* d, bool nested_ok, const std::string& dw) {
  for (const auto& name : h5::Children(group)) {
    const std::string rel = prefix + name;
    if (h5::IsGroup(group, name)) {
      if (nested_ok && (name == "obs" || name == "next_obs")) {
        h5::Handle g = h5::OpenGroup(group, name, rel);
        AddKeys(g.id(), rel + "/", d, false, dw);
      } else {
        d->other_groups.push_back(rel);
      }
      continue;
    }
    H5O_info_t oinfo;
    if (H5Oget_info_by_name2(group, name.c_str(), &oinfo, H5O_INFO_BASIC, H5P_DEFAULT) < 0) {
      // the link exists but leads nowhere: a soft link to a missing path, or an external link
      // to a missing file; the data behind it is gone, so say so instead of skipping the key
      H5L_info_t linfo;
      std::string target = "its target is missing";
      const bool external =
          H5Lget_info(group, name.c_str(), &linfo, H5P_DEFAULT) >= 0 && linfo.type == H5L_TYPE_EXTERNAL;
      if (external && linfo.u.val_size > 0 && linfo.u.val_size < (1u << 16)) {
        std::vector<char> val(linfo.u.val_size);
        const char *file = nullptr, *object = nullptr;
        if (H5Lget_val(group, name.c_str(), val.data(), val.size(), H5P_DEFAULT) >= 0 &&
            H5Lunpack_elink_val(val.data(), val.size(), nullptr, &file, &object) >= 0 && file && object)
          target = "to " + std::string(file) + ":" + object + ", which is missing";
      }
      Fail(dw + ": " + rel, std::string("a dangling ") + (external ? "external" : "soft") + " link (" + target + ")");
    }
    if (oinfo.type != H5O_TYPE_DATASET) continue;  // a named datatype
    hid_t ds = H5Dopen2(group, name.c_str(), H5P_DEFAULT);
    if (ds < 0) Fail(dw + ": " + rel, "cannot open the dataset");
    h5::Handle h(ds);
    const auto info = h5::Info(ds);
    h5::CheckPlausibleSize(info, dw + ": " + rel);
    d->keys.push_back({rel, info.shape, info.dtype, info.filters, info.chunked});
  }
}

}  // namespace

int64_t DemoNumber(const std::string& name) {
  if (name.rfind("demo_", 0) != 0 || name.size() == 5) return -1;
  int64_t n = 0;
  for (size_t i = 5; i < name.size(); ++i) {
    if (name[i] < '0' || name[i] > '9') return -1;
    if (n > (INT64_MAX - 9) / 10) return -1;  // more digits than an int64 holds: not a demo
    n = n * 10 + (name[i] - '0');
  }
  return n;
}

const KeyInfo* DemoInfo::Find(const std::string& path) const {
  for (const auto& k : keys)
    if (k.path == path) return &k;
  return nullptr;
}

int64_t RobomimicInfo::SumSamples() const {
  int64_t s = 0;
  for (const auto& d : demos) s += d.num_samples;
  return s;
}

RobomimicReader::RobomimicReader(const std::string& path) : path_(path) {
  file_ = h5::OpenFile(path, /*write=*/false);
  info_.path = path;
  h5::Handle data = h5::OpenGroup(file_.id(), "data", path + ": group 'data'");
  for (const auto& a : h5::AttrNames(data.id())) info_.data_attrs[a] = h5::AttrToString(data.id(), a);
  const std::string where = path + ": data";
  if (auto t = h5::ReadIntAttr(data.id(), "total", where)) {
    info_.has_total = true;
    info_.total = *t;
  }
  info_.env_args = h5::ReadStringAttr(data.id(), "env_args", where).value_or("");

  for (const auto& name : h5::Children(data.id())) {
    const int64_t n = DemoNumber(name);
    if (n < 0) {
      info_.other_children.push_back(name);
      continue;
    }
    if (!h5::IsGroup(data.id(), name)) Fail(where + "/" + name, "is not a group (a demo is a group of datasets)");
    DemoInfo d;
    d.name = name;
    d.number = n;
    const std::string dw = path + ": " + name;
    h5::Handle g = h5::OpenGroup(data.id(), name, dw);
    for (const auto& a : h5::AttrNames(g.id())) d.attrs[a] = h5::AttrToString(g.id(), a);
    AddKeys(g.id(), "", &d, true, dw);
    const auto ns = h5::ReadIntAttr(g.id(), "num_samples", dw);
    if (!ns) {
      // robomimic requires it; fall back to len(actions) only to name the problem precisely
      Fail(dw, "missing attribute 'num_samples'" +
                   std::string(
                       d.Find("actions")
                           ? " (actions has " +
                                 std::to_string(d.Find("actions")->shape.empty() ? 0 : d.Find("actions")->shape[0]) +
                                 " rows)"
                           : ""));
    }
    if (*ns <= 0)
      Fail(dw, "num_samples = " + std::to_string(*ns) +
                   ", expected >= 1 (a demo needs at least one step; remove the empty demo)");
    d.num_samples = *ns;
    for (const auto& k : d.keys) {
      if (k.shape.empty()) Fail(dw + ": " + k.path, "scalar dataset, expected one row per step");
      if (k.shape[0] != d.num_samples)
        Fail(dw + ": " + k.path, "has " + std::to_string(k.shape[0]) + " rows but num_samples = " +
                                     std::to_string(d.num_samples) + " (shape " + ShapeString(k.shape) + ")");
    }
    info_.demos.push_back(std::move(d));
  }
  std::sort(info_.demos.begin(), info_.demos.end(),
            [](const DemoInfo& a, const DemoInfo& b) { return a.number < b.number; });
  if (info_.demos.empty()) {
    std::string others;
    for (const auto& c : info_.other_children) others += (others.empty() ? "" : ", ") + c;
    Fail(where, "no demo_N groups (entries: " + (others.empty() ? std::string("none") : others) + ")");
  }
  if (info_.has_total && info_.total != info_.SumSamples())
    Fail(where, "attribute total = " + std::to_string(info_.total) + " but the demos' num_samples sum to " +
                    std::to_string(info_.SumSamples()) + " (" + std::to_string(info_.demos.size()) + " demos)");

  if (h5::Exists(file_.id(), "mask")) {
    h5::Handle m = h5::OpenGroup(file_.id(), "mask", path + ": mask");
    for (const auto& name : h5::Children(m.id())) {
      if (h5::IsGroup(m.id(), name)) continue;
      h5::Handle ds = h5::OpenDataset(m.id(), name, path + ": mask/" + name);
      auto values = h5::ReadStrings(ds.id(), path + ": mask/" + name);
      for (const auto& v : values)
        if (IndexOf(v) < 0) Fail(path + ": mask/" + name, "lists '" + v + "', which is not a demo of this file");
      info_.masks[name] = std::move(values);
    }
  }
}

int64_t RobomimicReader::IndexOf(const std::string& demo) const {
  for (size_t i = 0; i < info_.demos.size(); ++i)
    if (info_.demos[i].name == demo) return static_cast<int64_t>(i);
  return -1;
}

std::vector<size_t> RobomimicReader::MaskIndices(const std::string& name) const {
  auto it = info_.masks.find(name);
  if (it == info_.masks.end()) {
    std::string known;
    for (const auto& [k, v] : info_.masks) known += (known.empty() ? "" : ", ") + k;
    Fail(path_, "no mask/" + name + " (masks: " + (known.empty() ? "none" : known) + ")");
  }
  std::vector<size_t> out;
  for (const auto& demo : it->second) out.push_back(static_cast<size_t>(IndexOf(demo)));
  std::sort(out.begin(), out.end());
  return out;
}

std::string RobomimicReader::Where(size_t i) const { return path_ + ": " + info_.demos.at(i).name; }

Episode RobomimicReader::Read(size_t i, const ReadOptions& o) const {
  const DemoInfo& d = info_.demos.at(i);
  const std::string dw = Where(i);
  h5::Quiet();
  h5::Handle g = h5::OpenGroup(file_.id(), "data/" + d.name, dw);
  Episode e;
  e.name = d.name;
  e.length = d.num_samples;
  const int64_t N = d.num_samples;
  auto known = [&](const std::string& prefix) {
    std::string s;
    for (const auto& k : d.keys)
      if (k.path.rfind(prefix, 0) == 0) s += (s.empty() ? "" : ", ") + k.path.substr(prefix.size());
    return s.empty() ? std::string("none") : s;
  };
  auto read_lowdim = [&](const std::string& rel, LowDim* out) {
    const KeyInfo* k = d.Find(rel);
    if (!k) Fail(dw, "missing key '" + rel + "' (obs keys: " + known("obs/") + ")");
    if (k->shape.size() > 2)
      Fail(dw + ": " + rel, "shape " + ShapeString(k->shape) + ", expected (N,) or (N, D) low-dim values");
    h5::Handle ds = h5::OpenDataset(g.id(), rel, dw);
    out->dim = k->shape.size() == 2 ? k->shape[1] : 1;
    h5::ReadRowsDouble(ds.id(), 0, N, &out->data, dw + ": " + rel);
    // a NaN would only surface later as a diverged loss, with no file or key named
    for (size_t j = 0; j < out->data.size(); ++j)
      if (!std::isfinite(out->data[j]))
        Fail(dw + ": " + rel, "step " + std::to_string(j / out->dim) + ", column " + std::to_string(j % out->dim) +
                                  " is " + std::to_string(out->data[j]) + "; values must be finite");
  };
  for (const auto& key : o.image_keys) {
    const std::string rel = "obs/" + key;
    const KeyInfo* k = d.Find(rel);
    if (!k) Fail(dw, "missing key '" + rel + "' (obs keys: " + known("obs/") + ")");
    if (k->dtype != "uint8") Fail(dw + ": " + rel, "dtype " + k->dtype + ", expected uint8 images");
    if (k->shape.size() != 4 || k->shape[3] != 3)
      Fail(dw + ": " + rel, "shape " + ShapeString(k->shape) + ", expected (N, H, W, 3) channels-last RGB");
    ImageSeq& im = e.images[key];
    im.height = k->shape[1];
    im.width = k->shape[2];
    if (o.read_images) {
      im.data.resize(static_cast<size_t>(N * im.frame_bytes()));
      h5::Handle ds = h5::OpenDataset(g.id(), rel, dw);
      h5::ReadRowsUInt8(ds.id(), 0, N, im.data.data(), dw + ": " + rel);
    }
  }
  for (const auto& key : o.lowdim_keys) read_lowdim("obs/" + key, &e.lowdim[key]);
  if (d.Find("actions") || o.require_actions) {
    const KeyInfo* k = d.Find("actions");
    if (!k) Fail(dw, "missing key 'actions' (keys: " + known("") + ")");
    if (k->shape.size() != 2) Fail(dw + ": actions", "shape " + ShapeString(k->shape) + ", expected (N, A)");
    read_lowdim("actions", &e.actions);
  }
  if (o.read_states && d.Find("states")) read_lowdim("states", &e.states);
  if (d.Find("rewards")) {
    LowDim r;
    read_lowdim("rewards", &r);
    if (r.dim != 1) Fail(dw + ": rewards", "has " + std::to_string(r.dim) + " columns, expected one reward per step");
    e.rewards = r.data;
  }
  auto flags = [&](const std::string& rel, std::vector<uint8_t>* out) {
    if (!d.Find(rel)) return;
    LowDim v;
    read_lowdim(rel, &v);
    if (v.dim != 1) Fail(dw + ": " + rel, "has " + std::to_string(v.dim) + " columns, expected one flag per step");
    out->resize(v.data.size());
    for (size_t t = 0; t < v.data.size(); ++t) (*out)[t] = v.data[t] != 0;
  };
  flags("dones", &e.dones);
  flags("successes", &e.successes);
  const auto s = h5::ReadIntAttr(g.id(), "success", dw);
  if (s) e.success = *s != 0;
  e.model_file = h5::ReadStringAttr(g.id(), "model_file", dw).value_or("");
  if (h5::HasAttr(g.id(), "ep_meta")) e.ep_meta = h5::ReadStringAttr(g.id(), "ep_meta", dw).value_or("");
  return e;
}

std::vector<std::string> RobomimicReader::CheckAllDemos() const {
  std::vector<std::string> problems;
  if (info_.demos.empty()) return {path_ + ": data has no demo_N groups"};
  // every demo against the first: the same keys, with the same dtype and per-step shape
  const DemoInfo& first = info_.demos.front();
  for (size_t i = 0; i < info_.demos.size(); ++i) {
    const DemoInfo& d = info_.demos[i];
    const std::string dw = Where(i);
    for (const auto& k : first.keys) {
      const KeyInfo* o = d.Find(k.path);
      if (!o) {
        problems.push_back(dw + ": missing key '" + k.path + "' (" + first.name + " has it)");
        continue;
      }
      const std::vector<int64_t> a(k.shape.begin() + 1, k.shape.end()), b(o->shape.begin() + 1, o->shape.end());
      if (o->dtype != k.dtype || a != b)
        problems.push_back(dw + ": " + k.path + ": " + o->dtype + " " + ShapeString(o->shape) + ", but " + first.name +
                           " has " + k.dtype + " " + ShapeString(k.shape) + " (per-step shapes and dtypes must agree)");
    }
    for (const auto& k : d.keys)
      if (!first.Find(k.path)) problems.push_back(dw + ": key '" + k.path + "' that " + first.name + " lacks");
    // every numeric value that is not an image: finite (images are uint8, always finite)
    for (const auto& k : d.keys) {
      if (k.dtype == "uint8" || k.dtype == "string" || k.dtype == "other" || k.shape.size() > 2) continue;
      try {
        h5::Quiet();
        h5::Handle ds = h5::OpenDataset(file_.id(), "data/" + d.name + "/" + k.path, dw);
        std::vector<double> v;
        h5::ReadRowsDouble(ds.id(), 0, d.num_samples, &v, dw + ": " + k.path);
        const int64_t dim = k.shape.size() == 2 ? std::max<int64_t>(k.shape[1], 1) : 1;
        for (size_t j = 0; j < v.size(); ++j)
          if (!std::isfinite(v[j])) {
            problems.push_back(dw + ": " + k.path + ": step " + std::to_string(j / dim) + ", column " +
                               std::to_string(j % dim) + " is " + std::to_string(v[j]) + "; values must be finite");
            break;
          }
      } catch (const plex::UserError& e) {
        problems.push_back(e.what());
      }
    }
  }
  return problems;
}

void RobomimicReader::ReadFrames(size_t i, const std::string& key, int64_t start, int64_t count, uint8_t* out) const {
  const std::string dw = Where(i);
  h5::Quiet();
  h5::Handle ds = h5::OpenDataset(file_.id(), "data/" + info_.demos.at(i).name + "/obs/" + key, dw);
  h5::ReadRowsUInt8(ds.id(), start, count, out, dw + ": obs/" + key);
}

std::string FormatInspect(const RobomimicInfo& info, bool all_demos) {
  std::ostringstream os;
  os << info.path << ": Robomimic HDF5\n";
  int64_t min_len = 0, max_len = 0;
  if (!info.demos.empty()) {
    min_len = max_len = info.demos[0].num_samples;
    for (const auto& d : info.demos) {
      min_len = std::min(min_len, d.num_samples);
      max_len = std::max(max_len, d.num_samples);
    }
  }
  os << "demos: " << info.demos.size() << "  samples: " << info.SumSamples()
     << (info.has_total ? "  (data.total " + std::to_string(info.total) + ")" : "  (no data.total attribute)")
     << "  length min/mean/max: " << min_len << " / "
     << (info.demos.empty() ? 0.0 : static_cast<double>(info.SumSamples()) / info.demos.size()) << " / " << max_len
     << "\n";
  os << "env_args: " << (info.env_args.empty() ? "(none)" : info.env_args) << "\n";
  for (const auto& [k, v] : info.data_attrs)
    if (k != "env_args" && k != "total") os << "data attr " << k << ": " << v << "\n";
  if (!info.other_children.empty()) {
    os << "other entries under data/ (ignored):";
    for (const auto& c : info.other_children) os << " " << c;
    os << "\n";
  }
  if (!info.demos.empty()) {
    const auto& d = info.demos.front();
    os << "keys (" << d.name << "):\n";
    for (const auto& k : d.keys) {
      os << "  " << k.path << "  " << ShapeString(k.shape) << "  " << k.dtype;
      if (k.chunked) os << "  chunked";
      if (!k.filters.empty()) os << "  " << k.filters;
      os << "\n";
    }
    for (const auto& g : d.other_groups) os << "  " << g << "/  (group, not read)\n";
    for (const auto& [a, v] : d.attrs) {
      std::string s = v;
      if (s.size() > 80) s = s.substr(0, 80) + "...";
      os << "  attr " << a << ": " << s << "\n";
    }
  }
  os << "lengths:";
  const size_t show = all_demos ? info.demos.size() : std::min<size_t>(info.demos.size(), 20);
  for (size_t i = 0; i < show; ++i) os << " " << info.demos[i].name << "=" << info.demos[i].num_samples;
  if (show < info.demos.size()) os << " ... (" << info.demos.size() - show << " more; --all lists every demo)";
  os << "\n";
  if (info.masks.empty()) os << "masks: none\n";
  for (const auto& [k, v] : info.masks) os << "mask " << k << ": " << v.size() << " demos\n";
  return os.str();
}

// ---- writer -------------------------------------------------------------------------------

RobomimicWriter::RobomimicWriter(std::string path, WriterOptions options)
    : path_(std::move(path)), options_(std::move(options)) {
  tmp_ = TempPrefix(path_) + std::to_string(::getpid());
  file_ = h5::CreateFile(tmp_);
  data_ = h5::CreateGroup(file_.id(), "data");
}

RobomimicWriter::~RobomimicWriter() {
  if (finished_) return;
  data_.Close();
  file_.Close();
  std::error_code ec;
  std::filesystem::remove(tmp_, ec);
}

void RobomimicWriter::Add(const Episode& e) {
  const std::string where = tmp_ + ": " + e.name;
  if (DemoNumber(e.name) < 0) Fail(where, "episode name must be demo_N");
  const int64_t N = e.length;
  auto check = [&](const std::string& key, int64_t rows) {
    if (rows != N)
      Fail(where + ": " + key, "has " + std::to_string(rows) + " rows, episode length is " + std::to_string(N));
  };
  for (const auto& [k, v] : e.images) check("obs/" + k, v.frames());
  for (const auto& [k, v] : e.lowdim) check("obs/" + k, v.rows());
  for (const auto& [k, v] : e.next_images) check("next_obs/" + k, v.frames());
  for (const auto& [k, v] : e.next_lowdim) check("next_obs/" + k, v.rows());
  if (e.actions.dim) check("actions", e.actions.rows());
  if (e.states.dim) check("states", e.states.rows());
  if (!e.rewards.empty()) check("rewards", static_cast<int64_t>(e.rewards.size()));
  if (!e.dones.empty()) check("dones", static_cast<int64_t>(e.dones.size()));
  if (!e.successes.empty()) check("successes", static_cast<int64_t>(e.successes.size()));

  // every dataset is compressed here, on the calling thread and outside the lock, so gen-data's
  // workers compress in parallel; the lock covers only the writes of finished chunks
  const int gz = options_.gzip;
  const int64_t rows = options_.chunk_rows;
  struct Pending {
    std::string path;  // relative to the demo: "actions", "obs/corner_image"
    h5::EncodedDataset data;
  };
  std::vector<Pending> pending;
  auto encode = [&](const std::string& path, h5::Type type, const std::vector<int64_t>& shape, const void* data,
                    int64_t chunk_rows) {
    pending.push_back({path, h5::EncodeDataset(type, shape, data, gz, chunk_rows, where + ": " + path)});
  };
  auto lowdim = [&](const std::string& path, const LowDim& v) {
    encode(path, h5::Type::kFloat64, {N, v.dim}, v.data.data(), std::max<int64_t>(rows, 256));
  };
  // int64 copies of the flags; an uncompressed (contiguous) encoding points into them
  const std::vector<int64_t> dones(e.dones.begin(), e.dones.end()), successes(e.successes.begin(), e.successes.end());
  if (e.actions.dim) lowdim("actions", e.actions);
  if (e.states.dim) lowdim("states", e.states);
  if (!e.rewards.empty()) encode("rewards", h5::Type::kFloat64, {N}, e.rewards.data(), 4096);
  if (!dones.empty()) encode("dones", h5::Type::kInt64, {N}, dones.data(), 4096);
  if (!successes.empty()) encode("successes", h5::Type::kInt64, {N}, successes.data(), 4096);
  auto obs_group = [&](const std::string& group, const std::map<std::string, ImageSeq>& im,
                       const std::map<std::string, LowDim>& ld) {
    for (const auto& [k, v] : im)
      encode(group + "/" + k, h5::Type::kUInt8, {N, v.height, v.width, 3}, v.data.data(), rows);
    for (const auto& [k, v] : ld) lowdim(group + "/" + k, v);
  };
  obs_group("obs", e.images, e.lowdim);
  obs_group("next_obs", e.next_images, e.next_lowdim);

  std::lock_guard<std::mutex> lock(mu_);
  if (std::find(names_.begin(), names_.end(), e.name) != names_.end()) Fail(where, "written twice");
  h5::Quiet();
  h5::Handle g = h5::CreateGroup(data_.id(), e.name);
  h5::WriteIntAttr(g.id(), "num_samples", N);
  if (!e.model_file.empty()) h5::WriteStringAttr(g.id(), "model_file", e.model_file);
  if (!e.ep_meta.empty()) h5::WriteStringAttr(g.id(), "ep_meta", e.ep_meta);
  if (e.success) h5::WriteBoolAttr(g.id(), "success", *e.success);
  std::map<std::string, h5::Handle> groups;  // obs, next_obs
  for (const auto& p : pending) {
    const size_t slash = p.path.find('/');
    hid_t loc = g.id();
    if (slash != std::string::npos) {
      const std::string group = p.path.substr(0, slash);
      auto it = groups.find(group);
      if (it == groups.end()) it = groups.emplace(group, h5::CreateGroup(g.id(), group)).first;
      loc = it->second.id();
    }
    h5::WriteEncoded(loc, p.path.substr(slash + 1), p.data, where + ": " + p.path);
  }
  total_ += N;
  names_.push_back(e.name);
}

void RobomimicWriter::Finish(const std::map<std::string, std::vector<std::string>>& masks) {
  std::lock_guard<std::mutex> lock(mu_);
  h5::Quiet();
  h5::WriteIntAttr(data_.id(), "total", total_);
  h5::WriteStringAttr(data_.id(), "env_args", options_.env_args);
  for (const auto& [k, v] : options_.data_attrs) h5::WriteStringAttr(data_.id(), k, v);
  if (!masks.empty()) {
    h5::Handle m = h5::CreateGroup(file_.id(), "mask");
    for (const auto& [k, v] : masks) {
      for (const auto& name : v)
        if (std::find(names_.begin(), names_.end(), name) == names_.end())
          Fail(tmp_ + ": mask/" + k, "lists '" + name + "', which was not written");
      h5::WriteFixedStrings(m.id(), k, v);
    }
  }
  data_.Close();
  if (H5Fflush(file_.id(), H5F_SCOPE_GLOBAL) < 0) Fail(tmp_, "flush failed (disk full?)");
  file_.Close();
  plex::CommitFile(tmp_, path_);  // fsync, rename, fsync of the directory
  finished_ = true;
}

std::map<std::string, std::vector<std::string>> SplitMasks(const std::vector<std::string>& names, double valid_fraction,
                                                           uint64_t seed) {
  // a seeded Fisher-Yates shuffle (splitmix64 stream), independent of the standard library
  std::vector<size_t> order(names.size());
  std::iota(order.begin(), order.end(), 0);
  uint64_t x = seed ^ 0x5EED5EED12345678ull;
  auto next = [&] {
    x += 0x9E3779B97F4A7C15ull;
    uint64_t z = x;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[next() % i]);
  size_t n_valid = static_cast<size_t>(valid_fraction * names.size() + 0.5);
  if (valid_fraction > 0 && names.size() >= 2) n_valid = std::max<size_t>(n_valid, 1);
  n_valid = std::min(n_valid, names.size() > 0 ? names.size() - 1 : 0);
  std::vector<size_t> valid(order.begin(), order.begin() + n_valid), train(order.begin() + n_valid, order.end());
  std::sort(valid.begin(), valid.end());
  std::sort(train.begin(), train.end());
  std::map<std::string, std::vector<std::string>> out;
  for (auto i : train) out["train"].push_back(names[i]);
  for (auto i : valid) out["valid"].push_back(names[i]);
  out.emplace("train", std::vector<std::string>{});
  out.emplace("valid", std::vector<std::string>{});
  return out;
}

}  // namespace plex::datasets
