add_executable(airbrake airbrake.c)
set_target_properties(airbrake PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
