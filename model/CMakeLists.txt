# model layer: the physics. Knows nothing of CAN, sockets or the CLI.
file(GLOB _vehicle_files ${PROJECT_SOURCE_DIR}/vehicles/*.ini)
set(_vehicles_c ${CMAKE_CURRENT_BINARY_DIR}/vehicles_data.c)
add_custom_command(OUTPUT ${_vehicles_c}
  COMMAND ${CMAKE_COMMAND} -DDIR=${PROJECT_SOURCE_DIR}/vehicles -DOUT=${_vehicles_c} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${_vehicle_files} ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  COMMENT "Embedding built-in vehicles")

find_library(INIH_LIBRARY inih REQUIRED)

# the one table of units (units.h): alone, so that the dbc layer uses it without the physics
add_library(airbrake_units STATIC units.c)
target_include_directories(airbrake_units PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(airbrake_units PUBLIC m)

# every effects/*.c is built: a new effect is its file plus one line in effects.c
file(GLOB _effect_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/effects/*.c)
add_library(airbrake_model STATIC
  core.c params.c effects.c vehicle.c response.c dynamics.c ebs.c outputs.c
  thesis.c stop.c
  ${_effect_sources}
  ${_vehicles_c})
target_include_directories(airbrake_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(airbrake_model PUBLIC airbrake_units ${INIH_LIBRARY} m)
target_compile_definitions(airbrake_model PRIVATE _POSIX_C_SOURCE=200809L)
if(NOT AIRBRAKE_SANITIZE)
  target_compile_options(airbrake_model PRIVATE -O3)   # the 1 kHz path; see perf_model
endif()
