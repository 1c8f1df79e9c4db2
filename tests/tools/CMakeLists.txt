rolab_add_test(tools SOURCES test_cli.cpp test_registry.cpp test_keys_cli.cpp DEPS rolab::estimator rolab::scenarios rolab::eval)
add_dependencies(test_tools rolab)
rolab_add_test(study SOURCES test_study.cpp DEPS rolab::tools)
add_dependencies(test_study rolab)
rolab_add_test(tools_cli SOURCES test_cli_args.cpp DEPS rolab::tools)
rolab_add_test(run_folders SOURCES test_run_folders.cpp)
target_include_directories(test_run_folders PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(test_run_folders rolab)
# rolab inspect on datasets rolab run writes, spoiled one quirk at a time, and on Plaza1.
rolab_add_test(inspect_cli SOURCES test_inspect.cpp DEPS rolab::eval)
add_dependencies(test_inspect_cli rolab)
# rolab calibrate on a dataset with a known range scale, offset and drift.
rolab_add_test(calibrate_cli SOURCES test_calibrate.cpp DEPS rolab::eval)
add_dependencies(test_calibrate_cli rolab)
rolab_add_test(bad_inputs SOURCES test_bad_inputs.cpp DEPS rolab::eval)
add_dependencies(test_bad_inputs rolab)
# A study as a Slurm job array (tools/slurm/) on a one-node cluster the test starts and stops: needs
# root and the Debian packages slurm-wlm and munge (tools/dev.sh installs them), fails without them.
add_test(NAME Slurm.StudyArrayMergesIntoTheLocalSummary
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_slurm.sh $<TARGET_FILE:rolab> ${PROJECT_SOURCE_DIR})
set_tests_properties(Slurm.StudyArrayMergesIntoTheLocalSummary PROPERTIES TIMEOUT 300)
# report.html of run, replay and compare folders: self-contained, holding metrics.json's numbers.
rolab_add_test(report_cli SOURCES test_report.cpp DEPS rolab::eval)
add_dependencies(test_report_cli rolab)
# The same reports opened in headless Chromium (Debian's chromium; tools/dev.sh installs it): no
# console or load errors, the table holds metrics.json's numbers, the video plays (positive duration).
# Fails, rather than skips, without chromium.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME ReportChromium.RunAndCompareReportsLoadAndPlay
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_report_chromium.py $<TARGET_FILE:rolab> ${PROJECT_SOURCE_DIR})
set_tests_properties(ReportChromium.RunAndCompareReportsLoadAndPlay PROPERTIES TIMEOUT 300)
# tools/plot_run.py: time axes from the run's start, the mean ms per step from metrics.json, no
# matplotlib warning (Debian's /usr/bin/python3 with python3-matplotlib, as rolab run calls it).
add_test(NAME PlotRun.TimeFromTheStartMeanFromMetricsAndNoWarning
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_plot_run.py $<TARGET_FILE:rolab> ${PROJECT_SOURCE_DIR})
set_tests_properties(PlotRun.TimeFromTheStartMeanFromMetricsAndNoWarning PROPERTIES TIMEOUT 120)
