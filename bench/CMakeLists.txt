# bench: the HIL test stand (scripts: run.sh, bench/README.md) and its test
# peers in C: the reference ABS client (abs_ref.h), an ABS ECU that sees only
# wheel speeds — `airbrake stop --abs` and the rt tests drive the vehicle layer
# with it.
add_library(airbrake_abs_ref STATIC abs_ref.c)
target_include_directories(airbrake_abs_ref PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(airbrake_abs_ref PUBLIC airbrake_model)
