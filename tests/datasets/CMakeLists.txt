# Dataset tests are compiled into plex_tests (see ../CMakeLists.txt).
