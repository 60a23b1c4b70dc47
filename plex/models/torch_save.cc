#include "plex/models/torch_save.h"

#include <caffe2/serialize/inline_container.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/core/pickle.h"

namespace plex::models {
namespace {

using pickle::Kind;
using pickle::Object;

c10::ScalarType StorageType(const std::string& global, const std::string& where) {
  static const std::map<std::string, c10::ScalarType> types = {
      {"torch.FloatStorage", torch::kFloat32}, {"torch.DoubleStorage", torch::kFloat64},
      {"torch.HalfStorage", torch::kFloat16},  {"torch.BFloat16Storage", torch::kBFloat16},
      {"torch.LongStorage", torch::kInt64},    {"torch.IntStorage", torch::kInt32},
      {"torch.ShortStorage", torch::kInt16},   {"torch.CharStorage", torch::kInt8},
      {"torch.ByteStorage", torch::kUInt8},    {"torch.BoolStorage", torch::kBool}};
  auto it = types.find(global);
  if (it == types.end()) throw UserError(where + ": storage type '" + global + "' is not supported");
  return it->second;
}

struct StorageRef {
  std::string key;
  c10::ScalarType dtype;
  int64_t numel;
};

// Where the bytes of each storage come from.
class StorageSource {
 public:
  virtual ~StorageSource() = default;
  // the storage as a flat tensor of `ref.numel` elements (cached: aliases share storages)
  virtual torch::Tensor Get(const StorageRef& ref) = 0;
};

class Interpreter {
 public:
  Interpreter(const pickle::Pickle& p, std::string path) : p_(p), path_(std::move(path)) {}

  const Object& At(int i) const { return p_.at(i); }

  int64_t Int(int i, const std::string& what) const {
    const Object& o = At(i);
    if (o.kind != Kind::kInt && o.kind != Kind::kBool)
      throw UserError(path_ + ": " + what + " is a " + pickle::KindName(o.kind) + ", expected an int");
    return o.i;
  }
  const std::string& Str(int i, const std::string& what) const {
    const Object& o = At(i);
    if (o.kind != Kind::kString)
      throw UserError(path_ + ": " + what + " is a " + pickle::KindName(o.kind) + ", expected a str");
    return o.s;
  }
  std::vector<int64_t> Ints(int i, const std::string& what) const {
    const Object& o = At(i);
    if (o.kind != Kind::kTuple && o.kind != Kind::kList)
      throw UserError(path_ + ": " + what + " is a " + pickle::KindName(o.kind) + ", expected a tuple of ints");
    std::vector<int64_t> v;
    for (int e : o.items) v.push_back(Int(e, what));
    return v;
  }

  StorageRef Storage(int pid, const std::string& where) const {
    const Object& p = At(pid);
    if (p.kind != Kind::kPersistentId)
      throw UserError(path_ + ": " + where + ": the tensor's storage is not a persistent id");
    const Object& id = At(p.items[0]);
    // ('storage', <storage type>, key, location, numel[, view_metadata])
    if (id.kind != Kind::kTuple || id.items.size() < 5 || At(id.items[0]).kind != Kind::kString ||
        At(id.items[0]).s != "storage")
      throw UserError(path_ + ": " + where +
                      ": unknown persistent id (expected ('storage', type, key, location, numel))");
    if (id.items.size() > 5 && At(id.items[5]).kind != Kind::kNone)
      throw UserError(path_ + ": " + where + ": storage views (legacy view_metadata) are not supported");
    const Object& type = At(id.items[1]);
    if (type.kind != Kind::kGlobal) throw UserError(path_ + ": " + where + ": storage type is not a class name");
    StorageRef ref{Str(id.items[2], where + " storage key"), StorageType(type.s, path_ + ": " + where), 0};
    const std::string& location = Str(id.items[3], where + " storage location");
    if (location.rfind("cpu", 0) != 0 && location.rfind("cuda", 0) != 0)
      throw UserError(path_ + ": " + where + ": storage location '" + location + "' (cpu or cuda expected)");
    ref.numel = Int(id.items[4], where + " storage size");
    if (ref.numel < 0) throw UserError(path_ + ": " + where + ": negative storage size");
    return ref;
  }

