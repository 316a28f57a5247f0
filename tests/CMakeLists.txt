# Tests: cmocka programs run by ctest. Each layer has a folder; a folder
# appears here once its layer exists.
find_library(CMOCKA_LIBRARY cmocka REQUIRED)
find_path(CMOCKA_INCLUDE_DIR cmocka.h REQUIRED)

# airbrake_test(NAME SOURCES... [LIBS libs...]) — one cmocka executable, one ctest.
function(airbrake_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_include_directories(${name} PRIVATE ${CMOCKA_INCLUDE_DIR})
  target_link_libraries(${name} PRIVATE ${T_LIBS} ${CMOCKA_LIBRARY} m)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "AIRBRAKE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

# Counts the whole process's heap allocations (the real-time contract tests).
if(NOT AIRBRAKE_SANITIZE)
  add_library(alloc_count STATIC common/alloc_count.c)
  target_include_directories(alloc_count PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
endif()

foreach(sub model dbc can rt diag tools indep)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
