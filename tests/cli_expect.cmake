# Runs one command and checks its exit status and its output together: CTest's
# PASS_REGULAR_EXPRESSION alone ignores the exit status, so a command that printed the right
# line and then failed (or crashed) would pass. Used by plex_cli_test() in tests/CMakeLists.txt.
#
#   cmake -DEXIT=<n> [-DMATCH=<regex>] [-DKEEP=<path>] -P cli_expect.cmake -- <program> [args...]
#
# EXIT: the exit status expected (0 for success). MATCH: a CMake regex the combined stdout and
# stderr must match. KEEP: a path that must still exist afterwards. A C++ backtrace or
# "terminate called" in the output always fails.
set(cmd "")
set(after_dashes FALSE)
math(EXPR last "${CMAKE_ARGC} - 1")
foreach(i RANGE 0 ${last})
  if(after_dashes)
    list(APPEND cmd "${CMAKE_ARGV${i}}")
  elseif("${CMAKE_ARGV${i}}" STREQUAL "--")
    set(after_dashes TRUE)
  endif()
endforeach()
if(NOT cmd)
  message(FATAL_ERROR "cli_expect: no command after --")
endif()
if(NOT DEFINED EXIT)
  set(EXIT 0)
endif()

execute_process(COMMAND ${cmd} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
message("${out}")
set(failed "")
if(NOT "${rc}" STREQUAL "${EXIT}")
  string(APPEND failed "exit status '${rc}', expected ${EXIT}\n")
endif()
if(DEFINED MATCH AND NOT "${out}" MATCHES "${MATCH}")
  string(APPEND failed "the output does not match: ${MATCH}\n")
endif()
if(DEFINED KEEP AND NOT EXISTS "${KEEP}")
  string(APPEND failed "${KEEP} is gone: the command destroyed an input\n")
endif()
foreach(bad "terminate called" "Exception raised from" "frame #0: ")
  string(FIND "${out}" "${bad}" at)
  if(NOT at EQUAL -1)
    string(APPEND failed "the output shows a C++ backtrace or abort ('${bad}')\n")
  endif()
endforeach()
if(failed)
  list(JOIN cmd " " shown)
  message(FATAL_ERROR "cli_expect: ${shown}\n${failed}")
endif()
