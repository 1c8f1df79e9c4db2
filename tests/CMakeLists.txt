set(ROLAB_TEST_MODULES "core;scenarios;sim;hw;estimator;eval;render;tools" CACHE STRING "Test folders to build")
foreach(m ${ROLAB_TEST_MODULES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${m}/CMakeLists.txt)
    add_subdirectory(${m})
  endif()
endforeach()
if(ROLAB_MRPT_ENABLED)
  add_subdirectory(mrpt)  # converter tests, only with MRPT
endif()
