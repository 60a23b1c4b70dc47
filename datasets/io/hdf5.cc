#include "datasets/io/hdf5.h"

#include <sys/stat.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "plex/core/error.h"

namespace plex::datasets::h5 {
namespace {

[[noreturn]] void Fail(const std::string& where, const std::string& why) { throw plex::UserError(where + ": " + why); }

// "FILE: /group/name" for errors about `name` under `loc` (any object of the file; `name` ""
// names `loc` itself).
std::string WhereIn(hid_t loc, const std::string& name) {
  auto text = [](auto get) {
    const ssize_t n = get(nullptr, 0);
    if (n <= 0) return std::string();
    std::string s(static_cast<size_t>(n) + 1, '\0');
    get(s.data(), s.size());
    s.resize(static_cast<size_t>(n));
    return s;
  };
  const std::string file = text([&](char* buf, size_t size) { return H5Fget_name(loc, buf, size); });
  std::string path = text([&](char* buf, size_t size) { return H5Iget_name(loc, buf, size); });
  if (!name.empty()) path += (path.empty() || path.back() != '/' ? "/" : "") + name;
  return (file.empty() ? "HDF5" : file) + ": " + path;
}

void CloseId(hid_t id) {
  if (id < 0) return;
  switch (H5Iget_type(id)) {
    case H5I_FILE:
      H5Fclose(id);
      break;
    case H5I_GROUP:
      H5Gclose(id);
      break;
    case H5I_DATASET:
      H5Dclose(id);
      break;
    case H5I_DATASPACE:
      H5Sclose(id);
      break;
    case H5I_DATATYPE:
      H5Tclose(id);
      break;
    case H5I_ATTR:
      H5Aclose(id);
      break;
    case H5I_GENPROP_LST:
      H5Pclose(id);
      break;
    default:
      break;
  }
}

std::vector<hsize_t> Dims(hid_t space) {
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> d(std::max(rank, 0));
  if (rank > 0) H5Sget_simple_extent_dims(space, d.data(), nullptr);
  return d;
}

// Raw integer bytes of an enum (or integer) value of `size` bytes -> int64.
int64_t RawInt(const uint8_t* p, size_t size, bool is_signed) {
  switch (size) {
    case 1:
      return is_signed ? static_cast<int64_t>(*reinterpret_cast<const int8_t*>(p)) : *p;
    case 2: {
      int16_t s;
      uint16_t u;
      std::memcpy(&s, p, 2);
      std::memcpy(&u, p, 2);
      return is_signed ? s : u;
    }
    case 4: {
      int32_t s;
      uint32_t u;
      std::memcpy(&s, p, 4);
      std::memcpy(&u, p, 4);
      return is_signed ? s : u;
    }
    default: {
      int64_t s;
      std::memcpy(&s, p, 8);
      return s;
    }
  }
}

// Reads a whole object (dataset or attribute) of enum type as int64 values.
template <class ReadFn>
std::vector<int64_t> ReadEnum(hid_t file_type, size_t n, ReadFn read) {
  Handle native(H5Tget_native_type(file_type, H5T_DIR_ASCEND));
  Handle base(H5Tget_super(file_type));
  const size_t size = H5Tget_size(native.id());
  const bool is_signed = H5Tget_sign(base.id()) == H5T_SGN_2;
  std::vector<uint8_t> raw(n * size);
  read(native.id(), raw.data());
  std::vector<int64_t> out(n);
  for (size_t i = 0; i < n; ++i) out[i] = RawInt(raw.data() + i * size, size, is_signed);
  return out;
}

}  // namespace

Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    Close();
    id_ = o.id_;
    o.id_ = -1;
  }
  return *this;
}

void Handle::Close() {
  CloseId(id_);
  id_ = -1;
}

void Quiet() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

