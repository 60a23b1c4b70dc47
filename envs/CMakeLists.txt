# The MuJoCo task suites. No LibTorch here: data-generation workers need only this library.
find_package(mujoco REQUIRED)

# Headless GL: OSMesa (default) or EGL surfaceless. Never both in one binary: glad would pick
# EGL and an OSMesa context would then fail to load GL.
set(PLEX_RENDER_BACKEND osmesa CACHE STRING "headless rendering backend: osmesa or egl")
set_property(CACHE PLEX_RENDER_BACKEND PROPERTY STRINGS osmesa egl)
if(PLEX_RENDER_BACKEND STREQUAL "osmesa")
  find_library(PLEX_GL_LIBRARY OSMesa REQUIRED)
  set(PLEX_GL_SOURCE core/gl_context_osmesa.cc)
elseif(PLEX_RENDER_BACKEND STREQUAL "egl")
  find_library(PLEX_GL_LIBRARY EGL REQUIRED)
  set(PLEX_GL_SOURCE core/gl_context_egl.cc)
else()
  message(FATAL_ERROR "PLEX_RENDER_BACKEND must be osmesa or egl, not '${PLEX_RENDER_BACKEND}'")
endif()

plex_add_library(envs LAYER io
  SOURCES
    core/camera_rig.cc
    core/mujoco_env.cc
    core/mujoco_util.cc
    core/renderer.cc
    ${PLEX_GL_SOURCE}
    sawyer/sawyer_env.cc
    core/scene.cc
    sawyer/task.cc
    sawyer/tasks.cc
    sawyer/tasks/button_handle.cc
    sawyer/tasks/door_drawer.cc
    sawyer/tasks/pick_place.cc
    sawyer/tasks/push.cc
    sawyer/tasks/slide.cc
    sawyer/tasks/tools.cc
    panda/human.cc
    panda/osc.cc
    panda/panda_env.cc
    panda/task.cc
    panda/tasks.cc
    panda/tasks/door.cc
    panda/tasks/lift.cc
    panda/tasks/nut_assembly.cc
    panda/tasks/pick_place.cc
    panda/tasks/stack.cc
    registry.cc
    rollout.cc
  DEPS plex::core mujoco::mujoco ${PLEX_GL_LIBRARY})
target_compile_definitions(plex_envs PUBLIC PLEX_RENDER_BACKEND_NAME="${PLEX_RENDER_BACKEND}")

# Labelled pictures and videos of episodes (OpenCV), apart so the suites need no OpenCV.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
plex_add_library(envs_video LAYER io SOURCES video.cc DEPS plex::envs ${OpenCV_LIBS})
target_include_directories(plex_envs_video PRIVATE ${OpenCV_INCLUDE_DIRS})

# installed as include/plex/envs/...; consumers keep writing #include "envs/..."
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/plex/envs
        FILES_MATCHING PATTERN "*.h")
target_include_directories(plex_envs PUBLIC $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/plex>)
