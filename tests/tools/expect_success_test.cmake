# expect_success.cmake can fail: it runs here in a child cmake on commands that print the
# expected word and then fail, that print something else, that crash, and on a pattern whose
# trailing blank must survive; and it passes a command that succeeds and says the word (on stderr
# as well as on stdout). Usage: cmake -P expect_success_test.cmake
set(script ${CMAKE_CURRENT_LIST_DIR}/expect_success.cmake)

# Runs the wrapper on PATTERN and `sh -c SHELL_CODE`; `result` says "passed" or "failed: <why>".
function(wrap pattern shell_code)
  execute_process(COMMAND ${CMAKE_COMMAND} -P ${script} -- "${pattern}" sh -c "${shell_code}"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(rc STREQUAL "0")
    set(result "passed" PARENT_SCOPE)
  else()
    set(result "failed: ${out}" PARENT_SCOPE)
  endif()
endfunction()

# Fails unless the wrapper on PATTERN and SHELL_CODE gives a result that matches EXPECTED.
function(expect pattern shell_code expected)
  wrap("${pattern}" "${shell_code}")
  if(NOT result MATCHES "${expected}")
    message(FATAL_ERROR "expect_success.cmake on '${shell_code}' with pattern '${pattern}': "
                        "expected '${expected}', got '${result}'")
  endif()
endfunction()

expect("ok" "echo ok; exit 1" "^failed: ok\n.*expected exit 0, got 1")
expect("ok" "echo ok; kill -SEGV $$" "^failed: ok\n.*expected exit 0, got Segmentation fault")
expect("ok" "echo nope" "^failed: nope\n.*the output does not match 'ok'")
expect("ok " "echo ok" "^failed: .*the output does not match 'ok '")
expect("ok" "echo ok" "^passed$")
expect("warn.*ok" "echo warn >&2; echo ok" "^passed$")
