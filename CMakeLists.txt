# airbrake: real-time HIL emulator of a heavy-vehicle air brake system.
# Layers: model/ (physics), dbc/ (signals), can/ (frames), rt/ (1 kHz loop),
# diag/ (the model against measurements),
# tools/ (the `airbrake` CLI), bench/ (the HIL test stand and its test peers),
# perf/ (micro-benchmarks), tests/ (cmocka, run by ctest).
cmake_minimum_required(VERSION 3.18)
project(airbrake VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(AIRBRAKE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AIRBRAKE_FUZZ "Build libFuzzer targets (needs clang)" OFF)

add_compile_options(-Wall -Wextra -Werror)
if(AIRBRAKE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

include(CTest)

add_subdirectory(model)
add_subdirectory(dbc)
add_subdirectory(can)
add_subdirectory(rt)
add_subdirectory(diag)
add_subdirectory(bench)
add_subdirectory(tools)
add_subdirectory(perf)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()

# ---- install and package --------------------------------------------------------
# `cmake --install build [--prefix P]`: the program in bin/, its data (the
# default DBC and map, the built-in vehicles as files to copy and edit) in
# share/airbrake/, the README in share/doc/airbrake/. The program itself reads
# none of them: the DBC, map and vehicles are built in (rt/embed.cmake,
# model/embed.cmake); --dbc, --map and --vehicle FILE take the installed copies.
include(GNUInstallDirs)
install(TARGETS airbrake RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES dbc/airbrake.dbc dbc/airbrake.map dbc/airbrake_ecu.dbc dbc/airbrake_ecu.map DESTINATION ${CMAKE_INSTALL_DATADIR}/airbrake/dbc)
install(DIRECTORY vehicles/ DESTINATION ${CMAKE_INSTALL_DATADIR}/airbrake/vehicles FILES_MATCHING PATTERN "*.ini")
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

# `cpack -G DEB` (in the build directory): a Debian package for Debian 12.
set(CPACK_PACKAGE_NAME airbrake)
set(CPACK_PACKAGE_VENDOR "airbrake")
set(CPACK_PACKAGE_CONTACT "airbrake maintainers <airbrake@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "real-time HIL emulator of a heavy-vehicle pneumatic brake system")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON) # libnlopt0, libsocketcan2, libc6 from the binary (dpkg-shlibdeps)
set(CPACK_STRIP_FILES ON)
include(CPack)

if(BUILD_TESTING)
  add_test(NAME package_deb COMMAND bash ${PROJECT_SOURCE_DIR}/tests/package/deb.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  # the package is made from the release build: a sanitizer build embeds source paths
  # for its reports, which the test (rightly) refuses in an installed binary
  set_tests_properties(package_deb PROPERTIES LABELS no-sanitize)
endif()
if(BUILD_TESTING)
  # the README's synopsis lines name only options the subcommands' --help shows,
  # and every option a --help shows is one the parser takes
  add_test(NAME help_vs_readme COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/package/help_vs_readme.py
           $<TARGET_FILE:airbrake> ${PROJECT_SOURCE_DIR}/README.md $<$<BOOL:${AIRBRAKE_SANITIZE}>:sanitized>)
endif()
