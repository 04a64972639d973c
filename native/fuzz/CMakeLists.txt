# libFuzzer targets (clang only): configure a separate build with
#   cmake -S . -B ../build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DMIEN_BUILD_FUZZERS=ON \
#         -DMIEN_BUILD_BLENDER_TESTS=OFF -DMIEN_BUILD_BENCHMARKS=OFF
# The fuzzer compiles the engine sources itself, instrumented for coverage and with
# AddressSanitizer + UndefinedBehaviorSanitizer, so the rest of the build is unaffected.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "MIEN_BUILD_FUZZERS needs clang (libFuzzer); no fuzz targets are built")
  return()
endif()

set(MIEN_NATIVE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/..)
# The checker (src/check, capi/check.cpp) is not part of this target: the fuzz driver makes
# models without check state (see make_check_state in fuzz_requirements.cpp). Lip-sync is, for
# the C ABI it serves, with the checker's UTF-8 test that its text reader uses.
file(GLOB MIEN_FUZZ_ENGINE_SOURCES CONFIGURE_DEPENDS
  ${MIEN_NATIVE_DIR}/src/core/*.cpp
  ${MIEN_NATIVE_DIR}/src/requirements/*.cpp
  ${MIEN_NATIVE_DIR}/src/lipsync/*.cpp
  ${MIEN_NATIVE_DIR}/src/check/utf8.cpp
  ${MIEN_NATIVE_DIR}/src/capi/*.cpp)
list(FILTER MIEN_FUZZ_ENGINE_SOURCES EXCLUDE REGEX "/capi/check\\.cpp$")

add_executable(mien_fuzz_requirements fuzz_requirements.cpp ${MIEN_FUZZ_ENGINE_SOURCES})
target_include_directories(mien_fuzz_requirements PRIVATE ${MIEN_NATIVE_DIR}/include ${MIEN_NATIVE_DIR}/src)
target_link_libraries(mien_fuzz_requirements PRIVATE PkgConfig::TOMLPLUSPLUS fmt::fmt nlohmann_json::nlohmann_json)
target_compile_definitions(mien_fuzz_requirements PRIVATE MIEN_VERSION="${PROJECT_VERSION}")
set(MIEN_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
target_compile_options(mien_fuzz_requirements PRIVATE ${MIEN_FUZZ_FLAGS} -g -O1)
target_link_options(mien_fuzz_requirements PRIVATE ${MIEN_FUZZ_FLAGS})

# The checker: the Live Link Face reader alone, and the whole mien-check command (its source
# built without main). One instrumented copy of the engine, checker included, serves both.
file(GLOB MIEN_FUZZ_CHECK_SOURCES CONFIGURE_DEPENDS
  ${MIEN_NATIVE_DIR}/src/core/*.cpp
  ${MIEN_NATIVE_DIR}/src/requirements/*.cpp
  ${MIEN_NATIVE_DIR}/src/capi/*.cpp
  ${MIEN_NATIVE_DIR}/src/check/*.cpp
  ${MIEN_NATIVE_DIR}/src/lipsync/*.cpp)
add_library(mien_fuzz_check_engine OBJECT ${MIEN_FUZZ_CHECK_SOURCES})
target_include_directories(mien_fuzz_check_engine PUBLIC ${MIEN_NATIVE_DIR}/include ${MIEN_NATIVE_DIR}/src)
target_link_libraries(mien_fuzz_check_engine PUBLIC PkgConfig::TOMLPLUSPLUS fmt::fmt nlohmann_json::nlohmann_json)
target_compile_definitions(mien_fuzz_check_engine PUBLIC MIEN_VERSION="${PROJECT_VERSION}")
# Coverage only where the input is handled; the sanitizers everywhere.
target_compile_options(mien_fuzz_check_engine PRIVATE -fsanitize=fuzzer-no-link,address,undefined
                       -fno-omit-frame-pointer -fno-sanitize-recover=undefined -g -O1)

add_executable(mien_fuzz_livelinkface fuzz_livelinkface.cpp $<TARGET_OBJECTS:mien_fuzz_check_engine>)
target_link_libraries(mien_fuzz_livelinkface PRIVATE mien_fuzz_check_engine)

find_package(CLI11 REQUIRED)
add_executable(mien_fuzz_check fuzz_mien_check.cpp ${MIEN_NATIVE_DIR}/tools/mien_check.cpp
               ${MIEN_NATIVE_DIR}/tools/batch.cpp ${MIEN_NATIVE_DIR}/tools/junit.cpp
               $<TARGET_OBJECTS:mien_fuzz_check_engine>)
target_link_libraries(mien_fuzz_check PRIVATE mien_fuzz_check_engine CLI11::CLI11)
target_compile_definitions(mien_fuzz_check PRIVATE MIEN_CHECK_NO_MAIN
                           MIEN_FUZZ_EXPRESSIONS_DIR="${PROJECT_SOURCE_DIR}/expressions")
foreach(t mien_fuzz_livelinkface mien_fuzz_check)
  target_compile_options(${t} PRIVATE ${MIEN_FUZZ_FLAGS} -g -O1)
  target_link_options(${t} PRIVATE ${MIEN_FUZZ_FLAGS})
endforeach()
