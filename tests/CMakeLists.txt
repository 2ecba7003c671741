find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB_RECURSE KEYPOSE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(keypose_tests ${KEYPOSE_TEST_SOURCES} support/test_data.cpp support/raw_motion.cpp
               support/base64.cpp)
target_include_directories(keypose_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(keypose_tests PRIVATE keypose keypose_warnings GTest::gtest_main GTest::gmock
                      Eigen3::Eigen nlohmann_json::nlohmann_json PkgConfig::SNDFILE PkgConfig::SQLITE3 PkgConfig::HTTPLIB)
target_compile_definitions(keypose_tests PRIVATE
  KEYPOSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  KEYPOSE_CLI_PATH="$<TARGET_FILE:keypose_cli>")
add_dependencies(keypose_tests keypose_cli)
gtest_discover_tests(keypose_tests DISCOVERY_TIMEOUT 60
                     PROPERTIES ENVIRONMENT "KEYPOSE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")

# The study server under load while it is SIGKILLed and restarted: every acknowledged vote must
# be in the database (tests/study/kill_load.cpp; its figures are in the test's output).
add_executable(keypose_study_kill_load study/kill_load.cpp)
target_link_libraries(keypose_study_kill_load PRIVATE keypose keypose_warnings nlohmann_json::nlohmann_json
                      PkgConfig::HTTPLIB)
add_test(NAME study_kill_load
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/study/run_kill_load.sh $<TARGET_FILE:keypose_cli>
                 $<TARGET_FILE:keypose_study_kill_load>)
set_tests_properties(study_kill_load PROPERTIES TIMEOUT 400)

# Independent numpy implementation of the reduction numbers (Table 1), run against the CLI.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME pca_crosscheck_numpy
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/crosscheck/run_pca_crosscheck.sh $<TARGET_FILE:keypose_cli>
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(pca_crosscheck_numpy PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED:")
endif()

# Independent check of the beat-evaluation measures against mir_eval (Debian's python3-mir-eval,
# installed for /usr/bin/python3), through the CLI's JSON output: seeded random perturbations of
# generated annotations, and our tracker on the shared beat set (skipped visibly when absent).
if(EXISTS /usr/bin/python3)
  set(KEYPOSE_CHECK_PYTHON /usr/bin/python3)
elseif(Python3_Interpreter_FOUND)
  set(KEYPOSE_CHECK_PYTHON ${Python3_EXECUTABLE})
endif()
if(KEYPOSE_CHECK_PYTHON)
  set(beat_eval_check ${CMAKE_CURRENT_SOURCE_DIR}/crosscheck/beat_eval_crosscheck.py)
  add_test(NAME beat_eval_crosscheck_mir_eval_random
           COMMAND ${KEYPOSE_CHECK_PYTHON} ${beat_eval_check} $<TARGET_FILE:keypose_cli> random)
  add_test(NAME beat_eval_crosscheck_mir_eval_shared
           COMMAND ${KEYPOSE_CHECK_PYTHON} ${beat_eval_check} $<TARGET_FILE:keypose_cli> shared
                   ${PROJECT_SOURCE_DIR}/../shared/data)
  set_tests_properties(beat_eval_crosscheck_mir_eval_random beat_eval_crosscheck_mir_eval_shared
                       PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED:")
endif()

# The Beat Align Scores (FACT / AIST++ and Bailando, docs/method.md "Alignment scores") of the
# shared dances recomputed with NumPy/SciPy (Debian's python3-scipy) from the two definitions,
# against `keypose score --format json` at 60 Hz and native; the prepared positions come from the
# Python module, so the check needs it (skipped visibly without it, SciPy or the data).
if(KEYPOSE_CHECK_PYTHON AND TARGET keypose_python)
  add_test(NAME bas_crosscheck_scipy
           COMMAND ${KEYPOSE_CHECK_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/crosscheck/bas_crosscheck.py
                   $<TARGET_FILE:keypose_cli> ${PROJECT_SOURCE_DIR}/../shared/data)
  set_tests_properties(bas_crosscheck_scipy PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED:" TIMEOUT 900
    ENVIRONMENT "PYTHONPATH=${KEYPOSE_PYTHON_BUILD_DIR};PYTHONDONTWRITEBYTECODE=1")
else()
  add_test(NAME bas_crosscheck_scipy
           COMMAND ${CMAKE_COMMAND} -E echo "SKIPPED: bas_crosscheck_scipy: needs /usr/bin/python3 and the keypose Python module")
  set_tests_properties(bas_crosscheck_scipy PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED:")
endif()

# The reference values of the study's statistics (tests/study/stats_test.cpp) against exact
# 60-digit decimal arithmetic (Python's standard library only) and, when installed, scipy.
if(KEYPOSE_CHECK_PYTHON)
  add_test(NAME study_stats_crosscheck
           COMMAND ${KEYPOSE_CHECK_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/crosscheck/study_stats_crosscheck.py
                   check ${CMAKE_CURRENT_SOURCE_DIR}/study/stats_test.cpp)
endif()

# The HTML report in real headless Chromium (Debian's, driven by playwright-core; docs/report.md):
# the built-in example's report and a shared dance's load without a console error, every plot is
# drawn, the player plays in sync with the song, blind mode hides the labels. Screenshots of each
# section land in test-artifacts/report/<name>/ of the build folder. Skipped visibly ("SKIPPED:")
# when Chromium, Node.js or tests/browser/node_modules is missing, or the shared data is absent.
# The two share one lock: each runs a browser, and the player's timing checks want the cores.
foreach(report_case demo shared)
  add_test(NAME report_browser_${report_case}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/browser/run_report_test.sh ${report_case}
                   $<TARGET_FILE:keypose_cli> ${PROJECT_SOURCE_DIR}
                   ${PROJECT_BINARY_DIR}/test-artifacts/report/${report_case})
  set_tests_properties(report_browser_${report_case} PROPERTIES
                       SKIP_REGULAR_EXPRESSION "SKIPPED:" TIMEOUT 600 RESOURCE_LOCK browser)
endforeach()

# compare.html (docs/compare.md) run in headless Chromium by --dump-dom: no console error, the
# summary and one table row per keypose, worst first (tests/browser/run_compare_page_test.sh).
add_test(NAME compare_page_browser
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/browser/run_compare_page_test.sh $<TARGET_FILE:keypose_cli>)
set_tests_properties(compare_page_browser PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED:" TIMEOUT 300
                     RESOURCE_LOCK browser)

# The study's participant page (`keypose study serve`) in headless Chromium: consent, every trial
# with the player and the song, a reload that resumes, the server SIGKILLed and restarted in the
# middle, the end page, a clean SIGTERM, the votes in the database as the page sent them
# (tests/browser/run_study_test.sh): a study of two built-in examples, and one of two shared
# dances. Skipped visibly like the report's.
foreach(study_case demo shared)
  add_test(NAME study_browser_${study_case}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/browser/run_study_test.sh ${study_case} $<TARGET_FILE:keypose_cli>
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(study_browser_${study_case} PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED:" TIMEOUT 300
                       RESOURCE_LOCK browser)
endforeach()

# The trial page against participants who use every control (issue 22): every control of every
# trial page clicked in shuffled orders, the labels checked after each against the tracks the
# server sent and the poses drawn, every stored vote against the figure chosen, a broken page's
# vote refused (tests/browser/study_controls.test.mjs). Skipped visibly like the others.
foreach(study_case demo shared)
  add_test(NAME study_controls_browser_${study_case}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/browser/run_study_test.sh ${study_case} $<TARGET_FILE:keypose_cli>
                   ${PROJECT_SOURCE_DIR} controls)
  set_tests_properties(study_controls_browser_${study_case} PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED:"
                       TIMEOUT 600 RESOURCE_LOCK browser)
endforeach()

# The Python module (tests/python, pytest; docs/python.md) from the build tree: PYTHONPATH is the
# build's python/ folder and conftest.py refuses any other keypose. Two tests: what runs on the
# built-in example, and what needs the shared data (skipped visibly when it is absent). When the
# module is not built (KEYPOSE_PYTHON=OFF, no pybind11, the sanitizer build) both say why and skip.
if(TARGET keypose_python)
  foreach(python_case local shared)
    if(python_case STREQUAL "shared")
      set(python_marks "shared")
    else()
      set(python_marks "not shared")
    endif()
    add_test(NAME python_bindings_${python_case}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider -m ${python_marks}
                     ${CMAKE_CURRENT_SOURCE_DIR}/python)
    set_tests_properties(python_bindings_${python_case} PROPERTIES
      ENVIRONMENT "PYTHONPATH=${KEYPOSE_PYTHON_BUILD_DIR};KEYPOSE_PYTHON_BUILD_DIR=${KEYPOSE_PYTHON_BUILD_DIR};KEYPOSE_CLI=$<TARGET_FILE:keypose_cli>;KEYPOSE_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1"
      TIMEOUT 600)
  endforeach()
  set_tests_properties(python_bindings_shared PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED:")
else()
  foreach(python_case local shared)
    add_test(NAME python_bindings_${python_case}
             COMMAND ${CMAKE_COMMAND} -E echo "SKIPPED: python_bindings_${python_case}: ${KEYPOSE_PYTHON_SKIP_REASON}")
    set_tests_properties(python_bindings_${python_case} PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED:")
  endforeach()
endif()
