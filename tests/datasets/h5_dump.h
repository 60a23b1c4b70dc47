// What a reader can see of an HDF5 file, to compare two files object by object: every
// dataset's type, shape, creation properties (layout, chunk dims, filters with their
// parameters), values and stored chunks (filter mask and bytes), and every attribute. Also the
// chunks HDF5's own filter pipeline (H5Dwrite) stores for a dataset's values: the reference
// the writer's precompressed chunks (h5::EncodeDataset) must equal byte for byte.
#pragma once

#include <gtest/gtest.h>
#include <hdf5.h>

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "datasets/io/hdf5.h"

namespace plex::testing {

struct DatasetDump {
  std::string dtype;
  std::vector<hsize_t> shape, chunk;  // chunk empty: not chunked
  std::string filters;                // "gzip(flags 1; 4)"-style: id, flags, parameters
  std::vector<uint8_t> values;        // every element in the file's type
  std::map<hsize_t, std::pair<unsigned, std::vector<uint8_t>>> chunks;  // row -> (filter mask, bytes)
  hsize_t storage_bytes = 0;
  bool operator==(const DatasetDump& o) const {
    return dtype == o.dtype && shape == o.shape && chunk == o.chunk && filters == o.filters && values == o.values &&
           chunks == o.chunks && storage_bytes == o.storage_bytes;
  }
};

struct FileDump {
  std::map<std::string, DatasetDump> datasets;  // "data/demo_0/obs/corner_image"
  std::map<std::string, std::string> attrs;     // "data/demo_0@num_samples" -> "int64 = 25"
  std::vector<std::string> groups;
};

inline std::map<hsize_t, std::pair<unsigned, std::vector<uint8_t>>> StoredChunks(hid_t ds) {
  std::map<hsize_t, std::pair<unsigned, std::vector<uint8_t>>> out;
  datasets::h5::Handle space(H5Dget_space(ds));
  hsize_t n = 0;
  H5Dget_num_chunks(ds, space.id(), &n);
  std::vector<hsize_t> offset(std::max(H5Sget_simple_extent_ndims(space.id()), 1));
  for (hsize_t i = 0; i < n; ++i) {
    unsigned mask = 0;
    haddr_t addr = 0;
    hsize_t size = 0;
    EXPECT_GE(H5Dget_chunk_info(ds, space.id(), i, offset.data(), &mask, &addr, &size), 0);
    std::vector<uint8_t> bytes(size);
    uint32_t read_mask = 0;
    EXPECT_GE(H5Dread_chunk(ds, H5P_DEFAULT, offset.data(), &read_mask, bytes.data()), 0);
    EXPECT_EQ(read_mask, mask);
    out[offset[0]] = {mask, std::move(bytes)};
  }
  return out;
}

inline DatasetDump DumpDataset(hid_t ds) {
  DatasetDump d;
  datasets::h5::Handle type(H5Dget_type(ds)), space(H5Dget_space(ds)), dcpl(H5Dget_create_plist(ds));
  d.dtype = datasets::h5::TypeName(type.id());
  d.shape.resize(std::max(H5Sget_simple_extent_ndims(space.id()), 0));
  H5Sget_simple_extent_dims(space.id(), d.shape.data(), nullptr);
  if (H5Pget_layout(dcpl.id()) == H5D_CHUNKED) {
    d.chunk.resize(d.shape.size());
    H5Pget_chunk(dcpl.id(), static_cast<int>(d.chunk.size()), d.chunk.data());
    d.chunks = StoredChunks(ds);
  }
  for (int i = 0; i < H5Pget_nfilters(dcpl.id()); ++i) {
    unsigned flags = 0, cd[8] = {0}, config = 0;
    size_t n_cd = 8;
    char name[64] = {0};
    const H5Z_filter_t id = H5Pget_filter2(dcpl.id(), i, &flags, &n_cd, cd, sizeof(name), name, &config);
    d.filters += std::to_string(id) + "(flags " + std::to_string(flags) + ";";
    for (size_t k = 0; k < n_cd; ++k) d.filters += " " + std::to_string(cd[k]);
    d.filters += ") ";
  }
  const hssize_t n = H5Sget_simple_extent_npoints(space.id());
  d.values.resize(static_cast<size_t>(std::max<hssize_t>(n, 0)) * H5Tget_size(type.id()));
  if (n > 0) {
    EXPECT_GE(H5Dread(ds, type.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, d.values.data()), 0);
  }
  d.storage_bytes = H5Dget_storage_size(ds);
  return d;
}

inline void DumpAttrs(hid_t obj, const std::string& path, FileDump* out) {
  for (const auto& name : datasets::h5::AttrNames(obj)) {
    datasets::h5::Handle a(H5Aopen(obj, name.c_str(), H5P_DEFAULT));
    datasets::h5::Handle type(H5Aget_type(a.id()));
    std::string value = datasets::h5::TypeName(type.id()) + " = ";
    value += datasets::h5::IsString(type.id()) ? *datasets::h5::ReadStringAttr(obj, name, path)
                                               : datasets::h5::AttrToString(obj, name);
    out->attrs[path + "@" + name] = value;
  }
}

inline FileDump DumpFile(const std::string& path) {
  FileDump out;
  datasets::h5::Handle f = datasets::h5::OpenFile(path, false);
  DumpAttrs(f.id(), "/", &out);
  auto visit = [](hid_t root, const char* name, const H5O_info_t* info, void* data) -> herr_t {
    auto* dump = static_cast<FileDump*>(data);
    if (std::string(name) == ".") return 0;
    datasets::h5::Handle obj(H5Oopen(root, name, H5P_DEFAULT));
    if (info->type == H5O_TYPE_DATASET) dump->datasets[name] = DumpDataset(obj.id());
    if (info->type == H5O_TYPE_GROUP) dump->groups.push_back(name);
    DumpAttrs(obj.id(), name, dump);
    return 0;
  };
  EXPECT_GE(H5Ovisit2(f.id(), H5_INDEX_NAME, H5_ITER_INC, visit, &out, H5O_INFO_BASIC), 0);
  return out;
}

// The chunks HDF5's filter pipeline stores for `ds`'s values under `ds`'s own creation
// properties (chunk dims, filters): the dataset written again with H5Dwrite into a scratch
// file in `dir`, as the writer did before it compressed chunks itself.
inline std::map<hsize_t, std::pair<unsigned, std::vector<uint8_t>>> PipelineChunks(hid_t ds, const std::string& dir) {
  const DatasetDump d = DumpDataset(ds);
  datasets::h5::Handle dcpl(H5Dget_create_plist(ds)), type(H5Dget_type(ds)), space(H5Dget_space(ds));
  datasets::h5::Handle f = datasets::h5::CreateFile(dir + "/pipeline.h5");
  datasets::h5::Handle copy(H5Dcreate2(f.id(), "x", type.id(), space.id(), H5P_DEFAULT, dcpl.id(), H5P_DEFAULT));
  EXPECT_TRUE(copy.valid());
  EXPECT_GE(H5Dwrite(copy.id(), type.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, d.values.data()), 0);
  H5Fflush(f.id(), H5F_SCOPE_GLOBAL);
  return StoredChunks(copy.id());
}

}  // namespace plex::testing
