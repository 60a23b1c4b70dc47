# A researcher's experiment outside the plex tree: find_package(plex) and link plex::models.
cmake_minimum_required(VERSION 3.18)
project(my_experiment LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(plex REQUIRED)
add_executable(my_experiment my_experiment.cc)
target_link_libraries(my_experiment PRIVATE plex::models)
