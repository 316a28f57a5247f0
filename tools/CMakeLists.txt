# tools: the airbrake CLI (one program, subcommands); its option parser (cli.c).
find_package(Threads REQUIRED)
add_library(airbrake_tools STATIC cli.c)
target_include_directories(airbrake_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(airbrake_tools PUBLIC airbrake_model airbrake_canlog)
target_compile_definitions(airbrake_tools PRIVATE _POSIX_C_SOURCE=200809L)

add_executable(airbrake airbrake.c cmd_model.c cmd_dbc.c cmd_rt.c cmd_diag.c cmd_pedal.c cmd_stop.c)
target_include_directories(airbrake PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(airbrake PRIVATE airbrake_calib airbrake_tools airbrake_abs_ref airbrake_diag airbrake_dbc airbrake_canlog airbrake_rt)
target_compile_definitions(airbrake PRIVATE _GNU_SOURCE)
set_target_properties(airbrake PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
