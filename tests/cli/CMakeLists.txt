# smoothctl end to end: every subcommand as a child process against real smoothd processes on
# free loopback ports, with Debian's python3, numpy and scipy computing the expected numbers
# (run_cli_tests.py). The system interpreter on purpose: the packages are Debian's.
add_test(NAME smoothctl_cli
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/run_cli_tests.py
          --smoothd $<TARGET_FILE:smoothd> --smoothctl $<TARGET_FILE:smoothctl>
          --source-dir ${PROJECT_SOURCE_DIR})
# About 40 s on two cores; the bound only keeps a hung child from stalling the suite.
set_tests_properties(smoothctl_cli PROPERTIES TIMEOUT 240)
# The filters beyond the paper (filters_test.py), each against its definition computed here: a
# test of its own, so that a failure names the new filters apart from the paper's.
add_test(NAME smoothctl_cli_filters
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/run_cli_tests.py
          --smoothd $<TARGET_FILE:smoothd> --smoothctl $<TARGET_FILE:smoothctl>
          --source-dir ${PROJECT_SOURCE_DIR} filters_test)
set_tests_properties(smoothctl_cli_filters PROPERTIES TIMEOUT 240)
# The HTML report (report_test.py), driven in headless Chromium through chromedriver: a test of
# its own, as it starts a browser.
add_test(NAME smoothctl_cli_report
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/run_cli_tests.py
          --smoothd $<TARGET_FILE:smoothd> --smoothctl $<TARGET_FILE:smoothctl>
          --source-dir ${PROJECT_SOURCE_DIR} report_test)
set_tests_properties(smoothctl_cli_report PROPERTIES TIMEOUT 300)
