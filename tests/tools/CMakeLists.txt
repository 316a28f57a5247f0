# tests of the airbrake command line (tools/)
add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:airbrake>)
add_test(NAME cli_diag COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_diag.sh $<TARGET_FILE:airbrake>
         $<$<BOOL:${AIRBRAKE_SANITIZE}>:sanitized>)

add_test(NAME cli_stop COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_stop.sh $<TARGET_FILE:airbrake>)
