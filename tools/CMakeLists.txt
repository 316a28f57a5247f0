# tools: the airbrake CLI (one program, subcommands).
find_library(NLOPT_LIBRARY nlopt REQUIRED)
find_package(Threads REQUIRED)
add_library(airbrake_tools STATIC cli.c thesis.c stop.c abs_ref.c)
target_include_directories(airbrake_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(airbrake_tools PUBLIC airbrake_model)
target_compile_definitions(airbrake_tools PRIVATE _POSIX_C_SOURCE=200809L)

# measurements (CSV, candump + DBC) and the model against them
add_library(airbrake_diag STATIC measure.c diag.c report.c)
target_include_directories(airbrake_diag PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# airbrake_rt for the built-in DBC and map only (rt_default_*_text), so that nothing is read from the source tree
target_link_libraries(airbrake_diag PUBLIC airbrake_model airbrake_dbc airbrake_canlog airbrake_rt ${NLOPT_LIBRARY} Threads::Threads m)
target_compile_definitions(airbrake_diag PRIVATE _POSIX_C_SOURCE=200809L)
if(NOT AIRBRAKE_SANITIZE)
  target_compile_options(airbrake_diag PRIVATE -O3)   # the fitting loop; see perf_diagnose
endif()

# calibration against measured single numbers (airbrake fit --targets)
add_library(airbrake_calib STATIC calib.c)
target_include_directories(airbrake_calib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(airbrake_calib PUBLIC airbrake_model ${NLOPT_LIBRARY} m)

add_executable(airbrake airbrake.c cmd_model.c cmd_dbc.c cmd_rt.c cmd_diag.c cmd_pedal.c cmd_stop.c)
target_include_directories(airbrake PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(airbrake PRIVATE airbrake_calib airbrake_tools airbrake_diag airbrake_dbc airbrake_canlog airbrake_rt)
target_compile_definitions(airbrake PRIVATE _GNU_SOURCE)
set_target_properties(airbrake PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