  // _rebuild_tensor_v2(storage, offset, size, stride, requires_grad, hooks[, metadata]),
  // _rebuild_tensor(storage, offset, size, stride), _rebuild_parameter(tensor, grad, hooks)
  torch::Tensor Tensor(int index, const std::string& key, StorageSource& source, int depth = 0) const {
    const std::string where = "entry '" + key + "'";
    const Object& call = At(index);
    if (call.kind != Kind::kCall)
      throw UserError(path_ + ": " + where + " is a " + pickle::KindName(call.kind) + ", not a tensor" +
                      (call.kind == Kind::kDict ? " (a training checkpoint? save model.state_dict() itself)" : ""));
    const Object& fn = At(call.items[0]);
    const Object& args = At(call.items[1]);
    const std::string name = fn.kind == Kind::kGlobal ? fn.s : "?";
    if (name == "torch._utils._rebuild_parameter" && depth == 0 && !args.items.empty())
      return Tensor(args.items[0], key, source, 1);
    if (name != "torch._utils._rebuild_tensor_v2" && name != "torch._utils._rebuild_tensor")
      throw UserError(path_ + ": " + where + " is built by '" + name + "', not a tensor (only plain tensors are read)");
    if (args.items.size() < 4) throw UserError(path_ + ": " + where + ": " + name + " with too few arguments");
    const StorageRef ref = Storage(args.items[0], where);
    const int64_t offset = Int(args.items[1], where + " storage offset");
    const std::vector<int64_t> size = Ints(args.items[2], where + " size");
    const std::vector<int64_t> stride = Ints(args.items[3], where + " stride");
    if (size.size() != stride.size())
      throw UserError(path_ + ": " + where + ": size has " + std::to_string(size.size()) + " dims, stride " +
                      std::to_string(stride.size()));
    // the last element addressed must lie inside the storage (checked without overflow)
    bool empty = false;
    __int128 last = offset;
    for (size_t d = 0; d < size.size(); ++d) {
      if (size[d] < 0 || stride[d] < 0) throw UserError(path_ + ": " + where + ": negative size or stride");
      if (size[d] == 0) empty = true;
      last += static_cast<__int128>(size[d] > 0 ? size[d] - 1 : 0) * stride[d];
      if (last > ref.numel) last = static_cast<__int128>(ref.numel) + 1;  // keeps the sum from overflowing
    }
    if (offset < 0 || (!empty && last >= ref.numel))
      throw UserError(path_ + ": " + where + ": size/stride/offset reach past its storage of " +
                      std::to_string(ref.numel) + " elements");
    torch::Tensor storage = source.Get(ref);
    if (empty) return torch::empty(size, torch::TensorOptions().dtype(ref.dtype));
    return storage.as_strided(size, stride, offset);
  }

  TensorDictFile Dict(StorageSource& source, const std::string& format) const {
    int root_index = p_.root;
    {  // LibTorch's own pickler (torch::pickle_save) wraps typed dicts in restore_type_tag(dict, "Dict[...]")
      const Object& r = At(root_index);
      if (r.kind == Kind::kCall && At(r.items[0]).kind == Kind::kGlobal &&
          At(r.items[0]).s == "torch.jit._pickle.restore_type_tag" && !At(r.items[1]).items.empty())
        root_index = At(r.items[1]).items[0];
    }
    const Object& root = At(root_index);
    if (root.kind != Kind::kDict)
      throw UserError(path_ + ": holds a " + std::string(pickle::KindName(root.kind)) +
                      ", expected a dict of tensors (torch.save(model.state_dict()))");
    TensorDictFile out;
    out.format = format;
    for (size_t k = 0; k + 1 < root.items.size(); k += 2) {
      const Object& key = At(root.items[k]);
      if (key.kind != Kind::kString)
        throw UserError(path_ + ": a key is a " + std::string(pickle::KindName(key.kind)) + ", expected str");
      if (out.tensors.count(key.s)) throw UserError(path_ + ": key '" + key.s + "' appears twice");
      out.tensors[key.s] = Tensor(root.items[k + 1], key.s, source);
      out.order.push_back(key.s);
    }
    return out;
  }

