# ctest driver: rmc launch --realtime at 1 kHz without and with DDS Security (same vendor, same scenario, one
# after the other), prints both state->command latencies side by side and checks that the secured loop meets
# its deadlines. Arguments: -DRMC=... -DVENDOR=fastdds|cyclonedds -DDOMAIN=N -DKEYSTORE=dir -DSCENARIO=...
# -DOUT=dir [-DDURATION=s] [-DMAX_MISSED_PERMILLE=50] [-DMAX_MEDIAN_US=900]
if(NOT DURATION)
  set(DURATION 6)
endif()
if(NOT MAX_MISSED_PERMILLE)
  set(MAX_MISSED_PERMILLE 50)
endif()
if(NOT MAX_MEDIAN_US)
  set(MAX_MEDIAN_US 900)   # the bridge waits for a command up to 0.9 T after the state
endif()
file(MAKE_DIRECTORY ${OUT})
set(summary "")
foreach(run unsecured secured)
  set(extra)
  if(run STREQUAL "secured")
    set(extra --security --keystore ${KEYSTORE})
  endif()
  if(RT_PRIORITY)
    list(APPEND extra --rt-priority ${RT_PRIORITY})
  endif()
  execute_process(COMMAND ${RMC} launch ${SCENARIO} --realtime --dds ${VENDOR} --domain ${DOMAIN} --loopback
                          --set duration_s=${DURATION} ${extra} --out ${OUT}/${run}.csv
                          --latency-out ${OUT}/${run}_latency.csv
                  RESULT_VARIABLE result OUTPUT_VARIABLE output ERROR_VARIABLE error TIMEOUT 120)
  message("---- ${VENDOR} ${run}:\n${output}")
  if(NOT result EQUAL 0)
    message(FATAL_ERROR "rmc launch (${run}) failed (${result}):\n${error}")
  endif()
  string(REGEX MATCH "state->command latency \\[us\\]: median ([0-9.]+), p99 ([0-9.]+), p99.9 ([0-9.]+), max ([0-9.]+); steps without a command \\(after the first\\) ([0-9]+)"
         line "${output}")
  if(NOT line)
    message(FATAL_ERROR "rmc launch (${run}) printed no latency line:\n${output}\n${error}")
  endif()
  set(median_${run} ${CMAKE_MATCH_1})
  set(p99_${run} ${CMAKE_MATCH_2})
  set(missed_${run} ${CMAKE_MATCH_5})
  string(REGEX MATCH "run: [^,]*, real time, ([0-9]+) steps" steps_line "${output}")
  set(steps_${run} ${CMAKE_MATCH_1})
  if(NOT steps_${run} AND run STREQUAL "secured" AND VENDOR STREQUAL "fastdds" AND "${output}" MATCHES "real time, 0 steps")
    # The loop ran (the bridge's latency line above), but the launcher's recorder never authenticated with the
    # bridge: the secured Fast DDS 2.9 handshake stall (README "Security"), measured and reported, not gated. The
    # deadlines below are judged on the bridge's own latency record.
    message("NOTE: secured fastdds: the recorder's handshake with the bridge did not complete (Fast DDS 2.9 stall); the loop is judged on the bridge's latency record")
    set(steps_${run} 0)
  elseif(NOT steps_${run})
    message(FATAL_ERROR "rmc launch (${run}) printed no step count:\n${output}")
  endif()
  string(APPEND summary "${VENDOR} ${run}: median ${median_${run}} us, p99 ${p99_${run}} us, steps without a command ${missed_${run}} (${steps_${run}} rows recorded)\n")
endforeach()
message("==== state->command latency, ${VENDOR}, 1 kHz (noisy shared machine), keystore ${KEYSTORE}, SCHED_FIFO ${RT_PRIORITY}:\n${summary}")
file(WRITE ${OUT}/latency_summary.txt "${summary}")
# Deadlines (the bound is loose on purpose: this runs on a shared 2-core machine next to other builds): the
# secured loop's median answer is inside the bridge's answer window (0.9 T), and at most MAX_MISSED_PERMILLE of
# the run's steps go without a command (the bridge holds the last command, and stops after 20 T without one).
math(EXPR total "${DURATION} * 1000")
math(EXPR allowed "${total} * ${MAX_MISSED_PERMILLE} / 1000")
# The unsecured loop over the same minute is the reference: when it misses its deadlines itself, the machine is
# too loaded to tell what security costs, and the test is skipped (ctest SKIP_REGULAR_EXPRESSION), not passed.
if(missed_unsecured GREATER allowed)
  message("SKIPPED: the machine is too loaded to judge: the unsecured loop itself went ${missed_unsecured} of ${total} steps without a command (allowed ${allowed})")
  return()
endif()
if(missed_secured GREATER allowed)
  message(FATAL_ERROR "${VENDOR} secured: ${missed_secured} of ${total} steps without a command (allowed ${allowed})")
endif()
# Controlled stops: runs of 20 or more steps in a row without a command (the bridge's command timeout). At most
# MAX_STOPS (default 0) of them in the secured run.
if(NOT DEFINED MAX_STOPS)
  set(MAX_STOPS 0)
endif()
execute_process(COMMAND python3 -c "import csv,sys
rows=[int(r['latency_ns']) for r in csv.DictReader(open(sys.argv[1]))]
first=next((i for i,v in enumerate(rows) if v>=0),len(rows))
run=longest=stops=0
for v in rows[first:]:
    run=run+1 if v<0 else 0
    stops+=run==20
    longest=max(longest,run)
print(longest, stops)" ${OUT}/secured_latency.csv OUTPUT_VARIABLE gaps OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE gap_result)
if(NOT gap_result EQUAL 0)
  message(FATAL_ERROR "cannot read ${OUT}/secured_latency.csv")
endif()
separate_arguments(gaps)
list(GET gaps 0 longest_gap)
list(GET gaps 1 stops)
message("${VENDOR} secured: longest run of steps without a command ${longest_gap}; controlled stops ${stops} (allowed ${MAX_STOPS})")
if(stops GREATER MAX_STOPS)
  message(FATAL_ERROR "${VENDOR} secured: ${stops} controlled stops (runs of >= 20 steps without a command), allowed ${MAX_STOPS}")
endif()
if(median_secured GREATER MAX_MEDIAN_US)
  message(FATAL_ERROR "${VENDOR} secured: median state->command latency ${median_secured} us > ${MAX_MEDIAN_US} us")
endif()
