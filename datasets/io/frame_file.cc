#include "datasets/io/frame_file.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <memory>

#include "datasets/io/mw_layout.h"
#include "datasets/io/robomimic.h"
#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/core/hash.h"
#include "plex/core/progress.h"

namespace plex::datasets {
namespace {

namespace fs = std::filesystem;

constexpr char kMagic[8] = {'P', 'L', 'E', 'X', 'F', 'R', 'M', 'S'};
constexpr uint64_t kAlign = 4096;                 // frames start on a page boundary
constexpr uint64_t kMaxHeaderBytes = 1ull << 30;  // 8-byte checksums of 134M frames
constexpr uint64_t kBlockBytes = 16ull << 20;     // conversion reads and writes this much at a time
constexpr size_t kChecksumAt = 24;                // the checksum's place in the prefix

std::atomic<bool> g_drop_pages{false};

struct FreeDctx {
  void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
};
struct FreeCctx {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};

void Put32(std::string* b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b->push_back(static_cast<char>(v >> (8 * i)));
}
void Put64(std::string* b, uint64_t v) {
  for (int i = 0; i < 8; ++i) b->push_back(static_cast<char>(v >> (8 * i)));
}
void PutString(std::string* b, const std::string& s) {
  Put32(b, static_cast<uint32_t>(s.size()));
  b->append(s);
}
uint64_t Get(std::string_view b, size_t at, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= static_cast<uint64_t>(static_cast<uint8_t>(b[at + i])) << (8 * i);
  return v;
}

// FNV-1a of the header with the checksum's own 8 bytes read as zeros
uint64_t HeaderChecksum(std::string_view h) {
  Fnv1a64 f;
  f.Add(h.data(), kChecksumAt);
  const char zeros[8] = {};
  f.Add(zeros, 8);
  f.Add(h.data() + kChecksumAt + 8, h.size() - kChecksumAt - 8);
  return f.value();
}

std::string Rebuild(const std::string& frames_path) {
  const std::string suffix = ".frames";
  std::string hdf5 = frames_path;
  if (hdf5.size() > suffix.size() && hdf5.compare(hdf5.size() - suffix.size(), suffix.size(), suffix) == 0)
    hdf5.resize(hdf5.size() - suffix.size());
  return "rebuild it with `plex frames --data " + hdf5 + "` (or delete it to read frames from the HDF5 file)";
}

// Reads the body field by field; running out of bytes is a corrupt header, never a read past it.
class Cursor {
 public:
  Cursor(std::string_view b, const std::string& where) : b_(b), where_(where) {}
  size_t left() const { return b_.size() - at_; }
  uint64_t U32(const char* what) { return Take(4, what); }
  uint64_t U64(const char* what) { return Take(8, what); }
  std::string String(const char* what, uint64_t max) {
    const uint64_t n = U32(what);
    if (n == 0 || n > max)
      Fail(std::string(what) + " has length " + std::to_string(n) + " (1 to " + std::to_string(max) + " expected)");
    if (n > left()) Fail(std::string("the header ends inside ") + what);
    std::string s(b_.substr(at_, n));
    at_ += n;
    return s;
  }
  bool RestIsZero() const {
    return std::all_of(b_.begin() + at_, b_.end(), [](char ch) { return ch == 0; });
  }
  [[noreturn]] void Fail(const std::string& why) const {
    throw UserError(where_ + ": corrupt header: " + why + "; " + Rebuild(where_));
  }

 private:
  uint64_t Take(int n, const char* what) {
    if (left() < static_cast<size_t>(n)) Fail(std::string("the header ends inside ") + what);
    const uint64_t v = Get(b_, at_, n);
    at_ += n;
    return v;
  }
  std::string_view b_;
  size_t at_ = 0;
  const std::string& where_;
};

std::string Errno() { return std::strerror(errno); }

// the whole range, or fewer bytes only at the end of the file
size_t PreadAll(int fd, uint8_t* out, size_t n, uint64_t offset, const std::string& where) {
  size_t done = 0;
  while (done < n) {
    const ssize_t r = ::pread(fd, out + done, n - done, static_cast<off_t>(offset + done));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) throw UserError(where + ": read error: " + Errno());
    if (r == 0) break;
    done += static_cast<size_t>(r);
  }
  return done;
}

void WriteAll(int fd, const void* data, size_t n, uint64_t offset, const std::string& where) {
  const auto* p = static_cast<const uint8_t*>(data);
  size_t done = 0;
  while (done < n) {
    const ssize_t r = ::pwrite(fd, p + done, n - done, static_cast<off_t>(offset + done));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) throw UserError(where + ": write failed (disk full?): " + Errno());
    done += static_cast<size_t>(r);
  }
}