std::string TypeName(hid_t type) {
  switch (H5Tget_class(type)) {
    case H5T_INTEGER: {
      const bool s = H5Tget_sign(type) == H5T_SGN_2;
      return std::string(s ? "int" : "uint") + std::to_string(8 * H5Tget_size(type));
    }
    case H5T_FLOAT:
      return "float" + std::to_string(8 * H5Tget_size(type));
    case H5T_STRING:
      return H5Tis_variable_str(type) > 0 ? "string (variable length)"
                                          : "string (fixed length " + std::to_string(H5Tget_size(type)) + ")";
    case H5T_ENUM: {
      // h5py stores numpy bools as an int8 enum {FALSE: 0, TRUE: 1}
      if (H5Tget_nmembers(type) == 2) {
        char* a = H5Tget_member_name(type, 0);
        char* b = H5Tget_member_name(type, 1);
        const bool is_bool = a && b && std::string(a) == "FALSE" && std::string(b) == "TRUE";
        H5free_memory(a);
        H5free_memory(b);
        if (is_bool) return "bool";
      }
      return "enum";
    }
    case H5T_COMPOUND:
      return "compound";
    case H5T_ARRAY:
      return "array";
    case H5T_VLEN:
      return "vlen";
    default:
      return "other";
  }
}

bool IsString(hid_t type) { return H5Tget_class(type) == H5T_STRING; }

Handle OpenFile(const std::string& path, bool write) {
  Quiet();
  struct stat st;
  if (stat(path.c_str(), &st) != 0) Fail(path, "no such file");
  if (S_ISDIR(st.st_mode)) Fail(path, "is a directory, expected an HDF5 file");
  if (st.st_size == 0) Fail(path, "empty file (0 bytes): an interrupted download or write?");
  const htri_t is = H5Fis_hdf5(path.c_str());
  if (is <= 0) Fail(path, "not an HDF5 file (file signature not found): a truncated download, or another format?");
  hid_t f = H5Fopen(path.c_str(), write ? H5F_ACC_RDWR : H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0)
    Fail(path,
         "cannot open the HDF5 file (truncated or corrupt: its size is " + std::to_string(st.st_size) + " bytes)");
  Handle h(f);
  return h;
}

Handle CreateFile(const std::string& path) {
  Quiet();
  hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) Fail(path, "cannot create the file (directory missing or not writable?)");
  return Handle(f);
}

