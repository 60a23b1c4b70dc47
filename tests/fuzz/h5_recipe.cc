#include "tests/fuzz/h5_recipe.h"

#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <vector>

#include "datasets/io/hdf5.h"
#include "tests/fuzz/fuzz_file.h"

namespace plex::fuzz {
namespace {

// Names the readers look for, so that mutations hit them; tests/fuzz/h5_recipe.py has the
// same table (keep them in step).
const char* const kNames[] = {"data",
                              "mask",
                              "demo_0",
                              "demo_1",
                              "demo_2",
                              "demo_10",
                              "demo_",
                              "demo_x1",
                              "obs",
                              "next_obs",
                              "actions",
                              "rewards",
                              "dones",
                              "successes",
                              "states",
                              "corner_image",
                              "agentview_image",
                              "proprio",
                              "train",
                              "valid",
                              "num_samples",
                              "total",
                              "env_args",
                              "model_file",
                              "ep_meta",
                              "success",
                              "observations",
                              "proprio_states",
                              "terminals",
                              "full_states",
                              "infos",
                              "goal",
                              "metadata",
                              "traj_0",
                              "traj_1",
                              "traj_10",
                              "articulated",
                              "state",
                              "demo_99999999999999999999",
                              ".",
                              "image_convention",
                              "plex_gen",
                              "robot0_eef_pos",
                              "traj_",
                              "x",
                              "y",
                              "z",
                              "w"};
constexpr size_t kNumNames = sizeof(kNames) / sizeof(kNames[0]);

class Cursor {
 public:
  Cursor(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  bool done() const { return pos_ >= size_; }
  uint8_t U8() { return pos_ < size_ ? data_[pos_++] : 0; }
  std::string Bytes(size_t n) {
    std::string s;
    for (size_t i = 0; i < n; ++i) s += static_cast<char>(U8());
    return s;
  }

 private:
  const uint8_t* data_;
  size_t size_, pos_ = 0;
};

std::string Name(Cursor& c) {
  const uint8_t b = c.U8();
  if (b < kNumNames) return kNames[b];
  std::string s = c.Bytes(1 + b % 16);
  for (char& ch : s)
    if (ch == '/' || ch == '\0') ch = '_';
  return s;
}

std::string Path(Cursor& c) {
  const int n = 1 + c.U8() % 4;
  std::string p;
  for (int i = 0; i < n; ++i) p += "/" + Name(c);
  return p;
}

std::string String(Cursor& c) {
  const uint8_t b = c.U8();
  if (b < kNumNames) return kNames[b];
  return c.Bytes(c.U8());
}

hsize_t Dim(Cursor& c) {
  static const hsize_t big[] = {1000,       65536,      (1ull << 31) - 1, 1ull << 32,
                                1ull << 40, 1ull << 62, 1ull << 63,       ~0ull - 1};
  const uint8_t b = c.U8();
  return b < 0xf8 ? b : big[b - 0xf8];
}

// Owns an hid_t of any kind (the readers' own RAII handle).
using Id = plex::datasets::h5::Handle;

enum TypeCode {
  kU8,
  kI8,
  kI16,
  kI32,
  kI64,
  kU64,
  kF32,
  kF64,
  kBool,
  kEnum,
  kFixedStr,
  kVlenStr,
  kCompound,
  kArray,
  kI32Be,
  kF64Be,
  kVlenInt,
  kNumTypes
};

hid_t MakeType(int code, Cursor& c) {
  switch (code) {
    case kU8:
      return H5Tcopy(H5T_STD_U8LE);
    case kI8:
      return H5Tcopy(H5T_STD_I8LE);
    case kI16:
      return H5Tcopy(H5T_STD_I16LE);
    case kI32:
      return H5Tcopy(H5T_STD_I32LE);
    case kI64:
      return H5Tcopy(H5T_STD_I64LE);
    case kU64:
      return H5Tcopy(H5T_STD_U64LE);
    case kF32:
      return H5Tcopy(H5T_IEEE_F32LE);
    case kF64:
      return H5Tcopy(H5T_IEEE_F64LE);
    case kBool:
    case kEnum: {
      hid_t t = H5Tenum_create(code == kBool ? H5T_NATIVE_INT8 : H5T_NATIVE_INT32);
      if (code == kBool) {
        int8_t f = 0, v = 1;
        H5Tenum_insert(t, "FALSE", &f);
        H5Tenum_insert(t, "TRUE", &v);
      } else {
        int32_t a = 0, b = 5;
        H5Tenum_insert(t, "A", &a);
        H5Tenum_insert(t, "B", &b);
      }
      return t;
    }
    case kFixedStr: {
      hid_t t = H5Tcopy(H5T_C_S1);
      H5Tset_size(t, 1 + c.U8() % 16);
      H5Tset_strpad(t, H5T_STR_NULLPAD);
      return t;
    }
    case kVlenStr: {
      hid_t t = H5Tcopy(H5T_C_S1);
      H5Tset_size(t, H5T_VARIABLE);
      H5Tset_cset(t, H5T_CSET_UTF8);
      return t;
    }
    case kCompound: {
      hid_t t = H5Tcreate(H5T_COMPOUND, 12);
      H5Tinsert(t, "i", 0, H5T_STD_I32LE);
      H5Tinsert(t, "f", 4, H5T_IEEE_F64LE);
      return t;
    }
    case kArray: {
      const hsize_t two = 2;
      return H5Tarray_create2(H5T_STD_I32LE, 1, &two);
    }
    case kI32Be:
      return H5Tcopy(H5T_STD_I32BE);
    case kF64Be:
      return H5Tcopy(H5T_IEEE_F64BE);
    default:
      return H5Tvlen_create(H5T_STD_I32LE);
  }
}

// The values of an object of `n` elements of `type`, in a buffer H5Dwrite/H5Awrite take with
// `type` as the memory type. Strings are kept alive in `strings`.
struct Values {
  std::vector<uint8_t> bytes;
  std::vector<std::string> strings;
  std::vector<const char*> pointers;
  const void* data() const { return pointers.empty() ? static_cast<const void*>(bytes.data()) : pointers.data(); }
};

bool ReadValues(Cursor& c, int code, hid_t type, size_t n, Values* v) {
  if (code == kVlenInt) return false;  // left as fill values (empty sequences)
  if (code == kFixedStr || code == kVlenStr) {
    const size_t width = H5Tget_size(type);
    for (size_t i = 0; i < n; ++i) v->strings.push_back(String(c));
    if (code == kVlenStr) {
      for (const auto& s : v->strings) v->pointers.push_back(s.c_str());
    } else {
      v->bytes.assign(n * width, 0);
      for (size_t i = 0; i < n; ++i)
        std::memcpy(v->bytes.data() + i * width, v->strings[i].data(), std::min(width, v->strings[i].size()));
    }
    return true;
  }
  const std::string pattern = c.Bytes(c.U8());
  v->bytes.assign(n * H5Tget_size(type), 0);
  if (!pattern.empty())
    for (size_t i = 0; i < v->bytes.size(); ++i) v->bytes[i] = static_cast<uint8_t>(pattern[i % pattern.size()]);
  return true;
}

hid_t LinkPlist() {
  hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  return lcpl;
}

void Dataset(hid_t file, Cursor& c) {
  const std::string path = Path(c);
  const int code = c.U8() % kNumTypes;
  Id type(MakeType(code, c));
  const uint8_t flags = c.U8();
  const int rank = (flags & 7) % 5;
  std::vector<hsize_t> dims(rank), max(rank, H5S_UNLIMITED), chunk(rank);
  hsize_t n = 1;
  bool small = true;
  for (int i = 0; i < rank; ++i) {
    dims[i] = Dim(c);
    chunk[i] = std::max<hsize_t>(1, std::min<hsize_t>(dims[i], 8));
    if (dims[i] > 4096 || (n *= dims[i]) > 4096) small = false;
  }
  const bool chunked = rank > 0 && ((flags & 8) || !small);
  Id space(rank == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(rank, dims.data(), chunked ? max.data() : nullptr));
  Id dcpl(H5Pcreate(H5P_DATASET_CREATE));
  if (chunked) {
    H5Pset_chunk(dcpl.id(), rank, chunk.data());
    if (flags & 16) H5Pset_deflate(dcpl.id(), 1);
  }
  Id lcpl(LinkPlist());
  Id d(H5Dcreate2(file, path.c_str(), type.id(), space.id(), lcpl.id(), dcpl.id(), H5P_DEFAULT));
  Values v;
  const bool have = ReadValues(c, code, type.id(), small ? n : 0, &v);
  if (d.id() >= 0 && small && have && n > 0) H5Dwrite(d.id(), type.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
}

void Attribute(hid_t file, Cursor& c) {
  const std::string path = Path(c);
  const std::string name = Name(c);
  const int code = c.U8() % kNumTypes;
  Id type(MakeType(code, c));
  const uint8_t count = c.U8();
  const hsize_t n = count == 0 ? 1 : count % 4;
  Id space(count == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr));
  Values v;
  const bool have = ReadValues(c, code, type.id(), n, &v);
  Id obj(H5Oopen(file, path.c_str(), H5P_DEFAULT));
  if (obj.id() < 0) return;
  Id a(H5Acreate2(obj.id(), name.c_str(), type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT));
  if (a.id() >= 0 && have && n > 0) H5Awrite(a.id(), type.id(), v.data());
}

}  // namespace

void BuildHdf5(const uint8_t* recipe, size_t size, const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  ::unlink(path.c_str());
  Id file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
  if (file.id() < 0) __builtin_trap();
  Cursor c(recipe, size);
  for (int ops = 0; !c.done() && ops < 256; ++ops) {
    switch (c.U8() % 7) {
      case 0: {
        const std::string p = Path(c);
        Id lcpl(LinkPlist());
        Id g(H5Gcreate2(file.id(), p.c_str(), lcpl.id(), H5P_DEFAULT, H5P_DEFAULT));
        break;
      }
      case 1:
        Dataset(file.id(), c);
        break;
      case 2:
        Attribute(file.id(), c);
        break;
      case 3: {
        const std::string p = Path(c), target = Path(c);
        Id lcpl(LinkPlist());
        H5Lcreate_soft(target.c_str(), file.id(), p.c_str(), lcpl.id(), H5P_DEFAULT);
        break;
      }
      case 4: {
        const std::string p = Path(c), existing = Path(c);
        Id lcpl(LinkPlist());
        H5Lcreate_hard(file.id(), existing.c_str(), file.id(), p.c_str(), lcpl.id(), H5P_DEFAULT);
        break;
      }
      case 5: {
        const std::string p = Path(c);
        Id type(MakeType(c.U8() % kNumTypes, c));
        Id lcpl(LinkPlist());
        H5Tcommit2(file.id(), p.c_str(), type.id(), lcpl.id(), H5P_DEFAULT, H5P_DEFAULT);
        break;
      }
      default: {
        const std::string p = Path(c), target = Path(c);
        Id lcpl(LinkPlist());
        H5Lcreate_external("missing.h5", target.c_str(), file.id(), p.c_str(), lcpl.id(), H5P_DEFAULT);
        break;
      }
    }
  }
}

void InitHdf5Fuzzing() { H5set_free_list_limits(-1, -1, -1, -1, -1, -1); }

void RunHdf5Input(const uint8_t* data, size_t size, const std::function<void(const std::string& path)>& read) {
  const std::string path = TempDir() + "/input.hdf5";
  BuildHdf5(data, size, path);
  if (H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) != 0) __builtin_trap();  // the builder's own
  if (const char* keep = std::getenv("PLEX_FUZZ_KEEP"))
    std::filesystem::copy_file(path, keep, std::filesystem::copy_options::overwrite_existing);
  read(path);
  if (H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) != 0) __builtin_trap();  // the reader's
}

}  // namespace plex::fuzz
