# One scenario as a short headless run (ctest -R scenario_): `rolab run` must succeed and write the
# dataset folder with the simulator's truth files. Called as
#   cmake -DROLAB=<rolab> -DSCENARIO=<file.yaml> -DOUT=<scratch dir> -P run_scenario.cmake
file(REMOVE_RECURSE ${OUT})
execute_process(COMMAND ${ROLAB} run ${SCENARIO} --no-video --no-plots --quiet --set duration_s=5 --out ${OUT}
                RESULT_VARIABLE status ERROR_VARIABLE errors)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "rolab run ${SCENARIO} failed (${status}): ${errors}")
endif()
foreach(f dataset/GT.txt dataset/DR.txt dataset/TD.txt dataset/TL.txt dataset/range_truth.txt
          dataset/beacon_truth.txt metrics.json scenario.yaml)
  if(NOT EXISTS ${OUT}/${f})
    message(FATAL_ERROR "${SCENARIO}: the run folder has no ${f}")
  endif()
endforeach()
file(STRINGS ${OUT}/dataset/TD.txt td)
file(STRINGS ${OUT}/dataset/range_truth.txt truth)
list(LENGTH td n_td)
list(LENGTH truth n_truth)
if(NOT n_td EQUAL n_truth OR n_td LESS 2)
  message(FATAL_ERROR "${SCENARIO}: ${n_td} TD.txt lines but ${n_truth} range_truth.txt lines")
endif()
file(REMOVE_RECURSE ${OUT})