struct FileStat {
  uint64_t size = 0;
  int64_t mtime_ns = 0;
};

FileStat StatFile(const std::string& path, const std::string& what) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) throw UserError(path + ": cannot " + what + ": " + Errno());
  return {static_cast<uint64_t>(st.st_size), static_cast<int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec};
}

std::string Describe(uint64_t size, int64_t mtime_ns) {
  const time_t s = static_cast<time_t>(mtime_ns / 1000000000);
  struct tm tm;
  char when[64] = "?";
  if (gmtime_r(&s, &tm)) std::strftime(when, sizeof(when), "%Y-%m-%d %H:%M:%S", &tm);
  char ns[16];
  std::snprintf(ns, sizeof(ns), ".%09lld", static_cast<long long>(mtime_ns % 1000000000));
  return std::to_string(size) + " bytes, modified " + when + ns + " UTC";
}

bool ProcessAlive(long pid) { return pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM); }

// "<out>.tmp-<pid>" of processes no longer running: what a killed conversion left
void RemoveDeadTemporaries(const std::string& out, bool say) {
  const fs::path p(out);
  const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  const std::string prefix = p.filename().string() + ".tmp-";
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    char* end = nullptr;
    const long pid = std::strtol(name.c_str() + prefix.size(), &end, 10);
    if (end == name.c_str() + prefix.size() || *end != '\0') continue;
    if (pid != ::getpid() && ProcessAlive(pid)) continue;  // a conversion running now
    std::error_code rm;
    fs::remove(e.path(), rm);
    if (!rm && say) std::fprintf(stderr, "removed %s (left by an interrupted conversion)\n", e.path().c_str());
  }
}

uint64_t RoundUp(uint64_t v, uint64_t a) { return (v + a - 1) / a * a; }

inline uint64_t Rotl(uint64_t x, int r) { return (x << r) | (x >> (64 - r)); }

// One conversion's progress on stderr: a bar redrawn on a terminal, a line per 10% otherwise.
struct Progress {
  bool enabled = false, tty = false;
  std::string label;
  uint64_t total = 0, done = 0;
  int last_decile = -1;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now(), last_draw{};
  void Add(uint64_t bytes) {
    done += bytes;
    if (!enabled) return;
    const auto now = std::chrono::steady_clock::now();
    const int decile = static_cast<int>(10 * done / std::max<uint64_t>(total, 1));
    if (tty ? (done < total && now - last_draw < std::chrono::milliseconds(200))
            : (decile == last_decile && done < total))
      return;
    last_draw = now;
    last_decile = decile;
    const double el = std::chrono::duration<double>(now - t0).count();
    const double rate = done / std::max(el, 1e-9);
    const int width = 24, fill = static_cast<int>(width * done / std::max<uint64_t>(total, 1));
    char line[512];
    std::snprintf(line, sizeof(line), "[%s%s] %s  %.1f/%.1f MiB  %.0f MiB/s  elapsed %s  ETA %s",
                  std::string(fill, '#').c_str(), std::string(width - fill, '.').c_str(), label.c_str(),
                  done / 1048576.0, total / 1048576.0, rate / 1048576.0,
                  FormatDuration(el, DurationStyle::kClock).c_str(),
                  FormatDuration(SecondsLeft(double(total - done), rate), DurationStyle::kClock).c_str());
    if (tty)
      std::fprintf(stderr, "\r%s\033[K%s", line, done >= total ? "\n" : "");
    else
      std::fprintf(stderr, "%s\n", line);
  }
};

}  // namespace

std::string FrameFilePath(const std::string& hdf5) { return hdf5 + ".frames"; }

std::vector<std::string> DatasetFiles(const std::string& path) {
  std::error_code ec;
  if (!fs::is_directory(path, ec)) return {path};
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(path)) {
    const std::string name = e.path().filename().string();
    const std::string ext = e.path().extension().string();
    if (name.find(".tmp-") != std::string::npos) continue;  // an unfinished gen-data file
    if (ext == ".hdf5" || ext == ".h5") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw UserError(path + ": directory holds no .hdf5 files");
  return files;
}