 private:
  const pickle::Pickle& p_;
  std::string path_;
};

size_t ElementSize(c10::ScalarType t) { return c10::elementSize(t); }

void CheckStorage(const std::string& path, const StorageRef& ref, const torch::Tensor& have) {
  if (have.scalar_type() != ref.dtype || have.numel() != ref.numel)
    throw UserError(path + ": storage '" + ref.key + "' is used with two different types or sizes");
}

class ZipSource : public StorageSource {
 public:
  ZipSource(caffe2::serialize::PyTorchStreamReader& reader, std::string path, uint64_t file_size)
      : reader_(reader), path_(std::move(path)), file_size_(file_size) {}
  torch::Tensor Get(const StorageRef& ref) override {
    auto it = cache_.find(ref.key);
    if (it != cache_.end()) {
      CheckStorage(path_, ref, it->second);
      return it->second;
    }
    const std::string record = "data/" + ref.key;
    const unsigned __int128 bytes = static_cast<unsigned __int128>(ref.numel) * ElementSize(ref.dtype);
    if (bytes > file_size_) throw UserError(path_ + ": storage '" + ref.key + "' claims more bytes than the file has");
    if (!reader_.hasRecord(record)) throw UserError(path_ + ": record '" + record + "' is missing from the archive");
    at::DataPtr data;
    size_t size = 0;
    try {
      std::tie(data, size) = reader_.getRecord(record);
    } catch (const c10::Error& e) {
      throw UserError(path_ + ": record '" + record + "' cannot be read: " + e.what_without_backtrace());
    } catch (const std::bad_alloc&) {
      throw UserError(path_ + ": record '" + record + "' claims more memory than there is (a corrupt zip directory)");
    }
    if (size != static_cast<size_t>(bytes))
      throw UserError(path_ + ": record '" + record + "' has " + std::to_string(size) + " bytes, its tensors need " +
                      std::to_string(static_cast<uint64_t>(bytes)));
    torch::Tensor t = torch::empty({ref.numel}, torch::TensorOptions().dtype(ref.dtype));
    if (size) std::memcpy(t.data_ptr(), data.get(), size);
    cache_[ref.key] = t;
    return t;
  }

 private:
  caffe2::serialize::PyTorchStreamReader& reader_;
  std::string path_;
  uint64_t file_size_;
  std::map<std::string, torch::Tensor> cache_;
};

// Legacy stream: after the object pickle, a pickled list of storage keys, then per key an
// int64 element count and the raw little-endian bytes.
class LegacySource : public StorageSource {
 public:
  LegacySource(std::map<std::string, torch::Tensor> storages, std::string path)
      : storages_(std::move(storages)), path_(std::move(path)) {}
  torch::Tensor Get(const StorageRef& ref) override {
    auto it = storages_.find(ref.key);
    if (it == storages_.end()) throw UserError(path_ + ": storage '" + ref.key + "' is missing from the file");
    CheckStorage(path_, ref, it->second);
    return it->second;
  }

