# libmien: the engine. Knows nothing of Blender; its only door is include/mien/mien.h.
if(MIEN_PORTABLE_BUILD)
  include(${PROJECT_SOURCE_DIR}/cmake/PortableDeps.cmake)
else()
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(TOMLPLUSPLUS REQUIRED IMPORTED_TARGET tomlplusplus)
  find_package(fmt REQUIRED)
  find_package(nlohmann_json 3.10 REQUIRED)
endif()

set(MIEN_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
set(MIEN_SANITIZER_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)

file(GLOB MIEN_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/core/*.cpp)
file(GLOB MIEN_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/src/requirements/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/check/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/lipsync/*.cpp)
file(GLOB MIEN_CAPI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/capi/*.cpp)

# The core (model, propagation, solutions, repair) and the rest of the engine (requirements,
# expressions, checking, the C ABI) are compiled once as object libraries, then packed into
# static libraries (tests, tools) and the shared library the add-on loads.
add_library(mien_core_objects OBJECT ${MIEN_CORE_SOURCES})
target_include_directories(mien_core_objects PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(mien_core_objects PUBLIC fmt::fmt)
target_compile_options(mien_core_objects PRIVATE ${MIEN_WARNINGS} -fvisibility=hidden)
target_compile_definitions(mien_core_objects PUBLIC MIEN_VERSION="${PROJECT_VERSION}")
if(MIEN_SANITIZE)
  target_compile_options(mien_core_objects PUBLIC ${MIEN_SANITIZER_FLAGS})
  target_link_options(mien_core_objects PUBLIC ${MIEN_SANITIZER_FLAGS})
endif()

add_library(mien_engine_objects OBJECT ${MIEN_SOURCES} ${MIEN_CAPI_SOURCES})
target_link_libraries(mien_engine_objects PUBLIC mien_core_objects PkgConfig::TOMLPLUSPLUS nlohmann_json::nlohmann_json)
target_compile_options(mien_engine_objects PRIVATE ${MIEN_WARNINGS} -fvisibility=hidden)

add_library(mien_core STATIC)
target_link_libraries(mien_core PUBLIC mien_core_objects)
add_library(mien_engine STATIC)
target_link_libraries(mien_engine PUBLIC mien_engine_objects mien_core)

add_library(mien SHARED)
target_link_libraries(mien PRIVATE mien_core_objects mien_engine_objects)
target_include_directories(mien PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
set_target_properties(mien PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 1)
if(MIEN_PORTABLE_BUILD)
  # zig links its libc++ and libunwind statically on every target. The file gets the name the
  # add-on looks for on its platform, copied into dist/ for packaging.
  if(WIN32)
    set_target_properties(mien PROPERTIES PREFIX "" IMPORT_PREFIX "")
  endif()
  set(MIEN_DIST_DIR ${CMAKE_BINARY_DIR}/dist)
  add_custom_command(TARGET mien POST_BUILD
    COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:mien> ${MIEN_DIST_DIR}/$<TARGET_FILE_PREFIX:mien>mien$<TARGET_FILE_SUFFIX:mien>
    VERBATIM)
  if(APPLE)
    # Loaded by its path; its install name must not carry this build folder.
    set_target_properties(mien PROPERTIES INSTALL_NAME_DIR "@rpath" BUILD_WITH_INSTALL_NAME_DIR ON)
  else()
    target_link_options(mien PRIVATE -Wl,--no-undefined)
  endif()
else()
  # The add-on loads the library into Blender's process: keep the C++ runtime private to it, its
  # symbols unexported too: else the shared libraries libmien needs (libtomlplusplus) bind to
  # libmien's copy of libstdc++ in a host that has none loaded globally (bpy in a plain
  # python), and mix two runtimes' locale state (toml++ then rejects every float).
  target_link_options(mien PRIVATE -static-libstdc++ -static-libgcc -Wl,--exclude-libs,ALL -Wl,--no-undefined)
endif()

add_subdirectory(tests)
if(MIEN_PORTABLE_BUILD AND WIN32)
  # Loads mien.dll at run time and calls it, as the add-on does (tests/packaging/): not
  # linked to the library.
  enable_language(C)
  add_executable(mien_dll_load_test ${PROJECT_SOURCE_DIR}/tests/packaging/dll_load_test.c)
  target_include_directories(mien_dll_load_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  add_dependencies(mien_dll_load_test mien)
endif()
if(MIEN_BUILD_BENCHMARKS AND NOT MIEN_PORTABLE_BUILD)
  add_subdirectory(bench)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tools/CMakeLists.txt)
  add_subdirectory(tools)
endif()
if(MIEN_BUILD_FUZZERS AND NOT MIEN_PORTABLE_BUILD AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()
