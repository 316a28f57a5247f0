add_executable(airbrake airbrake.c cmd_dbc.c)
target_include_directories(airbrake PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(airbrake PRIVATE airbrake_dbc airbrake_canlog)
set_target_properties(airbrake PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
