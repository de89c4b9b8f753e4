# ctest driver: the CSV of `rmc launch --lockstep` must equal the CSV of `rmc sim` for the same scenario, byte
# for byte. Arguments: -DRMC=... -DSCENARIO=... -DOUT=dir -DLAUNCH_ARGS="--dds;fastdds;..." [-DSETS="k=v;..."]
file(MAKE_DIRECTORY ${OUT})
set(_sets)
foreach(s IN LISTS SETS)
  list(APPEND _sets --set ${s})
endforeach()
execute_process(COMMAND ${RMC} sim ${SCENARIO} ${_sets} --out ${OUT}/sim.csv
                RESULT_VARIABLE sim_result OUTPUT_QUIET ERROR_VARIABLE sim_error)
if(NOT sim_result EQUAL 0)
  message(FATAL_ERROR "rmc sim failed (${sim_result}): ${sim_error}")
endif()
execute_process(COMMAND ${RMC} launch ${SCENARIO} ${_sets} --lockstep ${LAUNCH_ARGS} --out ${OUT}/launch.csv
                RESULT_VARIABLE launch_result OUTPUT_VARIABLE launch_output ERROR_VARIABLE launch_error
                TIMEOUT 240)
message("${launch_output}")
if(NOT launch_result EQUAL 0)
  message(FATAL_ERROR "rmc launch failed (${launch_result}):\n${launch_error}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${OUT}/sim.csv ${OUT}/launch.csv RESULT_VARIABLE differ)
if(NOT differ EQUAL 0)
  message(FATAL_ERROR "the lockstep CSV differs from rmc sim's: ${OUT}/sim.csv vs ${OUT}/launch.csv")
endif()
file(SIZE ${OUT}/launch.csv size)
message("lockstep CSV equals rmc sim's (${size} bytes)")
