# Pipeline tests (tests/pipeline/): batches and JUnit reports, the Flamenco job type, the Pyblish
# validator; all with the built mien-check on the real captures. Included from
# native/tools/CMakeLists.txt. The Python tests run in BUILD/pipeline-venv (pyblish-base,
# junitparser from PyPI: tests/pipeline/install_deps.sh); the Flamenco test under Node.
# Whatever is missing fails its tests with a message saying how to install it.
find_program(MIEN_NODE node)
find_program(MIEN_BLENDER blender)
set(_pipeline_python ${CMAKE_BINARY_DIR}/pipeline-venv/bin/python)
set(_pipeline_dir ${PROJECT_SOURCE_DIR}/tests/pipeline)
set(_pipeline_env "MIEN_CHECK=$<TARGET_FILE:mien-check>;MIEN_SOURCE_DIR=${PROJECT_SOURCE_DIR};MIEN_SHARED_DIR=${PROJECT_SOURCE_DIR}/../shared;MIEN_BLENDER=${MIEN_BLENDER}")

function(_pipeline_test name labels)
  add_test(NAME ${name} COMMAND ${ARGN})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${_pipeline_env}" LABELS "${labels}" TIMEOUT 300)
endfunction()

if(EXISTS ${_pipeline_python})
  _pipeline_test(pipeline.batch "pipeline;check" ${_pipeline_python} ${_pipeline_dir}/test_batch.py)
  _pipeline_test(pipeline.pyblish "pipeline" ${_pipeline_python} ${_pipeline_dir}/test_pyblish.py OutsideBlender)
  _pipeline_test(pipeline.pyblish.blender "pipeline;blender" ${_pipeline_python} ${_pipeline_dir}/test_pyblish.py InsideBlender)
else()
  foreach(name pipeline.batch pipeline.pyblish pipeline.pyblish.blender)
    _pipeline_test(${name} "pipeline" sh -c "echo '${_pipeline_python} is missing: run tests/pipeline/install_deps.sh ${CMAKE_BINARY_DIR} (tools/install-deps.sh does), then configure again' >&2; exit 1")
  endforeach()
endif()
if(MIEN_NODE)
  _pipeline_test(pipeline.flamenco "pipeline" ${MIEN_NODE} --test ${_pipeline_dir}/test_flamenco_job.js)
else()
  _pipeline_test(pipeline.flamenco "pipeline" sh -c "echo 'node not found: install nodejs (tools/install-deps.sh), then configure again' >&2; exit 1")
endif()

# The job type on a real Flamenco Manager and Worker, on loopback: only when configured with
# -DMIEN_FLAMENCO_DIR=DIR, DIR holding flamenco-manager and flamenco-worker built from
# Flamenco's source (its Go module is not on the Go module proxy, so CI cannot build it).
set(MIEN_FLAMENCO_DIR "" CACHE PATH "folder with flamenco-manager and flamenco-worker for the end-to-end test")
if(MIEN_FLAMENCO_DIR)
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  _pipeline_test(pipeline.flamenco.e2e "pipeline;flamenco" Python3::Interpreter ${_pipeline_dir}/flamenco_e2e.py
                 ${MIEN_FLAMENCO_DIR}/flamenco-manager ${MIEN_FLAMENCO_DIR}/flamenco-worker)
endif()
