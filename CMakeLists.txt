# airbrake: real-time HIL emulator of a heavy-vehicle air brake system.
# Layers: model/ (physics), dbc/ (signals), can/ (frames), rt/ (1 kHz loop),
# tools/ (the `airbrake` CLI and benchmarks), tests/ (cmocka, run by ctest).
cmake_minimum_required(VERSION 3.18)
project(airbrake VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(AIRBRAKE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AIRBRAKE_FUZZ "Build libFuzzer targets (needs clang)" OFF)

add_compile_options(-Wall -Wextra -Werror)
if(AIRBRAKE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

include(CTest)

add_subdirectory(model)
add_subdirectory(dbc)
add_subdirectory(can)
add_subdirectory(rt)
add_subdirectory(tools)
add_subdirectory(bench)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