uint64_t FrameChecksum(const uint8_t* data, size_t n) {
  // eight lanes of 8-byte words, each step (xor, multiply by an odd constant, rotate) a bijection
  // of the lane, so a changed word always changes its lane and the result; one multiply per word
  // and eight independent chains keep the multiplier busy (~10 GB/s here, FNV-1a's byte-serial
  // chain under 1); the rotation carries the product's high bits down into the next multiply
  constexpr uint64_t kP = 0x9E3779B185EBCA87ull;
  constexpr int kLanes = 8;
  uint64_t lane[kLanes];
  for (int l = 0; l < kLanes; ++l) lane[l] = kP * static_cast<uint64_t>(l + 1);
  size_t i = 0;
  for (; i + 8 * kLanes <= n; i += 8 * kLanes) {
    for (int l = 0; l < kLanes; ++l) {
      uint64_t w;
      std::memcpy(&w, data + i + 8 * l, 8);
      lane[l] = Rotl((lane[l] ^ w) * kP, 29);
    }
  }
  uint64_t h = n;
  for (int l = 0; l < kLanes; ++l) h = Rotl(h, 17) + lane[l];
  for (; i < n; ++i) h = (h ^ data[i]) * Fnv1a64::kPrime;
  return SplitMix64(h);
}

std::string EncodeFrameHeader(FrameHeader h) {
  std::string b(kFramePrefixBytes, '\0');
  Put32(&b, static_cast<uint32_t>(h.height));
  Put32(&b, static_cast<uint32_t>(h.width));
  Put32(&b, static_cast<uint32_t>(h.keys.size()));
  for (const auto& k : h.keys) PutString(&b, k);
  Put64(&b, h.source.size);
  Put64(&b, static_cast<uint64_t>(h.source.mtime_ns));
  Put32(&b, static_cast<uint32_t>(h.source.names.size()));
  for (size_t t = 0; t < h.source.names.size(); ++t) {
    PutString(&b, h.source.names[t]);
    Put64(&b, static_cast<uint64_t>(h.source.lengths[t]));
  }
  for (uint64_t o : h.offsets) Put64(&b, o);
  for (uint32_t n : h.sizes) Put32(&b, n);
  for (uint64_t c : h.checksums) Put64(&b, c);
  b.resize(RoundUp(b.size(), kAlign), '\0');
  std::memcpy(&b[0], kMagic, 8);
  std::string prefix;
  Put32(&prefix, kFrameFileVersion);
  Put32(&prefix, static_cast<uint32_t>(h.codec));
  Put64(&prefix, b.size());
  Put64(&prefix, 0);  // the checksum, below
  Put64(&prefix, h.file_bytes);
  std::memcpy(&b[8], prefix.data(), prefix.size());
  const uint64_t sum = HeaderChecksum(b);
  for (int i = 0; i < 8; ++i) b[kChecksumAt + i] = static_cast<char>(sum >> (8 * i));
  return b;
}

