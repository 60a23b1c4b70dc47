#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz/*_fuzz.cc) with clang under ASan + UBSan and runs
# each for a bounded time on its committed seed corpus (tests/fuzz/corpus/<name>, remade by
# tests/fuzz/make-seeds.sh). Any crash, leak, sanitizer report or timeout fails CI and leaves
# the reproducer in $OUT/<target>.artifacts/.
#   pickle_fuzz      the restricted pickle reader (torch.save files)
#   robomimic_fuzz   the Robomimic HDF5 reader, as `plex data inspect` and the trainer use it
#   mw_layout_fuzz   the reader of the authors' Meta-World HDF5 layout
#   frame_file_fuzz  the frame-file reader (<file>.frames, lazy stores' one-pread windows)
#   config_fuzz      the strict YAML configs with --set overrides, and their round trip
#   torch_save_fuzz  the torch.save reader (authors' checkpoints), with LibTorch linked
#   PLEX_FUZZ_SECONDS  seconds per target (default 60; the landing check runs 600)
#   PLEX_FUZZ_TARGETS  which targets to run (default: all of the above)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
SECONDS_PER_TARGET=${PLEX_FUZZ_SECONDS:-60}
OUT=${PLEX_FUZZ_DIR:-build-fuzz}
mkdir -p "$OUT"
FLAGS=(-std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -I.)
read -r -a HDF5 <<< "$(pkg-config --cflags --libs hdf5)"
HDF5+=(-lz)  # datasets/io/hdf5.cc deflates chunks itself (H5Dwrite_chunk)
# LibTorch (Debian's, built with gcc) links fine into an ASan + UBSan clang binary (tried:
# torch_save_fuzz, config_fuzz): the sanitizers see our code and what LibTorch allocates;
# LibTorch's own code is not instrumented. One LibTorch leak on bad zip files is suppressed
# (tests/fuzz/lsan.supp).
TORCH=(-I/usr/include/torch/csrc/api/include -D_GLIBCXX_USE_CXX11_ABI=1 -ltorch -ltorch_cpu -lc10)
export LSAN_OPTIONS=suppressions=$PWD/tests/fuzz/lsan.supp:print_suppressions=0

TARGETS=(${PLEX_FUZZ_TARGETS:-pickle_fuzz robomimic_fuzz mw_layout_fuzz frame_file_fuzz config_fuzz torch_save_fuzz})
JOBS=${PLEX_JOBS:-$(nproc)}

build() {  # target sources... [flags...]: in the background, PLEX_JOBS at a time
  local target=$1; shift
  [[ " ${TARGETS[*]} " == *" $target "* ]] || return 0
  while [ "$(jobs -rp | wc -l)" -ge "$JOBS" ]; do wait -n || true; done
  echo "check-fuzz: building $target"
  rm -f "$OUT/$target"
  clang++ "${FLAGS[@]}" "tests/fuzz/${target}.cc" "$@" -o "$OUT/$target" > "$OUT/$target.build.log" 2>&1 &
}
build torch_save_fuzz plex/models/torch_save.cc plex/core/pickle.cc plex/core/files.cc "${TORCH[@]}"
# (training/config.cc asks torch::cuda::is_available() for `device: cuda`)
build config_fuzz plex/core/config.cc datasets/sampling/config.cc plex/models/config.cc plex/training/config.cc -lyaml-cpp "${TORCH[@]}"
build robomimic_fuzz tests/fuzz/h5_recipe.cc datasets/io/robomimic.cc datasets/io/mw_layout.cc datasets/io/hdf5.cc plex/core/files.cc "${HDF5[@]}"
build mw_layout_fuzz tests/fuzz/h5_recipe.cc datasets/io/mw_layout.cc datasets/io/hdf5.cc plex/core/files.cc "${HDF5[@]}"
# (frame_file.cc converts with the HDF5 readers, so they are linked though the target reads no HDF5)
build frame_file_fuzz datasets/io/frame_file.cc datasets/io/robomimic.cc datasets/io/mw_layout.cc datasets/io/hdf5.cc \
  plex/core/files.cc plex/core/progress.cc "${HDF5[@]}" -lzstd
build pickle_fuzz plex/core/pickle.cc
wait
for target in "${TARGETS[@]}"; do
  if [ ! -x "$OUT/$target" ]; then
    cat "$OUT/$target.build.log" >&2
    echo "check-fuzz: $target did not build" >&2
    exit 1
  fi
done

fuzz() {  # target: runs it, leaves $OUT/<target>.log and, on a finding, $OUT/<target>.failed
  local target=$1 corpus="tests/fuzz/corpus/${1%_fuzz}" work="$OUT/${1}_corpus"
  mkdir -p "$work" "$OUT/$target.artifacts"
  rm -f "$OUT/$target.failed"
  "$OUT/$target" -max_total_time="$SECONDS_PER_TARGET" -timeout=5 -rss_limit_mb=1024 -print_final_stats=1 \
    -artifact_prefix="$OUT/$target.artifacts/" "$work" "$corpus" > "$OUT/$target.log" 2>&1 || touch "$OUT/$target.failed"
}
# PLEX_JOBS targets at a time (each is one process, ~0.5 GB)
for target in "${TARGETS[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$JOBS" ]; do wait -n || true; done
  echo "check-fuzz: $target for ${SECONDS_PER_TARGET}s (seeds: tests/fuzz/corpus/${target%_fuzz})"
  fuzz "$target" &
done
wait
status=0
for target in "${TARGETS[@]}"; do
  if [ -e "$OUT/$target.failed" ]; then
    tail -40 "$OUT/$target.log" >&2
    echo "check-fuzz: $target failed; reproducer(s): $(ls "$OUT/$target.artifacts")" >&2
    status=1
    continue
  fi
  echo "check-fuzz: $target"
  grep -E "^(#[0-9]+\s+DONE|stat::(number_of_executed_units|average_exec_per_sec|new_units_added|peak_rss_mb))" "$OUT/$target.log"
done
[ "$status" -eq 0 ] || exit 1
echo "check-fuzz: OK"
