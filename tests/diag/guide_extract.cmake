# guide_extract.cmake — the example effects of docs/effects.md, as a reader
# copies them: every ```c block whose first line is "/* model/effects/NAME.c"
# becomes the file NAME.c in DIR (at configure time; CMake re-runs when the
# page changes).  Sets OUT_VAR to the list of files.
function(guide_extract md dir out_var)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${md})
  file(READ ${md} text)
  string(REPLACE ";" "@SEMI@" text "${text}")          # C's ';' would split CMake lists
  string(REPLACE "\n" "@NL@" text "${text}")
  string(ASCII 1 fence)                                  # every fence (a line starting ```) -> one character
  string(REPLACE "@NL@```" "${fence}" text "${text}")
  string(REGEX MATCHALL "${fence}c@NL@/\\* model/effects/[a-z_0-9]+\\.c[^${fence}]*${fence}" blocks "${text}")
  set(files)
  foreach(b IN LISTS blocks)
    string(REGEX REPLACE "^${fence}c@NL@/\\* model/effects/([a-z_0-9]+)\\.c.*" "\\1" name "${b}")
    string(REGEX REPLACE "^${fence}c@NL@" "" body "${b}")
    string(REGEX REPLACE "${fence}$" "@NL@" body "${body}")
    string(REPLACE "@NL@" "\n" body "${body}")
    string(REPLACE "@SEMI@" ";" body "${body}")
    file(WRITE ${dir}/${name}.c.new "${body}")
    configure_file(${dir}/${name}.c.new ${dir}/${name}.c COPYONLY)   # rewritten only when it changed
    list(APPEND files ${dir}/${name}.c)
  endforeach()
  list(LENGTH files n)
  if(n EQUAL 0)
    message(FATAL_ERROR "${md}: no example effect (a ```c block starting with /* model/effects/NAME.c)")
  endif()
  set(${out_var} ${files} PARENT_SCOPE)
endfunction()
