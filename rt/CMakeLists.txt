# rt layer: the real-time HIL node. Joins model/, dbc/ and can/ (the only
# layer that does): one cycle function, the 1 kHz POSIX loop, offline replay.
set(_rt_data_c ${CMAKE_CURRENT_BINARY_DIR}/rt_default_data.c)
add_custom_command(OUTPUT ${_rt_data_c}
  COMMAND ${CMAKE_COMMAND} -DDBC=${PROJECT_SOURCE_DIR}/dbc/airbrake.dbc -DMAP=${PROJECT_SOURCE_DIR}/dbc/airbrake.map
          -DOUT=${_rt_data_c} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${PROJECT_SOURCE_DIR}/dbc/airbrake.dbc ${PROJECT_SOURCE_DIR}/dbc/airbrake.map ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  COMMENT "Embedding the default DBC and map")

find_package(Threads REQUIRED)
add_library(airbrake_rt STATIC rt_node.c rt_vehicle.c rt_fault.c rt_loop.c rt_stats.c rt_replay.c ${_rt_data_c})
target_include_directories(airbrake_rt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(airbrake_rt PUBLIC airbrake_model airbrake_dbc airbrake_canlog airbrake_can_transport Threads::Threads m)
target_compile_definitions(airbrake_rt PRIVATE _GNU_SOURCE)
