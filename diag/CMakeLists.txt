# diag layer: the model against measurements (diagnosis.h is its manual).
# Knows nothing of the CLI; the `airbrake compare|diagnose|fit|synth` commands
# (tools/cmd_diag.c) are its users.
find_library(NLOPT_LIBRARY nlopt REQUIRED)
find_package(Threads REQUIRED)

# measurements (CSV, CAN logs + DBC), the model against them, the HTML report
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