bool Exists(hid_t loc, const std::string& path) {
  Quiet();
  std::string prefix;
  std::stringstream ss(path);
  std::string part;
  while (std::getline(ss, part, '/')) {
    if (part.empty()) continue;
    prefix += (prefix.empty() ? "" : "/") + part;
    if (H5Lexists(loc, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (H5Oexists_by_name(loc, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
  }
  return true;
}

bool IsGroup(hid_t loc, const std::string& path) {
  if (!Exists(loc, path)) return false;
  H5O_info_t info;
  if (H5Oget_info_by_name(loc, path.c_str(), &info, H5P_DEFAULT) < 0) return false;
  return info.type == H5O_TYPE_GROUP;
}

Handle OpenGroup(hid_t loc, const std::string& path, const std::string& where) {
  if (!Exists(loc, path)) Fail(where, "missing group '" + path + "'");
  hid_t g = H5Gopen2(loc, path.c_str(), H5P_DEFAULT);
  if (g < 0) Fail(where, "'" + path + "' is not a readable group");
  return Handle(g);
}

Handle OpenDataset(hid_t loc, const std::string& path, const std::string& where) {
  if (!Exists(loc, path)) Fail(where, "missing dataset '" + path + "'");
  hid_t d = H5Dopen2(loc, path.c_str(), H5P_DEFAULT);
  if (d < 0) Fail(where, "'" + path + "' is not a readable dataset");
  return Handle(d);
}

Handle CreateGroup(hid_t loc, const std::string& name) {
  hid_t g = H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (g < 0) Fail(WhereIn(loc, name), "cannot create the group (exists already, or the file is not writable?)");
  return Handle(g);
}

std::vector<std::string> Children(hid_t group) {
  std::vector<std::string> names;
  H5Literate(
      group, H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->push_back(name);
        return 0;
      },
      &names);
  return names;
}

DatasetInfo Info(hid_t dataset) {
  DatasetInfo info;
  Handle space(H5Dget_space(dataset));
  Handle type(H5Dget_type(dataset));
  info.dtype = TypeName(type.id());
  uint64_t bytes = H5Tget_size(type.id());
  for (auto d : Dims(space.id())) {
    info.shape.push_back(d > static_cast<hsize_t>(INT64_MAX) ? INT64_MAX : static_cast<int64_t>(d));
    bytes = (d != 0 && bytes > UINT64_MAX / d) ? UINT64_MAX : bytes * d;
  }
  info.logical_bytes = bytes;
  info.storage_bytes = H5Dget_storage_size(dataset);
  Handle plist(H5Dget_create_plist(dataset));
  info.chunked = H5Pget_layout(plist.id()) == H5D_CHUNKED;
  const int n = H5Pget_nfilters(plist.id());
  for (int i = 0; i < n; ++i) {
    unsigned flags = 0;
    size_t nelem = 0;
    char name[64] = {0};
    unsigned config = 0;
    const H5Z_filter_t f = H5Pget_filter2(plist.id(), i, &flags, &nelem, nullptr, sizeof(name), name, &config);
    std::string s = f == H5Z_FILTER_DEFLATE      ? "gzip"
                    : f == H5Z_FILTER_SHUFFLE    ? "shuffle"
                    : f == H5Z_FILTER_FLETCHER32 ? "fletcher32"
                    : f == H5Z_FILTER_SZIP       ? "szip"
                                                 : std::string(name);
    info.filters += (info.filters.empty() ? "" : "+") + s;
  }
  return info;
}

void CheckPlausibleSize(const DatasetInfo& info, const std::string& where) {
  constexpr uint64_t kSlack = 16ull << 20, kMaxRatio = 1100;
  const uint64_t stored = info.storage_bytes;
  if (info.dtype == "string" || info.logical_bytes <= kSlack) return;
  if (stored > (UINT64_MAX - kSlack) / kMaxRatio || info.logical_bytes <= kMaxRatio * stored + kSlack) return;
  std::string shape;
  for (size_t i = 0; i < info.shape.size(); ++i) shape += (i ? ", " : "") + std::to_string(info.shape[i]);
  Fail(where, "shape (" + shape + ") of " + info.dtype + " claims " + std::to_string(info.logical_bytes) +
                  " bytes, but the file stores only " + std::to_string(stored) +
                  " bytes for it; the dimensions are damaged (refusing to allocate them)");
}

namespace {

// Selects rows [start, start+count) of a dataset; returns the memory space and the number of
// elements.
std::pair<Handle, size_t> SelectRows(hid_t dataset, hid_t file_space, int64_t start, int64_t count,
                                     const std::string& where) {
  CheckPlausibleSize(Info(dataset), where);
  auto dims = Dims(file_space);
  if (dims.empty()) {
    if (start != 0 || count != 1) Fail(where, "scalar dataset, expected rows");
    return {Handle(H5Screate(H5S_SCALAR)), 1};
  }
  if (start < 0 || count < 0 || static_cast<hsize_t>(start + count) > dims[0])
    Fail(where, "rows " + std::to_string(start) + ".." + std::to_string(start + count) + " out of range (" +
                    std::to_string(dims[0]) + " rows)");
  std::vector<hsize_t> off(dims.size(), 0), cnt = dims;
  off[0] = start;
  cnt[0] = count;
  size_t n = 1;
  for (auto c : cnt) n *= c;
  if (H5Sselect_hyperslab(file_space, H5S_SELECT_SET, off.data(), nullptr, cnt.data(), nullptr) < 0)
    Fail(where, "cannot select rows");
  return {Handle(H5Screate_simple(static_cast<int>(cnt.size()), cnt.data(), nullptr)), n};
}

}  // namespace

void ReadRowsDouble(hid_t dataset, int64_t start, int64_t count, std::vector<double>* out, const std::string& where) {
  Handle type(H5Dget_type(dataset));
  const H5T_class_t cls = H5Tget_class(type.id());
  if (cls != H5T_INTEGER && cls != H5T_FLOAT && cls != H5T_ENUM)
    Fail(where, "dtype " + TypeName(type.id()) + ", expected a numeric dataset");
  Handle fspace(H5Dget_space(dataset));
  // no structured binding: C++17 lambdas cannot capture one (gcc allows it, clang does not)
  auto rows = SelectRows(dataset, fspace.id(), start, count, where);
  const Handle& mspace = rows.first;
  const size_t n = rows.second;
  out->resize(n);
  if (n == 0) return;
  if (cls == H5T_ENUM) {
    auto v = ReadEnum(type.id(), n, [&](hid_t mem, void* buf) {
      if (H5Dread(dataset, mem, mspace.id(), fspace.id(), H5P_DEFAULT, buf) < 0)
        Fail(where, "read failed (truncated or corrupt file?)");
    });
    for (size_t i = 0; i < n; ++i) (*out)[i] = static_cast<double>(v[i]);
    return;
  }
  if (H5Dread(dataset, H5T_NATIVE_DOUBLE, mspace.id(), fspace.id(), H5P_DEFAULT, out->data()) < 0)
    Fail(where, "read failed (truncated or corrupt file?)");
}

void ReadRowsUInt8(hid_t dataset, int64_t start, int64_t count, uint8_t* out, const std::string& where) {
  Handle type(H5Dget_type(dataset));
  if (H5Tget_class(type.id()) != H5T_INTEGER || H5Tget_size(type.id()) != 1 || H5Tget_sign(type.id()) != H5T_SGN_NONE)
    Fail(where, "dtype " + TypeName(type.id()) + ", expected uint8 images");
  Handle fspace(H5Dget_space(dataset));
  auto [mspace, n] = SelectRows(dataset, fspace.id(), start, count, where);
  if (n == 0) return;
  if (H5Dread(dataset, H5T_NATIVE_UINT8, mspace.id(), fspace.id(), H5P_DEFAULT, out) < 0)
    Fail(where, "read failed (truncated or corrupt file?)");
}

namespace {

// Reads `n` strings of string type `type` with `read(mem_type, buffer)`.
template <class ReadFn>
std::vector<std::string> ReadStringValues(hid_t type, size_t n, ReadFn read, hid_t space_for_reclaim) {
  std::vector<std::string> out;
  if (H5Tis_variable_str(type) > 0) {
    Handle mem(H5Tcopy(H5T_C_S1));
    H5Tset_size(mem.id(), H5T_VARIABLE);
    H5Tset_cset(mem.id(), H5Tget_cset(type));
    std::vector<char*> ptrs(n, nullptr);
    read(mem.id(), ptrs.data());
    for (auto* p : ptrs) out.emplace_back(p ? p : "");
    if (space_for_reclaim >= 0)
      H5Dvlen_reclaim(mem.id(), space_for_reclaim, H5P_DEFAULT, ptrs.data());
    else
      for (auto* p : ptrs) H5free_memory(p);
  } else {
    const size_t size = H5Tget_size(type);
    Handle mem(H5Tcopy(H5T_C_S1));
    H5Tset_size(mem.id(), size);
    H5Tset_strpad(mem.id(), H5T_STR_NULLPAD);
    std::vector<char> buf(n * size + 1, 0);
    read(mem.id(), buf.data());
    for (size_t i = 0; i < n; ++i) {
      std::string s(buf.data() + i * size, size);
      s.erase(std::find(s.begin(), s.end(), '\0'), s.end());
      while (!s.empty() && s.back() == ' ') s.pop_back();
      out.push_back(s);
    }
  }
  return out;
}

size_t NumElements(hid_t space) {
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  return n < 0 ? 0 : static_cast<size_t>(n);
}

}  // namespace

std::vector<std::string> ReadStrings(hid_t dataset, const std::string& where) {
  Handle type(H5Dget_type(dataset));
  if (!IsString(type.id())) Fail(where, "dtype " + TypeName(type.id()) + ", expected strings");
  Handle space(H5Dget_space(dataset));
  const size_t n = NumElements(space.id());
  if (n == 0) return {};
  return ReadStringValues(
      type.id(), n,
      [&](hid_t mem, void* buf) {
        if (H5Dread(dataset, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0) Fail(where, "read failed");
      },
      space.id());
}

bool HasAttr(hid_t obj, const std::string& name) {
  Quiet();
  return H5Aexists(obj, name.c_str()) > 0;
}

std::vector<std::string> AttrNames(hid_t obj) {
  std::vector<std::string> names;
  H5Aiterate2(
      obj, H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->push_back(name);
        return 0;
      },
      &names);
  return names;
}

std::optional<std::string> ReadStringAttr(hid_t obj, const std::string& name, const std::string& where) {
  if (!HasAttr(obj, name)) return std::nullopt;
  Handle a(H5Aopen(obj, name.c_str(), H5P_DEFAULT));
  Handle type(H5Aget_type(a.id()));
  if (!IsString(type.id()))
    Fail(where, "attribute '" + name + "' has dtype " + TypeName(type.id()) + ", expected a string");
  Handle space(H5Aget_space(a.id()));
  const size_t n = NumElements(space.id());
  if (n == 0) return std::string();
  auto v = ReadStringValues(
      type.id(), n,
      [&](hid_t mem, void* buf) {
        if (H5Aread(a.id(), mem, buf) < 0) Fail(where, "cannot read attribute '" + name + "'");
      },
      space.id());
  return v.front();
}

std::optional<int64_t> ReadIntAttr(hid_t obj, const std::string& name, const std::string& where) {
  if (!HasAttr(obj, name)) return std::nullopt;
  Handle a(H5Aopen(obj, name.c_str(), H5P_DEFAULT));
  Handle type(H5Aget_type(a.id()));
  Handle space(H5Aget_space(a.id()));
  const size_t n = NumElements(space.id());
  if (n != 1) Fail(where, "attribute '" + name + "' has " + std::to_string(n) + " values, expected one");
  const H5T_class_t cls = H5Tget_class(type.id());
  if (cls == H5T_INTEGER) {
    int64_t v = 0;
    if (H5Aread(a.id(), H5T_NATIVE_INT64, &v) < 0) Fail(where, "cannot read attribute '" + name + "'");
    return v;
  }
  if (cls == H5T_FLOAT) {
    double v = 0;
    if (H5Aread(a.id(), H5T_NATIVE_DOUBLE, &v) < 0) Fail(where, "cannot read attribute '" + name + "'");
    if (std::floor(v) != v) Fail(where, "attribute '" + name + "' = " + std::to_string(v) + ", expected an integer");
    // casting a double past int64 (1e28, inf) is undefined behaviour, not a large number
    if (!(v >= -9223372036854775808.0 && v < 9223372036854775808.0))
      Fail(where, "attribute '" + name + "' = " + std::to_string(v) + ", out of the range of an integer");
    return static_cast<int64_t>(v);
  }
  if (cls == H5T_ENUM) {
    return ReadEnum(type.id(), 1, [&](hid_t mem, void* buf) {
      if (H5Aread(a.id(), mem, buf) < 0) Fail(where, "cannot read attribute '" + name + "'");
    })[0];
  }
  Fail(where, "attribute '" + name + "' has dtype " + TypeName(type.id()) + ", expected an integer");
}

std::string AttrToString(hid_t obj, const std::string& name) {
  Handle a(H5Aopen(obj, name.c_str(), H5P_DEFAULT));
  if (!a.valid()) return "?";
  Handle type(H5Aget_type(a.id()));
  Handle space(H5Aget_space(a.id()));
  const size_t n = NumElements(space.id());
  const H5T_class_t cls = H5Tget_class(type.id());
  std::ostringstream os;
  try {
    if (cls == H5T_STRING) {
      std::string s = ReadStringAttr(obj, name, "").value_or("");
      const size_t n_chars = s.size();
      if (s.size() > 160) s = s.substr(0, 160) + "... (" + std::to_string(n_chars) + " chars)";
      std::replace(s.begin(), s.end(), '\n', ' ');
      os << '"' << s << '"';
    } else if (cls == H5T_INTEGER || cls == H5T_FLOAT) {
      std::vector<double> v(n);
      H5Aread(a.id(), H5T_NATIVE_DOUBLE, v.data());
      if (n != 1) os << "[";
      for (size_t i = 0; i < std::min<size_t>(n, 8); ++i) os << (i ? ", " : "") << v[i];
      if (n > 8) os << ", ...";
      if (n != 1) os << "]";
    } else if (cls == H5T_ENUM && n == 1) {
      const int64_t v = ReadIntAttr(obj, name, "").value_or(0);
      if (TypeName(type.id()) == "bool")
        os << (v ? "True" : "False");
      else
        os << v;
    } else {
      os << "<" << TypeName(type.id()) << ">";
    }
  } catch (const plex::UserError&) {
    os << "<unreadable " << TypeName(type.id()) << ">";
  }
  return os.str();
}

namespace {

hid_t MemType(Type t) {
  switch (t) {
    case Type::kUInt8:
      return H5T_NATIVE_UINT8;
    case Type::kInt64:
      return H5T_NATIVE_INT64;
    case Type::kFloat32:
      return H5T_NATIVE_FLOAT;
    default:
      return H5T_NATIVE_DOUBLE;
  }
}
hid_t FileType(Type t) {
  switch (t) {
    case Type::kUInt8:
      return H5T_STD_U8LE;
    case Type::kInt64:
      return H5T_STD_I64LE;
    case Type::kFloat32:
      return H5T_IEEE_F32LE;
    default:
      return H5T_IEEE_F64LE;
  }
}

size_t ElementSize(Type t) {
  switch (t) {
    case Type::kUInt8:
      return 1;
    case Type::kFloat32:
      return 4;
    default:
      return 8;
  }
}

}  // namespace

EncodedDataset EncodeDataset(Type type, const std::vector<int64_t>& shape, const void* data, int gzip,
                             int64_t chunk_rows, const std::string& where) {
  // the chunks are the file's bytes as they are in memory: the file types are little-endian
  static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "chunks are encoded from little-endian memory");
  if (gzip > 9) Fail(where, "gzip level " + std::to_string(gzip) + " is not 0-9");
  EncodedDataset out;
  out.type = type;
  out.shape = shape;
  out.gzip = gzip;
  out.data = data;
  size_t n = 1;
  for (auto s : shape) {
    if (s < 0) Fail(where, "negative dimension " + std::to_string(s));
    n *= static_cast<size_t>(s);
  }
  if (gzip <= 0 || shape.empty() || n == 0) return out;  // contiguous
  // chunk dims as they always were: up to chunk_rows rows, every other dimension whole
  const size_t row_bytes = n / static_cast<size_t>(shape[0]) * ElementSize(type);
  const size_t rows = static_cast<size_t>(std::max<int64_t>(1, std::min<int64_t>(shape[0], chunk_rows)));
  const size_t chunk_bytes = rows * row_bytes;
  if (chunk_bytes >= (size_t{1} << 32))
    Fail(where, "a chunk of " + std::to_string(rows) + " rows is " + std::to_string(chunk_bytes) +
                    " bytes, past HDF5's 4 GiB limit; use fewer rows per chunk");
  out.chunk.assign(shape.begin(), shape.end());
  out.chunk[0] = rows;
  const size_t total_rows = static_cast<size_t>(shape[0]);
  const size_t n_chunks = (total_rows + rows - 1) / rows;
  const auto* src = static_cast<const uint8_t*>(data);
  std::vector<uint8_t> padded, deflated(compressBound(chunk_bytes));
  out.chunks.resize(n_chunks);
  for (size_t k = 0; k < n_chunks; ++k) {
    const size_t first = k * rows, count = std::min(rows, total_rows - first);
    const uint8_t* in = src + first * row_bytes;
    if (count < rows) {  // HDF5 compresses the edge chunk whole, past the end filled with 0
      padded.assign(chunk_bytes, 0);
      std::memcpy(padded.data(), in, count * row_bytes);
      in = padded.data();
    }
    // what HDF5's deflate filter does (H5Zdeflate.c): compress2 into a compressBound buffer
    uLongf size = deflated.size();
    const int status = compress2(deflated.data(), &size, in, chunk_bytes, gzip);
    if (status != Z_OK)
      Fail(where, "gzip level " + std::to_string(gzip) + " of chunk " + std::to_string(k) + " (rows " +
                      std::to_string(first) + ".." + std::to_string(first + count) + ") failed: zlib " +
                      zError(status));
    out.chunks[k].assign(deflated.begin(), deflated.begin() + size);
  }
  return out;
}

void WriteEncoded(hid_t loc, const std::string& name, const EncodedDataset& d, const std::string& where) {
  std::vector<hsize_t> dims(d.shape.begin(), d.shape.end());
  Handle space(dims.empty() ? H5Screate(H5S_SCALAR)
                            : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE));
  if (!d.chunk.empty() && (H5Pset_chunk(dcpl.id(), static_cast<int>(d.chunk.size()), d.chunk.data()) < 0 ||
                           H5Pset_deflate(dcpl.id(), static_cast<unsigned>(d.gzip)) < 0))
    Fail(where, "cannot set up gzip chunks");
  Handle ds(H5Dcreate2(loc, name.c_str(), FileType(d.type), space.id(), H5P_DEFAULT, dcpl.id(), H5P_DEFAULT));
  if (!ds.valid()) Fail(where, "cannot create the dataset (exists already, or the file is not writable?)");
  if (!d.chunk.empty()) {
    std::vector<hsize_t> offset(dims.size(), 0);
    for (size_t k = 0; k < d.chunks.size(); ++k) {
      offset[0] = k * d.chunk[0];
      // filter mask 0: every filter of the pipeline (deflate) was applied
      if (H5Dwrite_chunk(ds.id(), H5P_DEFAULT, 0, offset.data(), d.chunks[k].size(), d.chunks[k].data()) < 0)
        Fail(where,
             "cannot write chunk " + std::to_string(k) + " of " + std::to_string(d.chunks.size()) + " (disk full?)");
    }
    return;
  }
  size_t n = 1;
  for (auto s : dims) n *= s;
  if (n > 0 && H5Dwrite(ds.id(), MemType(d.type), H5S_ALL, H5S_ALL, H5P_DEFAULT, d.data) < 0)
    Fail(where, "cannot write the dataset (disk full?)");
}

void WriteDataset(hid_t loc, const std::string& name, Type type, const std::vector<int64_t>& shape, const void* data,
                  int gzip, int64_t chunk_rows) {
  const std::string where = WhereIn(loc, name);
  WriteEncoded(loc, name, EncodeDataset(type, shape, data, gzip, chunk_rows, where), where);
}

void WriteFixedStrings(hid_t loc, const std::string& name, const std::vector<std::string>& values) {
  size_t width = 1;
  for (const auto& v : values) width = std::max(width, v.size());
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.id(), width);
  H5Tset_strpad(type.id(), H5T_STR_NULLPAD);
  hsize_t n = values.size();
  Handle space(H5Screate_simple(1, &n, nullptr));
  std::vector<char> buf(width * values.size() + 1, 0);
  for (size_t i = 0; i < values.size(); ++i) std::memcpy(buf.data() + i * width, values[i].data(), values[i].size());
  Handle d(H5Dcreate2(loc, name.c_str(), type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  if (!d.valid()) Fail(WhereIn(loc, name), "cannot create the dataset");
  if (n > 0 && H5Dwrite(d.id(), type.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
    Fail(WhereIn(loc, name), "cannot write the strings (disk full?)");
}

void WriteStringAttr(hid_t obj, const std::string& name, const std::string& value) {
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.id(), H5T_VARIABLE);
  H5Tset_cset(type.id(), H5T_CSET_UTF8);
  Handle space(H5Screate(H5S_SCALAR));
  if (HasAttr(obj, name)) H5Adelete(obj, name.c_str());
  Handle a(H5Acreate2(obj, name.c_str(), type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT));
  const char* p = value.c_str();
  if (!a.valid() || H5Awrite(a.id(), type.id(), &p) < 0)
    Fail(WhereIn(obj, ""), "cannot write attribute '" + name + "'");
}

void WriteIntAttr(hid_t obj, const std::string& name, int64_t value) {
  Handle space(H5Screate(H5S_SCALAR));
  if (HasAttr(obj, name)) H5Adelete(obj, name.c_str());
  Handle a(H5Acreate2(obj, name.c_str(), H5T_STD_I64LE, space.id(), H5P_DEFAULT, H5P_DEFAULT));
  if (!a.valid() || H5Awrite(a.id(), H5T_NATIVE_INT64, &value) < 0)
    Fail(WhereIn(obj, ""), "cannot write attribute '" + name + "'");
}

void WriteBoolAttr(hid_t obj, const std::string& name, bool value) {
  Handle type(H5Tenum_create(H5T_NATIVE_INT8));
  int8_t f = 0, t = 1;
  H5Tenum_insert(type.id(), "FALSE", &f);
  H5Tenum_insert(type.id(), "TRUE", &t);
  Handle space(H5Screate(H5S_SCALAR));
  if (HasAttr(obj, name)) H5Adelete(obj, name.c_str());
  Handle a(H5Acreate2(obj, name.c_str(), type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT));
  const int8_t v = value ? 1 : 0;
  if (!a.valid() || H5Awrite(a.id(), type.id(), &v) < 0)
    Fail(WhereIn(obj, ""), "cannot write attribute '" + name + "'");
}

}  // namespace plex::datasets::h5
