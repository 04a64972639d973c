if(MIEN_PORTABLE_BUILD)
  mien_portable_googletest()
else()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# One test binary per area so that areas build and fail separately.
foreach(area core requirements check capi lipsync)
  file(GLOB area_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*.cpp)
  if(area_sources)
    add_executable(mien_${area}_tests ${area_sources})
    if(area STREQUAL "core")
      target_link_libraries(mien_${area}_tests PRIVATE mien_core GTest::gtest_main GTest::gmock)
    else()
      target_link_libraries(mien_${area}_tests PRIVATE mien_engine GTest::gtest_main GTest::gmock)
    endif()
    target_include_directories(mien_${area}_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(mien_${area}_tests PRIVATE
      MIEN_SOURCE_DIR="${PROJECT_SOURCE_DIR}" MIEN_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
    if(MIEN_PORTABLE_BUILD)
      # Run on the target by the development build's ctest (tests/packaging/), not listed here.
      continue()
    endif()
    # Labelled "native.<area>": ctest -L takes a regular expression, so `-L native` selects
    # every area (the sanitizer run takes these) and `-L check` everything about checking.
    # One label, because gtest_discover_tests flattens a list of them into separate words.
    gtest_discover_tests(mien_${area}_tests TEST_PREFIX "native.${area}." DISCOVERY_TIMEOUT 60
      PROPERTIES LABELS "native.${area}")
  endif()
endforeach()