FrameHeader DecodeFrameHeader(std::string_view b, uint64_t file_bytes, const std::string& where) {
  auto fail = [&](const std::string& why) { throw UserError(where + ": " + why); };
  if (!b.empty() && std::memcmp(b.data(), kMagic, std::min<size_t>(b.size(), 8)) != 0)
    fail("not a plex frame file (it does not start with PLEXFRMS); " + Rebuild(where));
  if (file_bytes < kFramePrefixBytes || b.size() < kFramePrefixBytes)
    fail("truncated: " + std::to_string(std::min<uint64_t>(file_bytes, b.size())) +
         " bytes, shorter than the 64-byte start of a frame file; " + Rebuild(where));
  const uint64_t version = Get(b, 8, 4);
  if (version != kFrameFileVersion)
    fail("frame file format version " + std::to_string(version) + ", this plex reads version " +
         std::to_string(kFrameFileVersion) + "; " + Rebuild(where));
  FrameHeader h;
  const uint64_t codec = Get(b, 12, 4);
  if (codec > static_cast<uint32_t>(FrameCodec::kZstd))
    fail("corrupt header: codec " + std::to_string(codec) + " (0 raw or 1 zstd expected); " + Rebuild(where));
  h.codec = static_cast<FrameCodec>(codec);
  h.header_bytes = Get(b, 16, 8);
  h.file_bytes = Get(b, 32, 8);
  if (h.header_bytes < kAlign || h.header_bytes % kAlign != 0 || h.header_bytes > kMaxHeaderBytes)
    fail("corrupt header: its size field says " + std::to_string(h.header_bytes) +
         " bytes (a multiple of 4096 up to 1 GiB expected); " + Rebuild(where));
  if (h.header_bytes > file_bytes || b.size() < h.header_bytes)
    fail("truncated: " + std::to_string(file_bytes) + " bytes, but its header alone is " +
         std::to_string(h.header_bytes) + "; " + Rebuild(where));
  const std::string_view head = b.substr(0, h.header_bytes);
  if (HeaderChecksum(head) != Get(b, kChecksumAt, 8))
    fail("header checksum mismatch (the header is corrupt); " + Rebuild(where));
  if (h.file_bytes != file_bytes)
    fail(std::string(file_bytes < h.file_bytes ? "truncated: " : "") + std::to_string(file_bytes) +
         " bytes, but its header describes " + std::to_string(h.file_bytes) +
         (file_bytes < h.file_bytes ? " (an interrupted copy?)" : " (data appended to it?)") + "; " + Rebuild(where));

  Cursor c(head.substr(kFramePrefixBytes), where);
  h.height = static_cast<int64_t>(c.U32("the image height"));
  h.width = static_cast<int64_t>(c.U32("the image width"));
  if (h.height < 1 || h.height > 65535 || h.width < 1 || h.width > 65535)
    c.Fail("images of " + std::to_string(h.height) + "x" + std::to_string(h.width));
  const uint64_t nk = c.U32("the key count");
  if (nk < 1 || nk > 64) c.Fail(std::to_string(nk) + " image keys (1 to 64 expected)");
  for (uint64_t k = 0; k < nk; ++k) {
    h.keys.push_back(c.String("an image key", 1024));
    if (std::count(h.keys.begin(), h.keys.end(), h.keys.back()) > 1) c.Fail("the key '" + h.keys.back() + "' twice");
  }
  h.source.size = c.U64("the source size");
  h.source.mtime_ns = static_cast<int64_t>(c.U64("the source mtime"));
  const uint64_t nt = c.U32("the trajectory count");
  // every trajectory needs a name, a count and its offsets: a count the bytes cannot hold is corrupt
  if (nt > c.left() / (4 + 1 + 8 + 8 * nk)) c.Fail(std::to_string(nt) + " trajectories in a header this size");
  for (uint64_t t = 0; t < nt; ++t) {
    h.source.names.push_back(c.String("a trajectory name", 4096));
    const uint64_t n = c.U64("a frame count");
    if (n > (1ull << 40)) c.Fail(h.source.names.back() + ": " + std::to_string(n) + " frames");
    h.source.lengths.push_back(static_cast<int64_t>(n));
  }
  if (nt * nk > c.left() / 8) c.Fail("the header ends inside the frame offsets");
  for (uint64_t i = 0; i < nt * nk; ++i) h.offsets.push_back(c.U64("a frame offset"));
  uint64_t frames = 0;  // bounded by the bytes left: one checksum each
  for (uint64_t t = 0; t < nt; ++t) {
    frames += nk * static_cast<uint64_t>(h.source.lengths[t]);
    if (frames > c.left() / 8) c.Fail("the header ends inside the frame checksums");
  }
  const bool zstd = h.codec == FrameCodec::kZstd;
  const uint64_t fb = static_cast<uint64_t>(h.frame_bytes());
  if (zstd) {
    if (frames > c.left() / 12) c.Fail("the header ends inside the compressed sizes");
    const uint64_t bound = ZSTD_compressBound(fb);
    h.sizes.resize(frames);
    for (uint64_t i = 0; i < frames; ++i) {
      h.sizes[i] = static_cast<uint32_t>(c.U32("a compressed size"));
      if (h.sizes[i] == 0 || h.sizes[i] > bound)
        c.Fail("frame " + std::to_string(i) + " of the file has a compressed size of " + std::to_string(h.sizes[i]) +
               " bytes (1 to " + std::to_string(bound) + " expected)");
    }
  }
  // frames follow the header contiguously, trajectory by trajectory, key by key, to the end
  uint64_t at = h.header_bytes, i = 0;
  for (uint64_t t = 0; t < nt; ++t) {
    for (uint64_t k = 0; k < nk; ++k) {
      const uint64_t off = h.offsets[t * nk + k], n = static_cast<uint64_t>(h.source.lengths[t]);
      if (off != at)
        c.Fail(h.source.names[t] + ": " + h.keys[k] + ": frames at byte " + std::to_string(off) + ", expected " +
               std::to_string(at));
      uint64_t bytes = 0;  // < 2^40 frames of < 2^32 bytes: no overflow
      if (zstd)
        for (uint64_t j = 0; j < n; ++j) bytes += h.sizes[i + j];
      if (zstd ? bytes > file_bytes - at : n > (file_bytes - at) / fb)
        fail("truncated: " + h.source.names[t] + ": " + h.keys[k] + ": " + std::to_string(n) + " frames from byte " +
             std::to_string(at) + " run past the end of the file (" + std::to_string(file_bytes) + " bytes); " +
             Rebuild(where));
      at += zstd ? bytes : n * fb;
      i += n;
    }
  }
  if (at != file_bytes)
    c.Fail("the frames end at byte " + std::to_string(at) + ", the file at " + std::to_string(file_bytes));
  h.checksums.resize(frames);
  for (uint64_t j = 0; j < frames; ++j) h.checksums[j] = c.U64("a frame checksum");
  if (!c.RestIsZero()) c.Fail("non-zero bytes after the last checksum");
  return h;
}

