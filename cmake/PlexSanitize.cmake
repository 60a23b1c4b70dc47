# PLEX_SANITIZE=ON builds every target with AddressSanitizer + UndefinedBehaviorSanitizer.
# scripts/check-sanitizers.sh configures such a build (build-asan/) and builds and runs only the
# torch-free targets: LibTorch itself is not instrumented, and the torch tests would take hours.
option(PLEX_SANITIZE "Build with ASan + UBSan (see scripts/check-sanitizers.sh)" OFF)
if(PLEX_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