 private:
  std::map<std::string, torch::Tensor> storages_;
  std::string path_;
};

bool IsLegacyMagic(const Object& o) {
  static const unsigned char magic[10] = {0x6c, 0xfc, 0x9c, 0x46, 0xf9, 0x20, 0x6a, 0xa8, 0x50, 0x19};
  return o.kind == Kind::kBytes && o.i == 1 && o.s.size() == 10 && std::memcmp(o.s.data(), magic, 10) == 0;
}

TensorDictFile ReadLegacy(const std::string& path, const std::string& data) {
  pickle::Pickle magic = pickle::Parse(data, 0, path);
  if (!IsLegacyMagic(magic.at(magic.root)))
    throw UserError(path + ": neither a zip archive nor a legacy torch.save file (no magic number)");
  pickle::Pickle version = pickle::Parse(data, magic.end, path);
  const Object& v = version.at(version.root);
  if (v.kind != Kind::kInt || v.i != 1001)
    throw UserError(path + ": legacy protocol version " + (v.kind == Kind::kInt ? std::to_string(v.i) : "?") +
                    ", expected 1001");
  pickle::Pickle sys_info = pickle::Parse(data, version.end, path);
  const Object& info = sys_info.at(sys_info.root);
  for (size_t k = 0; info.kind == Kind::kDict && k + 1 < info.items.size(); k += 2) {
    const Object& key = sys_info.at(info.items[k]);
    const Object& value = sys_info.at(info.items[k + 1]);
    if (key.kind == Kind::kString && key.s == "little_endian" && value.kind == Kind::kBool && !value.i)
      throw UserError(path + ": written on a big-endian machine (not supported)");
  }
  pickle::Pickle main = pickle::Parse(data, sys_info.end, path);
  pickle::Pickle keys = pickle::Parse(data, main.end, path);
  const Object& list = keys.at(keys.root);
  if (list.kind != Kind::kList) throw UserError(path + ": the legacy storage-key list is missing");
  // element sizes come from the object pickle's storage types
  std::map<std::string, StorageRef> refs;
  {
    for (const Object& o : main.objects) {
      if (o.kind != Kind::kPersistentId) continue;
      const Object& id = main.at(o.items[0]);
      if (id.kind != Kind::kTuple || id.items.size() < 5) continue;
      const Object& type = main.at(id.items[1]);
      const Object& key = main.at(id.items[2]);
      if (type.kind != Kind::kGlobal || key.kind != Kind::kString) continue;
      refs.emplace(key.s, StorageRef{key.s, StorageType(type.s, path), 0});
    }
  }
  std::map<std::string, torch::Tensor> storages;
  size_t pos = keys.end;
  for (int k : list.items) {
    if (keys.at(k).kind != Kind::kString) throw UserError(path + ": a legacy storage key is not a str");
    const std::string& key = keys.at(k).s;
    if (data.size() - pos < 8) throw UserError(path + ": truncated: storage '" + key + "' has no size");
    int64_t numel = 0;
    std::memcpy(&numel, data.data() + pos, 8);
    pos += 8;
    auto ref = refs.find(key);
    if (ref == refs.end()) throw UserError(path + ": storage '" + key + "' is listed but no tensor uses it");
    const unsigned __int128 bytes =
        static_cast<unsigned __int128>(numel < 0 ? 0 : numel) * ElementSize(ref->second.dtype);
    if (numel < 0 || bytes > data.size() - pos)
      throw UserError(path + ": truncated: storage '" + key + "' claims " + std::to_string(numel) +
                      " elements, more than the file holds");
    torch::Tensor t = torch::empty({numel}, torch::TensorOptions().dtype(ref->second.dtype));
    if (bytes) std::memcpy(t.data_ptr(), data.data() + pos, static_cast<size_t>(bytes));
    pos += static_cast<size_t>(bytes);
    storages[key] = t;
  }
  if (pos != data.size())
    throw UserError(path + ": " + std::to_string(data.size() - pos) + " unexpected bytes after the last storage");
  LegacySource source(std::move(storages), path);
  return Interpreter(main, path).Dict(source, "legacy");
}

}  // namespace

TensorDictFile ReadTensorDictFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw UserError(path + ": is a directory, expected a torch.save() file");
  char magic[4] = {};
  std::ifstream(path, std::ios::binary).read(magic, 4);
  if (std::memcmp(magic, "PK\x03\x04", 4) == 0) {  // zip: the archive reader reads the file itself
    const uint64_t file_size = std::filesystem::file_size(path, ec);
    std::unique_ptr<caffe2::serialize::PyTorchStreamReader> reader;
    at::DataPtr pkl;
    size_t size = 0;
    try {
      reader = std::make_unique<caffe2::serialize::PyTorchStreamReader>(path);
      if (!reader->hasRecord("data.pkl")) throw UserError(path + ": a zip archive without data.pkl (not torch.save)");
      std::tie(pkl, size) = reader->getRecord("data.pkl");
    } catch (const c10::Error& e) {
      throw UserError(path + ": not a readable torch.save() archive: " + e.what_without_backtrace());
    } catch (const std::bad_alloc&) {  // the zip directory's claimed size is allocated before it is read
      throw UserError(path + ": data.pkl claims more memory than there is (a corrupt zip directory)");
    }
    const pickle::Pickle p =
        pickle::Parse(std::string_view(static_cast<const char*>(pkl.get()), size), 0, path + " (data.pkl)");
    ZipSource source(*reader, path, file_size);
    try {
      return Interpreter(p, path).Dict(source, "zip");
    } catch (const c10::Error& e) {
      throw UserError(path + ": " + e.what_without_backtrace());
    }
  }
  // legacy: one stream of pickles and raw storages, opening with a pickle's PROTO opcode
  if (static_cast<unsigned char>(magic[0]) != 0x80)
    throw UserError(path + ": not a torch.save() file (neither a zip archive nor a legacy pickle stream)");
  const std::string data = ReadFile(path);
  try {
    return ReadLegacy(path, data);
  } catch (const c10::Error& e) {
    throw UserError(path + ": " + e.what_without_backtrace());
  }
}

TensorMap LoadTensorDict(const std::string& path) { return ReadTensorDictFile(path).tensors; }

void SaveTensorDict(const TensorMap& tensors, const std::string& path, const std::vector<std::string>& order) {
  c10::Dict<std::string, torch::Tensor> dict;  // keeps insertion order
  for (const auto& k : order) {
    auto it = tensors.find(k);
    if (it != tensors.end()) dict.insert(k, it->second.cpu().contiguous());
  }
  for (const auto& [k, v] : tensors) dict.insert(k, v.cpu().contiguous());  // no-op for keys already in
  const std::vector<char> bytes = torch::pickle_save(c10::IValue(dict));
  WriteFileAtomic(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace plex::models
