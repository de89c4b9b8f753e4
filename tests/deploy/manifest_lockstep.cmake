# ctest driver: `rmc launch --manifest MANIFEST --out` (lockstep) must equal `rmc sim SCENARIO` byte for byte.
# Arguments: -DRMC=... -DMANIFEST=... -DSCENARIO=... (the manifest's scenario) -DOUT=dir -DLAUNCH_ARGS="--domain;231"
file(MAKE_DIRECTORY ${OUT})
execute_process(COMMAND ${RMC} launch --manifest ${MANIFEST} ${LAUNCH_ARGS} --print
                RESULT_VARIABLE print_result OUTPUT_VARIABLE print_output ERROR_VARIABLE print_error)
if(NOT print_result EQUAL 0)
  message(FATAL_ERROR "rmc launch --print failed (${print_result}): ${print_error}")
endif()
string(FIND "${print_output}" "${SCENARIO}" found)
if(found EQUAL -1)
  message(FATAL_ERROR "the manifest does not run ${SCENARIO}:\n${print_output}")
endif()
execute_process(COMMAND ${RMC} sim ${SCENARIO} --out ${OUT}/sim.csv RESULT_VARIABLE sim_result OUTPUT_QUIET
                ERROR_VARIABLE sim_error)
if(NOT sim_result EQUAL 0)
  message(FATAL_ERROR "rmc sim failed (${sim_result}): ${sim_error}")
endif()
file(REMOVE ${OUT}/launch.csv)
execute_process(COMMAND ${RMC} launch --manifest ${MANIFEST} ${LAUNCH_ARGS} --out ${OUT}/launch.csv
                RESULT_VARIABLE launch_result OUTPUT_VARIABLE launch_output ERROR_VARIABLE launch_error TIMEOUT 240)
message("${launch_output}")
if(NOT launch_result EQUAL 0)
  message(FATAL_ERROR "rmc launch --manifest failed (${launch_result}):\n${launch_error}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${OUT}/sim.csv ${OUT}/launch.csv RESULT_VARIABLE differ)
if(NOT differ EQUAL 0)
  message(FATAL_ERROR "the manifest's lockstep CSV differs from rmc sim's: ${OUT}/sim.csv vs ${OUT}/launch.csv")
endif()
file(SIZE ${OUT}/launch.csv size)
message("manifest lockstep CSV equals rmc sim's (${size} bytes)")
# -DGONE="regex": no process whose command line matches may be left (e.g. the discovery server it started;
# write "[f]oo" so that the pattern does not match this cmake process's own command line).
if(GONE)
  execute_process(COMMAND pgrep -f "${GONE}" RESULT_VARIABLE pgrep_result OUTPUT_VARIABLE left OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(pgrep_result EQUAL 0)
    message(FATAL_ERROR "left running after the launch: ${GONE} (pid ${left})")
  endif()
endif()
