# Installs the build into a fresh prefix, configures and builds the consumer
# project against it, and runs it on an example model.
#   cmake -DBUILD=<build dir> -DSRC=<source dir> -DWORK=<scratch dir> -P run_consumer.cmake
file(REMOVE_RECURSE ${WORK})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD} --prefix ${WORK}/prefix
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc})")
endif()
if(NOT EXISTS ${WORK}/prefix/lib/semform/libsemform_step.so)
  message(FATAL_ERROR "not installed: lib/semform/libsemform_step.so (the STEP plugin)")
endif()
# The installed executable finds its installed voxel engine (apps/semform/main.cpp).
execute_process(COMMAND ${WORK}/prefix/bin/semform check ${SRC}/examples/freeform_boss.json
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "^valid")
  message(FATAL_ERROR "the installed semform check said (${rc}): ${out}${err}")
endif()
foreach(header semform/validity/checker.h semform/session/session.h semform/nurbs/brep.h)
  if(NOT EXISTS ${WORK}/prefix/include/${header})
    message(FATAL_ERROR "not installed: include/${header}")
  endif()
endforeach()
set(launcher)
find_program(CCACHE ccache)
if(CCACHE)
  set(launcher -DCMAKE_CXX_COMPILER_LAUNCHER=${CCACHE})
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SRC}/tests/package/consumer -B ${WORK}/build -G Ninja
                        -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${WORK}/prefix ${launcher}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring the consumer failed:\n${out}\n${err}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK}/build RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "building the consumer failed:\n${out}\n${err}")
endif()
execute_process(COMMAND ${WORK}/build/consumer ${SRC}/examples/freeform_boss.json
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "^valid 3")
  message(FATAL_ERROR "the consumer said (${rc}): ${out}${err}")
endif()
file(REMOVE_RECURSE ${WORK})
