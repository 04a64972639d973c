# Dependencies of a self-contained (cross) build, under the target names the development build
# gets from Debian's packages, so native/ links the same names in both builds:
#   fmt, toml++, nlohmann-json, CLI11   header-only, nothing to ship beside libmien
#   GoogleTest, GoogleMock              compiled from Debian's sources with the target's compiler
# Only these headers are copied into the build folder and put on the include path: adding
# /usr/include itself would let the host's C library headers override the target's.

set(MIEN_HEADER_ONLY_INCLUDE "${CMAKE_BINARY_DIR}/portable-include")
foreach(dir fmt toml++ nlohmann CLI)
  if(NOT EXISTS /usr/include/${dir})
    message(FATAL_ERROR "/usr/include/${dir} is missing: install the Debian packages of "
                        "tools/install-deps.sh (libfmt-dev, libtomlplusplus-dev, "
                        "nlohmann-json3-dev, libcli11-dev)")
  endif()
  file(COPY /usr/include/${dir} DESTINATION ${MIEN_HEADER_ONLY_INCLUDE})
endforeach()

add_library(fmt::fmt INTERFACE IMPORTED)
target_include_directories(fmt::fmt SYSTEM INTERFACE ${MIEN_HEADER_ONLY_INCLUDE})
target_compile_definitions(fmt::fmt INTERFACE FMT_HEADER_ONLY=1)

add_library(PkgConfig::TOMLPLUSPLUS INTERFACE IMPORTED)
target_include_directories(PkgConfig::TOMLPLUSPLUS SYSTEM INTERFACE ${MIEN_HEADER_ONLY_INCLUDE})
target_compile_definitions(PkgConfig::TOMLPLUSPLUS INTERFACE TOML_HEADER_ONLY=1)

add_library(nlohmann_json::nlohmann_json INTERFACE IMPORTED)
target_include_directories(nlohmann_json::nlohmann_json SYSTEM INTERFACE ${MIEN_HEADER_ONLY_INCLUDE})

add_library(CLI11::CLI11 INTERFACE IMPORTED)
target_include_directories(CLI11::CLI11 SYSTEM INTERFACE ${MIEN_HEADER_ONLY_INCLUDE})

set(MIEN_GOOGLETEST_SOURCE /usr/src/googletest CACHE PATH "GoogleTest's sources (Debian's googletest)")
function(mien_portable_googletest)
  set(gt ${MIEN_GOOGLETEST_SOURCE}/googletest)
  set(gm ${MIEN_GOOGLETEST_SOURCE}/googlemock)
  if(NOT EXISTS ${gt}/src/gtest-all.cc OR NOT EXISTS ${gm}/src/gmock-all.cc)
    message(FATAL_ERROR "GoogleTest's sources are not in ${MIEN_GOOGLETEST_SOURCE}: install "
                        "Debian's googletest package or pass -DMIEN_GOOGLETEST_SOURCE=DIR")
  endif()
  # One translation unit each (gtest-all.cc, gmock-all.cc), as GoogleTest's own build does.
  add_library(mien_gtest STATIC ${gt}/src/gtest-all.cc ${gm}/src/gmock-all.cc)
  target_include_directories(mien_gtest SYSTEM PUBLIC ${gt}/include ${gm}/include)
  target_include_directories(mien_gtest PRIVATE ${gt} ${gm})
  add_library(mien_gtest_main STATIC ${gt}/src/gtest_main.cc)
  target_link_libraries(mien_gtest_main PUBLIC mien_gtest)
  add_library(GTest::gtest ALIAS mien_gtest)
  add_library(GTest::gmock ALIAS mien_gtest)
  add_library(GTest::gtest_main ALIAS mien_gtest_main)
endfunction()
