// Small RAII layer over the HDF5 C API (no torch, no HDF5 C++ API). Every failure is a
// plex::UserError naming the file and the object path. The system HDF5 is built thread-safe
// (H5_HAVE_THREADSAFE), so these calls may run on several threads; error printing is switched
// off per thread by every entry point (HDF5's error stack is per thread).
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace plex::datasets::h5 {

// Owns one hid_t and closes it with the matching H5?close.
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  Handle(Handle&& o) noexcept : id_(o.id_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { Close(); }
  void Close();
  hid_t id() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
};

// Turns off HDF5's automatic error printing on the calling thread.
void Quiet();

// Element type of a dataset or attribute, as a short name: uint8, int64, float32, bool,
// enum, string, ... ("other" for compound and the like).
std::string TypeName(hid_t type);
bool IsString(hid_t type);

struct DatasetInfo {
  std::vector<int64_t> shape;
  std::string dtype;  // TypeName()
  bool chunked = false;
  std::string filters;         // "gzip", "shuffle+gzip", "" when none
  uint64_t logical_bytes = 0;  // product of the dims times the element size (saturating)
  uint64_t storage_bytes = 0;  // what the file holds for it (H5Dget_storage_size)
};

// Fails when a dataset claims far more data than the file stores for it: deflate expands at
// most ~1032x, so anything beyond that is dimensions made up by a damaged or hostile file,
// which must become an error rather than an allocation of the claimed size.
void CheckPlausibleSize(const DatasetInfo& info, const std::string& where);

// `where` is a "file: object" prefix for errors.
Handle OpenFile(const std::string& path, bool write);
Handle CreateFile(const std::string& path);  // truncates
Handle OpenGroup(hid_t loc, const std::string& path, const std::string& where);
Handle OpenDataset(hid_t loc, const std::string& path, const std::string& where);
Handle CreateGroup(hid_t loc, const std::string& name);
bool Exists(hid_t loc, const std::string& path);  // every component of a/b/c
bool IsGroup(hid_t loc, const std::string& path);

// Names of the links directly under a group, in HDF5's (lexicographic) order.
std::vector<std::string> Children(hid_t group);

DatasetInfo Info(hid_t dataset);

// Reads rows [start, start + count) along dimension 0 into `out` converted to the memory type:
// doubles from any integer, float, bool or enum dataset; bytes from uint8 datasets only.
void ReadRowsDouble(hid_t dataset, int64_t start, int64_t count, std::vector<double>* out, const std::string& where);
void ReadRowsUInt8(hid_t dataset, int64_t start, int64_t count, uint8_t* out, const std::string& where);
// A 1-D dataset of strings (fixed- or variable-length), e.g. robomimic's mask/train.
std::vector<std::string> ReadStrings(hid_t dataset, const std::string& where);

// Attributes on `obj`; nullopt when absent. Strings: fixed or variable length, scalar or a
// one-element array. Integers: any integer, bool/enum or float that holds an integer.
bool HasAttr(hid_t obj, const std::string& name);
std::optional<std::string> ReadStringAttr(hid_t obj, const std::string& name, const std::string& where);
std::optional<int64_t> ReadIntAttr(hid_t obj, const std::string& name, const std::string& where);
std::vector<std::string> AttrNames(hid_t obj);
// A short printable rendering of any attribute (for `plex data inspect`).
std::string AttrToString(hid_t obj, const std::string& name);

// Writers. Rank-1+ datasets chunked along dimension 0 (`chunk_rows` rows per chunk, the other
// dimensions whole) and gzip compressed at `gzip` (1-9, no shuffle; 0 = no filter, contiguous).
enum class Type { kUInt8, kInt64, kFloat32, kFloat64 };

// A dataset made ready for the file without calling HDF5: the chunks HDF5's filter pipeline
// would store (the same chunk dims; deflate by the same zlib at the same level; the last chunk
// zero-padded to the full chunk, as HDF5 fills it), so the file holds the same bytes. HDF5 runs
// every call under one library lock, so threads that encode here compress in parallel and hold
// that lock only for WriteEncoded's H5Dwrite_chunk calls.
struct EncodedDataset {
  Type type = Type::kFloat64;
  std::vector<int64_t> shape;
  int gzip = 0;
  std::vector<hsize_t> chunk;                // chunk dims; empty: contiguous, no filter
  std::vector<std::vector<uint8_t>> chunks;  // chunk k (deflated) holds rows [k * chunk[0], ...)
  const void* data = nullptr;                // contiguous: the caller's array, written as it is
};
// Thread-safe (zlib only). `where` names the dataset in errors ("FILE: demo_3: obs/agentview").
// A contiguous result points into `data`, which must outlive it.
EncodedDataset EncodeDataset(Type type, const std::vector<int64_t>& shape, const void* data, int gzip,
                             int64_t chunk_rows, const std::string& where);
// Creates `name` under `loc` with the layout and filter EncodeDataset chose and stores its bytes.
void WriteEncoded(hid_t loc, const std::string& name, const EncodedDataset& dataset, const std::string& where);
// Both in one go; errors name the file and the dataset.
void WriteDataset(hid_t loc, const std::string& name, Type type, const std::vector<int64_t>& shape, const void* data,
                  int gzip, int64_t chunk_rows);
void WriteFixedStrings(hid_t loc, const std::string& name, const std::vector<std::string>& values);
void WriteStringAttr(hid_t obj, const std::string& name, const std::string& value);  // variable-length UTF-8
void WriteIntAttr(hid_t obj, const std::string& name, int64_t value);
void WriteBoolAttr(hid_t obj, const std::string& name, bool value);  // h5py's bool enum

}  // namespace plex::datasets::h5
