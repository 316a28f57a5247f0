find_library(SUNDIALS_CVODE sundials_cvode REQUIRED)
find_library(SUNDIALS_NVECSERIAL sundials_nvecserial REQUIRED)
add_library(ref_cvode STATIC ref_cvode.c)
target_link_libraries(ref_cvode PUBLIC airbrake_model ${SUNDIALS_CVODE} ${SUNDIALS_NVECSERIAL})
target_include_directories(ref_cvode PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

airbrake_test(test_reference SOURCES test_reference.c LIBS ref_cvode)
airbrake_test(test_thesis SOURCES test_thesis.c LIBS airbrake_model)
airbrake_test(test_vehicle SOURCES test_vehicle.c LIBS airbrake_model)
airbrake_test(test_effects SOURCES test_effects.c LIBS airbrake_model)
airbrake_test(test_step SOURCES test_step.c LIBS airbrake_model)
target_link_options(test_step PRIVATE -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc)
airbrake_test(test_physical SOURCES test_physical.c LIBS airbrake_model)
airbrake_test(test_calibration SOURCES test_calibration.c LIBS airbrake_calib)
target_compile_definitions(test_calibration PRIVATE AB_TARGETS_CSV="${PROJECT_SOURCE_DIR}/vehicles/thesis_tests.csv")
airbrake_test(test_dynamics SOURCES test_dynamics.c LIBS airbrake_abs_ref)
target_compile_definitions(test_dynamics PRIVATE AB_SRC_DIR="${PROJECT_SOURCE_DIR}") # the bench's abs road
if(NOT AIRBRAKE_SANITIZE)   # counts every malloc of the process: not under ASan
  airbrake_test(test_dynamics_noheap SOURCES test_dynamics.c LIBS airbrake_abs_ref alloc_count)
  target_compile_definitions(test_dynamics_noheap PRIVATE DYN_ALLOC_COUNT AB_SRC_DIR="${PROJECT_SOURCE_DIR}")
endif()
airbrake_test(test_ebs SOURCES test_ebs.c LIBS airbrake_model)
# The vehicle layer against scipy integrating the same equations (an independent implementation).
foreach(_v serial prototype)
  add_test(NAME dynamics_xcheck_scipy_${_v}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/xcheck_dynamics.py $<TARGET_FILE:airbrake>
                   --vehicle ${_v} --vehicles-dir ${PROJECT_SOURCE_DIR}/vehicles)
endforeach()
