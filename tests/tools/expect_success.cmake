# Runs a command that must succeed: exit code 0 AND its output (stdout and stderr, merged in the
# order written, as CTest sees it) matching PATTERN. CTest's PASS_REGULAR_EXPRESSION alone
# ignores the exit code, so a command that printed the expected words and then failed passed.
# Usage: cmake -P expect_success.cmake -- PATTERN COMMAND [ARG...]
# The pattern and the command come after "--", not as -D definitions: -D strips trailing blanks
# (a pattern ending in a space would lose it).

# The command's arguments go into execute_process as bracket arguments, verbatim: a CMake list
# would split an argument at its ";" ("sh -c 'echo ok; exit 1'"), or not split at all after an
# unclosed "[" (which a regex may have).
set(pattern_at -1)
set(command "")
set(command_line "")
math(EXPR last "${CMAKE_ARGC} - 1")
foreach(i RANGE ${last})
  set(arg "${CMAKE_ARGV${i}}")
  if(pattern_at EQUAL -1 AND arg STREQUAL "--")
    math(EXPR pattern_at "${i} + 1")
  elseif(pattern_at GREATER -1 AND i GREATER pattern_at)
    if(arg MATCHES "]==]" OR arg MATCHES "^\n")
      message(FATAL_ERROR "expect_success.cmake: cannot pass the argument '${arg}'")
    endif()
    string(APPEND command " [==[${arg}]==]")
    string(APPEND command_line " ${arg}")
  endif()
endforeach()
if(pattern_at EQUAL -1 OR command STREQUAL "")
  message(FATAL_ERROR "usage: cmake -P expect_success.cmake -- PATTERN COMMAND [ARG...]")
endif()
set(pattern "${CMAKE_ARGV${pattern_at}}")

cmake_language(EVAL CODE "execute_process(COMMAND${command} RESULT_VARIABLE rc
                                          OUTPUT_VARIABLE out ERROR_VARIABLE out)")
# The output first, so that a failure below shows what the command said.
message("${out}")
if(NOT rc STREQUAL "0")
  message(FATAL_ERROR "expected exit 0, got ${rc}:${command_line}")
endif()
if(NOT out MATCHES "${pattern}")
  message(FATAL_ERROR "the output does not match '${pattern}':${command_line}")
endif()