FrameFile::FrameFile(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw UserError(path + ": cannot open the frame file: " + Errno());
  try {
    struct stat st;
    if (::fstat(fd_, &st) != 0) throw UserError(path + ": cannot stat the frame file: " + Errno());
    if (!S_ISREG(st.st_mode)) throw UserError(path + ": not a regular file");
    const uint64_t size = static_cast<uint64_t>(st.st_size);
    std::string head(std::min<uint64_t>(size, kFramePrefixBytes), '\0');
    PreadAll(fd_, reinterpret_cast<uint8_t*>(head.data()), head.size(), 0, path);
    // the whole header when the prefix is sane; Decode names what is wrong otherwise
    if (head.size() == kFramePrefixBytes && std::memcmp(head.data(), kMagic, 8) == 0) {
      const uint64_t hb = Get(head, 16, 8);
      if (hb > kFramePrefixBytes && hb <= size && hb <= kMaxHeaderBytes) {
        head.resize(hb);
        const size_t got = PreadAll(fd_, reinterpret_cast<uint8_t*>(head.data()), hb, 0, path);
        head.resize(got);
      }
    }
    h_ = DecodeFrameHeader(head, size, path);
    int64_t first = 0;
    for (size_t t = 0; t < h_.source.names.size(); ++t)
      for (size_t k = 0; k < h_.keys.size(); ++k) {
        first_frame_.push_back(first);
        first += h_.source.lengths[t];
      }
    if (h_.codec == FrameCodec::kZstd) {  // Decode checked that the sizes tile the file
      frame_at_.reserve(h_.sizes.size() + 1);
      frame_at_.push_back(h_.header_bytes);
      for (uint32_t n : h_.sizes) frame_at_.push_back(frame_at_.back() + n);
    }
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

FrameFile::~FrameFile() {
  if (fd_ >= 0) ::close(fd_);
}

int FrameFile::KeyIndex(const std::string& key) const {
  for (size_t k = 0; k < h_.keys.size(); ++k)
    if (h_.keys[k] == key) return static_cast<int>(k);
  return -1;
}

void FrameFile::CheckSource(const std::string& hdf5, const std::vector<std::string>& names,
                            const std::vector<int64_t>& lengths) const {
  const FileStat now = StatFile(hdf5, "read the source of " + path_);
  const FrameSource& was = h_.source;
  std::string why;
  if (now.size != was.size || now.mtime_ns != was.mtime_ns) {
    why = "it was made from " + hdf5 + " at " + Describe(was.size, was.mtime_ns) + ", and that file is now " +
          Describe(now.size, now.mtime_ns);
  } else if (names.size() != was.names.size()) {
    why =
        "it holds " + std::to_string(was.names.size()) + " trajectories, " + hdf5 + " " + std::to_string(names.size());
  } else {
    for (size_t t = 0; t < names.size() && why.empty(); ++t)
      if (names[t] != was.names[t] || lengths.at(t) != was.lengths[t])
        why = "trajectory " + std::to_string(t) + " is " + was.names[t] + " of " + std::to_string(was.lengths[t]) +
              " frames here, " + names[t] + " of " + std::to_string(lengths.at(t)) + " in " + hdf5;
  }
  if (!why.empty()) throw UserError(path_ + ": stale: " + why + "; " + Rebuild(path_));
}

void FrameFile::ReadFrames(size_t t, size_t key, int64_t start, int64_t count, uint8_t* out) const {
  const size_t nk = h_.keys.size();
  if (t >= size() || key >= nk || start < 0 || count < 0 || start + count > h_.source.lengths[t])
    throw UserError(path_ + ": frames [" + std::to_string(start) + ", " + std::to_string(start + count) +
                    ") asked of trajectory " + std::to_string(t) + " key " + std::to_string(key) +
                    ", which the file does not hold");
  const uint64_t fb = static_cast<uint64_t>(h_.frame_bytes());
  const int64_t first = first_frame_[t * nk + key] + start;
  const std::string where = path_ + ": " + h_.source.names[t] + ": " + h_.keys[key];
  const bool zstd = h_.codec == FrameCodec::kZstd;
  // raw: the frames themselves, straight into `out`; zstd: their compressed bytes, into this
  // thread's buffer
  thread_local std::vector<uint8_t> packed;
  const uint64_t offset = zstd ? frame_at_[first] : h_.offsets[t * nk + key] + static_cast<uint64_t>(start) * fb;
  const size_t n = zstd ? frame_at_[first + count] - offset : static_cast<size_t>(count) * fb;
  if (zstd) packed.resize(n);
  const size_t got = PreadAll(fd_, zstd ? packed.data() : out, n, offset, where);
  if (got != n)
    throw UserError(where + ": the file ends at byte " + std::to_string(offset + got) +
                    ", inside these frames (truncated after it was opened?); " + Rebuild(path_));
  if (g_drop_pages.load(std::memory_order_relaxed)) {
    // whole pages around the range; random advice so the kernel reads no more than asked
    const uint64_t page = static_cast<uint64_t>(::sysconf(_SC_PAGESIZE));
    const uint64_t lo = offset / page * page;
    ::posix_fadvise(fd_, static_cast<off_t>(lo), static_cast<off_t>(RoundUp(offset + n, page) - lo),
                    POSIX_FADV_DONTNEED);
    ::posix_fadvise(fd_, 0, 0, POSIX_FADV_RANDOM);
  }
  auto check = [&](int64_t i) {
    if (FrameChecksum(out + i * fb, fb) != h_.checksums[first + i])
      throw UserError(where + ": frame " + std::to_string(start + i) +
                      " does not match its checksum (the file is corrupt); " + Rebuild(path_));
  };
  if (!zstd) {
    for (int64_t i = 0; i < count; ++i) check(i);
    return;
  }
  thread_local std::unique_ptr<ZSTD_DCtx, FreeDctx> dctx(ZSTD_createDCtx());
  if (!dctx) throw std::bad_alloc();
  for (int64_t i = 0; i < count; ++i) {
    const uint64_t from = frame_at_[first + i] - offset, size = frame_at_[first + i + 1] - frame_at_[first + i];
    const size_t r = ZSTD_decompressDCtx(dctx.get(), out + i * fb, fb, packed.data() + from, size);
    if (ZSTD_isError(r) || r != fb)
      throw UserError(where + ": frame " + std::to_string(start + i) + " does not decompress to " + std::to_string(fb) +
                      " bytes (" +
                      (ZSTD_isError(r) ? std::string("zstd: ") + ZSTD_getErrorName(r) : std::to_string(r) + " bytes") +
                      "; the file is corrupt); " + Rebuild(path_));
    check(i);  // while the frame is in the cache
  }
}

void FrameFile::VerifyAll() const {
  const int64_t fb = h_.frame_bytes();
  const int64_t block = std::max<int64_t>(1, static_cast<int64_t>(kBlockBytes) / fb);
  std::vector<uint8_t> buf;
  for (size_t t = 0; t < size(); ++t)
    for (size_t k = 0; k < h_.keys.size(); ++k)
      for (int64_t s = 0; s < h_.source.lengths[t]; s += block) {
        const int64_t n = std::min(block, h_.source.lengths[t] - s);
        buf.resize(static_cast<size_t>(n * fb));
        ReadFrames(t, k, s, n, buf.data());
      }
}

void SetDropPagesAfterRead(bool on) { g_drop_pages.store(on); }

namespace {

// One HDF5 file as the conversion sees it: its trajectories, image keys and a frame reader.
struct Source {
  FrameSource id;
  int64_t height = 0, width = 0;
  std::vector<std::string> image_keys;  // every convertible key
  std::shared_ptr<RobomimicReader> rm;  // one of the two
  std::shared_ptr<MwLayoutReader> mw;
  void Read(size_t t, const std::string& key, int64_t start, int64_t count, uint8_t* out) const {
    if (mw)
      mw->ReadFrames(t, start, count, out);
    else
      rm->ReadFrames(t, key, start, count, out);
  }
};

Source OpenSource(const std::string& hdf5) {
  Source s;
  const FileStat st = StatFile(hdf5, "open it");
  s.id.size = st.size;
  s.id.mtime_ns = st.mtime_ns;
  if (IsMwLayout(hdf5)) {
    s.mw = std::make_shared<MwLayoutReader>(hdf5);
    const MwLayoutReader* r = s.mw.get();
    for (size_t i = 0; i < r->size(); ++i) {
      s.id.names.push_back(r->names()[i]);
      s.id.lengths.push_back(r->length(i));
    }
    s.height = r->height();
    s.width = r->width();
    s.image_keys = {"observations"};
    return s;
  }
  s.rm = std::make_shared<RobomimicReader>(hdf5);
  const RobomimicReader* r = s.rm.get();
  for (const auto& d : r->info().demos) {
    s.id.names.push_back(d.name);
    s.id.lengths.push_back(d.num_samples);
  }
  if (!r->info().demos.empty())
    for (const auto& k : r->info().demos[0].keys)
      if (k.path.rfind("obs/", 0) == 0 && k.dtype == "uint8" && k.shape.size() == 4 && k.shape[3] == 3)
        s.image_keys.push_back(k.path.substr(4));
  return s;
}

// The keys asked for, as the file names them; every demo must hold each as [N,H,W,3] uint8 of
// one size (what a store needs).
std::vector<std::string> ResolveKeys(const std::string& hdf5, Source* s, const std::vector<std::string>& asked) {
  auto list = [&] {
    std::string l;
    for (const auto& k : s->image_keys) l += (l.empty() ? "" : ", ") + k;
    return l.empty() ? std::string("none") : l;
  };
  std::vector<std::string> keys;
  for (const auto& a : asked) {
    std::string k = a;
    if (std::count(s->image_keys.begin(), s->image_keys.end(), k) == 0) {
      k = a == "corner" && s->image_keys == std::vector<std::string>{"observations"} ? "observations" : a + "_image";
      if (std::count(s->image_keys.begin(), s->image_keys.end(), k) == 0)
        throw UserError(hdf5 + ": --cameras " + a + ": no such image key (image keys: " + list() + ")");
    }
    if (std::count(keys.begin(), keys.end(), k) == 0) keys.push_back(k);
  }
  if (asked.empty()) keys = s->image_keys;
  if (keys.empty()) throw UserError(hdf5 + ": holds no uint8 [N,H,W,3] image datasets under obs/ to convert");
  if (s->rm) {
    for (const auto& d : s->rm->info().demos) {
      for (const auto& key : keys) {
        const KeyInfo* k = d.Find("obs/" + key);
        const std::string where = hdf5 + ": " + d.name + ": obs/" + key;
        if (!k) throw UserError(where + ": missing (the first demo has it)");
        if (k->dtype != "uint8" || k->shape.size() != 4 || k->shape[3] != 3)
          throw UserError(where + ": " + k->dtype + " of " + std::to_string(k->shape.size()) +
                          " dimensions, expected uint8 (N, H, W, 3) images");
        if (s->height == 0) {
          s->height = k->shape[1];
          s->width = k->shape[2];
        } else if (k->shape[1] != s->height || k->shape[2] != s->width) {
          throw UserError(where + ": images are " + std::to_string(k->shape[1]) + "x" + std::to_string(k->shape[2]) +
                          ", earlier ones " + std::to_string(s->height) + "x" + std::to_string(s->width) +
                          " (convert keys of one size together: --cameras)");
        }
      }
    }
  }
  // (the Meta-World reader checked every trajectory's images)
  if (s->height < 1 || s->width < 1 || s->height > 65535 || s->width > 65535)
    throw UserError(hdf5 + ": images of " + std::to_string(s->height) + "x" + std::to_string(s->width) +
                    " cannot go into a frame file");
  return keys;
}

}  // namespace

FrameSource CurrentSource(const std::string& hdf5) { return OpenSource(hdf5).id; }

const char* FrameCodecName(FrameCodec c) { return c == FrameCodec::kZstd ? "zstd" : "raw"; }

FrameCodec ParseFrameCodec(const std::string& name) {
  if (name == "zstd") return FrameCodec::kZstd;
  if (name == "raw") return FrameCodec::kRaw;
  throw UserError("frame codec '" + name + "': unknown (valid: zstd, raw)");
}

FrameFileResult WriteFrameFile(const std::string& hdf5, const FrameFileOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  FrameFileResult result;
  result.path = FrameFilePath(hdf5);
  const std::string& out = result.path;
  RemoveDeadTemporaries(out, o.progress);
  Source src = OpenSource(hdf5);
  const std::vector<std::string> keys = ResolveKeys(hdf5, &src, o.keys);
  result.trajectories = static_cast<int64_t>(src.id.names.size());
  for (int64_t n : src.id.lengths) result.frames += n;

  // an up-to-date file holding every key asked for is kept
  std::error_code ec;
  if (!o.force && fs::exists(out, ec)) {
    try {
      FrameFile f(out);
      f.CheckSource(hdf5, src.id.names, src.id.lengths);
      bool all = true;
      for (const auto& k : keys) all = all && f.KeyIndex(k) >= 0;
      const bool same_codec = f.header().codec == o.codec;
      if (all && same_codec) {
        result.bytes = f.header().file_bytes;
        result.raw_bytes = static_cast<uint64_t>(result.frames) * f.header().keys.size() * f.header().frame_bytes();
        return result;
      }
      if (o.progress)
        std::fprintf(stderr, "%s: rebuilding it: %s\n", out.c_str(),
                     !all ? "it lacks keys asked for"
                          : (std::string("it is stored ") + FrameCodecName(f.header().codec) + ", " +
                             FrameCodecName(o.codec) + " asked for")
                                .c_str());
    } catch (const UserError& e) {
      if (o.progress) std::fprintf(stderr, "rebuilding: %s\n", e.what());
    }
  }

  FrameHeader h;
  h.height = src.height;
  h.width = src.width;
  h.codec = o.codec;
  h.keys = keys;
  h.source = src.id;
  const size_t frames = static_cast<size_t>(result.frames) * keys.size();
  h.checksums.assign(frames, 0);
  if (o.codec == FrameCodec::kZstd) h.sizes.assign(frames, 0);
  h.offsets.assign(src.id.names.size() * keys.size(), 0);
  h.header_bytes = EncodeFrameHeader(h).size();  // the size does not depend on the values
  const uint64_t fb = static_cast<uint64_t>(h.frame_bytes());
  result.raw_bytes = frames * fb;

  Progress progress;
  progress.enabled = o.progress;
  progress.tty = ::isatty(2);
  progress.label = fs::path(out).filename().string();
  progress.total = result.raw_bytes;
  const std::string tmp = TempPathFor(out);
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw UserError(out + ": cannot create " + tmp + ": " + Errno());
  int64_t writes = 0;
  auto wrote = [&] {
    ++writes;
    fault::Point("frames-write", out);
    if (o.after_write) o.after_write(writes);
  };
  try {
    // zeros where the header goes: a file cut short never starts with the magic
    const std::string placeholder(h.header_bytes, '\0');
    WriteAll(fd, placeholder.data(), placeholder.size(), 0, out);
    wrote();
    const int64_t block = std::max<int64_t>(1, static_cast<int64_t>(kBlockBytes / fb));
    std::vector<uint8_t> buf, packed;
    std::unique_ptr<ZSTD_CCtx, FreeCctx> cctx;
    if (o.codec == FrameCodec::kZstd) {
      cctx.reset(ZSTD_createCCtx());
      if (!cctx) throw std::bad_alloc();
    }
    const size_t bound = ZSTD_compressBound(fb);
    size_t frame = 0;
    uint64_t at = h.header_bytes;
    for (size_t t = 0; t < src.id.names.size(); ++t)
      for (size_t k = 0; k < keys.size(); ++k) {
        h.offsets[t * keys.size() + k] = at;
        for (int64_t s = 0; s < src.id.lengths[t]; s += block) {
          const int64_t n = std::min(block, src.id.lengths[t] - s);
          buf.resize(static_cast<size_t>(n) * fb);
          src.Read(t, keys[k], s, n, buf.data());
          const std::vector<uint8_t>* put = &buf;
          if (cctx) {  // each image on its own, so a window decodes just its frames
            packed.resize(static_cast<size_t>(n) * bound);
            size_t used = 0;
            for (int64_t i = 0; i < n; ++i) {
              const size_t r =
                  ZSTD_compressCCtx(cctx.get(), packed.data() + used, bound, buf.data() + i * fb, fb, kZstdLevel);
              if (ZSTD_isError(r)) throw UserError(out + ": zstd: " + ZSTD_getErrorName(r));
              h.sizes[frame + static_cast<size_t>(i)] = static_cast<uint32_t>(r);
              used += r;
            }
            packed.resize(used);
            put = &packed;
          }
          for (int64_t i = 0; i < n; ++i) h.checksums[frame++] = FrameChecksum(buf.data() + i * fb, fb);
          WriteAll(fd, put->data(), put->size(), at, out);
          at += put->size();
          wrote();
          progress.Add(buf.size());
        }
      }
    h.file_bytes = at;
    result.bytes = at;
    const std::string header = EncodeFrameHeader(h);
    WriteAll(fd, header.data(), header.size(), 0, out);
    wrote();
    if (::close(fd) != 0) {
      fd = -1;
      throw UserError(out + ": closing " + tmp + " failed (disk full?): " + Errno());
    }
    fd = -1;
    // a file rewritten meanwhile would leave frames of two versions under one identity
    const FileStat after = StatFile(hdf5, "read it again");
    if (after.size != src.id.size || after.mtime_ns != src.id.mtime_ns)
      throw UserError(hdf5 + ": changed while its frame file was written; run `plex frames` again");
    CommitFile(tmp, out);
  } catch (...) {
    if (fd >= 0) ::close(fd);
    std::error_code rm;
    fs::remove(tmp, rm);
    throw;
  }
  result.written = true;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace plex::datasets
