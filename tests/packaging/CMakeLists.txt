# The release builds (cmake/ReleaseBuilds.cmake), checked as they ship:
#   packaging.*  each platform's library and mien-check read with llvm's tools
#                (check_binaries.py): allowed libraries, glibc 2.28, every mien_* exported
#   windows.*    the Windows build run under wine64: the native test suites and a C program
#                that loads mien.dll the way the add-on does
# The macOS libraries cannot run here: they are built and link-checked only.
# Every test needs the fixture "mien_release": the test release.build runs the four release
# builds and packs the extension zips first.
include(${PROJECT_SOURCE_DIR}/cmake/SystemPytest.cmake)
set(_header ${PROJECT_SOURCE_DIR}/native/include/mien/mien.h)
set(_check ${CMAKE_CURRENT_SOURCE_DIR}/check_binaries.py)

# The release builds compile in parallel themselves: the test takes both cores.
add_test(NAME release.build
  COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target mien-extension-zips)
set_tests_properties(release.build PROPERTIES
  LABELS packaging TIMEOUT 3600 PROCESSORS 2 FIXTURES_SETUP mien_release)

foreach(platform ${MIEN_RELEASE_PLATFORMS})
  mien_release_library(_library ${platform})
  set(_args --platform ${platform} --header ${_header} --library ${_library})
  if(platform STREQUAL "linux-x64")
    list(APPEND _args --executable ${MIEN_RELEASE_DIR}/${platform}/dist/mien-check)
  elseif(platform STREQUAL "windows-x64")
    list(APPEND _args --executable ${MIEN_RELEASE_DIR}/${platform}/dist/mien-check.exe)
  endif()
  add_test(NAME packaging.${platform} COMMAND ${MIEN_SYSTEM_PYTHON} ${_check} ${_args})
  set_tests_properties(packaging.${platform} PROPERTIES
    LABELS packaging TIMEOUT 120 FIXTURES_REQUIRED mien_release)
endforeach()

# The check itself fails where it should: on this machine's development build (Debian's
# shared fmt and toml++, glibc 2.36), on a library of another architecture, on a file that
# exports nothing.
mien_system_pytest(packaging.check_fails_on_bad_binaries
  ${CMAKE_CURRENT_SOURCE_DIR}/test_check_binaries.py
  LABEL packaging FIXTURES mien_release
  ENVIRONMENT MIEN_DEV_LIBRARY=$<TARGET_FILE:mien> MIEN_RELEASE_DIR=${MIEN_RELEASE_DIR}
              MIEN_HEADER=${_header})
mien_system_pytest(packaging.extension_zips ${CMAKE_CURRENT_SOURCE_DIR}/test_extension_zips.py
  LABEL packaging FIXTURES mien_release
  ENVIRONMENT MIEN_ZIP_DIR=${CMAKE_BINARY_DIR} MIEN_PROJECT_VERSION=${PROJECT_VERSION}
              MIEN_SOURCE_DIR=${PROJECT_SOURCE_DIR} MIEN_RELEASE_DIR=${MIEN_RELEASE_DIR})

# Windows under wine. Debian's wine64 package installs its loader outside PATH.
find_program(MIEN_WINE64 NAMES wine64 PATHS /usr/lib/wine NO_CACHE)
if(NOT MIEN_WINE64)
  message(WARNING "wine64 not found (Debian's wine64, tools/install-deps.sh): the windows "
                  "tests are registered to fail until it is installed")
  set(MIEN_WINE64 wine64-is-not-installed)
endif()
set(_wine_prefix ${CMAKE_BINARY_DIR}/wine-prefix)
set(_wine_env "WINEPREFIX=${_wine_prefix};WINEDEBUG=-all;WINEDLLOVERRIDES=mscoree,mshtml=")
set(_windows ${MIEN_RELEASE_DIR}/windows-x64)
find_program(MIEN_WINESERVER NAMES wineserver64 wineserver PATHS /usr/lib/wine NO_CACHE)
if(NOT MIEN_WINESERVER)
  set(MIEN_WINESERVER wineserver-is-not-installed)
endif()
# One wine server for the prefix (a stray one of an earlier run stopped first), kept running
# while the tests run (-p): when the last wine process of a prefix exits, its server shuts the
# prefix's own processes down, and a program started at that moment is refused ("wine client
# error:0: recvmsg: Connection reset by peer"). A fresh prefix takes wine a while to set up:
# done once, before the tests start wine in parallel. The server and the prefix's processes
# outlive the command: their output goes to a file, or ctest would wait for them to close it.
add_test(NAME windows.wine_prefix
  COMMAND sh -c "mkdir -p \"$WINEPREFIX\" && { \"$0\" -k >/dev/null 2>&1; \"$0\" -p </dev/null >\"$2\" 2>&1; } && \"$1\" wineboot --init </dev/null >>\"$2\" 2>&1 || { cat \"$2\"; exit 1; }"
          ${MIEN_WINESERVER} ${MIEN_WINE64} ${CMAKE_BINARY_DIR}/wine-prefix.log)
set_tests_properties(windows.wine_prefix PROPERTIES
  LABELS windows TIMEOUT 600 FIXTURES_SETUP wine_prefix ENVIRONMENT "${_wine_env}")
add_test(NAME windows.wine_server_stop COMMAND ${MIEN_WINESERVER} -k)
set_tests_properties(windows.wine_server_stop PROPERTIES
  LABELS windows TIMEOUT 120 FIXTURES_CLEANUP wine_prefix ENVIRONMENT "${_wine_env}")

foreach(area core requirements check capi)
  add_test(NAME windows.native.${area}
    COMMAND ${MIEN_WINE64} ${_windows}/native/tests/mien_${area}_tests.exe
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(windows.native.${area} PROPERTIES
    LABELS windows TIMEOUT 900 FIXTURES_REQUIRED "mien_release;wine_prefix"
    ENVIRONMENT "${_wine_env}")
endforeach()

# Z: is wine's drive for the Unix root: the program gets Windows paths, as the add-on would.
add_test(NAME windows.dll_load
  COMMAND ${MIEN_WINE64} ${_windows}/native/mien_dll_load_test.exe Z:${_windows}/dist/mien.dll
          Z:${CMAKE_CURRENT_SOURCE_DIR}/dll_load_test.toml
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(windows.dll_load PROPERTIES
  LABELS windows TIMEOUT 300 FIXTURES_REQUIRED "mien_release;wine_prefix"
  ENVIRONMENT "${_wine_env}" FAIL_REGULAR_EXPRESSION "FAIL")

# mien-check.exe gives what mien-check gives on Linux, on a real Live Link Face take with
# violations of the physical limits. Relative paths from the build folder, so that both see
# the same arguments.
set(_take ${PROJECT_SOURCE_DIR}/../shared/data/livelinkface/facial.csv)
file(RELATIVE_PATH _take_rel ${CMAKE_BINARY_DIR} ${_take})
file(RELATIVE_PATH _physical_rel ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR}/examples/requirements/arkit-physical.toml)
add_test(NAME windows.mien_check
  COMMAND ${MIEN_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/compare_mien_check.py
          --linux ${MIEN_RELEASE_DIR}/linux-x64/dist/mien-check
          --windows ${_windows}/dist/mien-check.exe --wine ${MIEN_WINE64}
          -- ${_take_rel} -r ${_physical_rel}
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(windows.mien_check PROPERTIES
  LABELS windows TIMEOUT 600 FIXTURES_REQUIRED "mien_release;wine_prefix"
  ENVIRONMENT "${_wine_env}")
