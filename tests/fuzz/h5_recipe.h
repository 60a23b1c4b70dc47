// Structure-aware input for the HDF5 fuzz targets: the fuzz input is a recipe that builds a
// (always well-formed) HDF5 file through the HDF5 API, so the fuzzer explores what our readers
// do with any layout, dtype, shape, attribute and link, rather than libhdf5's own parser. Raw
// corrupt files are not fed to libhdf5: 1.10.8 crashes on them within seconds in code we cannot
// fix (a SEGV in H5HG_read on a variable-length string whose global-heap index is corrupt was
// the first, after ~1000 inputs), which would make a CI gate useless.
//
// The recipe is read front to back; bytes past the end read as zero, so every input is valid.
// An operation HDF5 refuses (a duplicate name, a link to nothing) is skipped.
//   op      u8 % 7: 0 group, 1 dataset, 2 attribute, 3 soft link, 4 hard link,
//                   5 named datatype, 6 external link
//   path    u8 n (1 + n % 4 components), each a name
//   name    u8 c: c < kNames.size() picks kNames[c], otherwise a literal of 1 + (c % 16)
//           bytes ('/' and NUL read as '_')
//   type    u8 % 17: uint8 int8 int16 int32 int64 uint64 float32 float64 bool-enum (h5py's)
//           enum{A=0,B=5} fixed-string(u8 % 16 + 1) vlen-string compound{int32,float64}
//           int32[2] int32-big-endian float64-big-endian vlen(int32)
//   dim     u8 d: d < 0xf8 is d; 0xf8.. picks 1000, 65536, 2^31-1, 2^32, 2^40, 2^62, 2^63, 2^64-2
//   group     path
//   dataset   path type, u8 flags (rank = (flags & 7) % 5, bit 3 chunked, bit 4 gzip), dims,
//             then the data: strings as `string` each, numbers as a u8 length n and n bytes
//             repeated over the array (written only when the array has <= 4096 elements;
//             larger ones are chunked and left unwritten: fill values, no storage)
//   attribute path (the object) name type, u8 n (0: scalar, else n % 4 values), then the
//             values as for a dataset
//   soft link path, then the target as a u8 length and bytes; hard link path, path (existing)
//   external link path, then a target path inside "missing.h5"
//   string  u8 c: c < kNames.size() picks kNames[c], else a u8 length and that many bytes
// tests/fuzz/h5_recipe.py writes recipes of real files (the seeds: tests/fuzz/make-seeds.sh).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace plex::fuzz {

// Writes the file `recipe` describes to `path` (replacing it).
void BuildHdf5(const uint8_t* recipe, size_t size, const std::string& path);

// What both HDF5 targets do per process and per input: keep libhdf5's free lists (each open
// callocs a metadata cache that ASan would otherwise map afresh), build the input's file,
// run `read` on it, and trap if the builder or the reader left an HDF5 object open.
// PLEX_FUZZ_KEEP=FILE keeps a copy of the built file, to look at what an input builds.
void InitHdf5Fuzzing();
void RunHdf5Input(const uint8_t* data, size_t size, const std::function<void(const std::string& path)>& read);

}  // namespace plex::fuzz

// The libFuzzer entry points of an HDF5 reader target: `read(path)` runs on each built file.
#define PLEX_HDF5_FUZZ_TARGET(read)                                         \
  extern "C" int LLVMFuzzerInitialize(int*, char***) {                      \
    plex::fuzz::InitHdf5Fuzzing();                                          \
    return 0;                                                               \
  }                                                                         \
  extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) { \
    plex::fuzz::RunHdf5Input(data, size, read);                             \
    return 0;                                                               \
  }
