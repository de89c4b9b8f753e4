# Two-host tests: the bridge in a "robot" network namespace, the other services (and the recorder) in a
# "workstation" namespace, joined by a veth pair (tests/netns/README.md). They need root (CAP_NET_ADMIN) and
# skip with exit code 77 and the reason otherwise. Real-time tests run alone (RUN_SERIAL).
add_executable(rmc_netns_probe netns_probe.cpp)
target_link_libraries(rmc_netns_probe PRIVATE rmc_recorder rmc_warnings)

set(RMC_NETNS_ENV
  "RMC=$<TARGET_FILE:rmc>"
  "RMC_BIN=$<TARGET_FILE_DIR:rmc-bridge>"
  "RMC_PROBE=$<TARGET_FILE:rmc_netns_probe>"
  "RMC_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
  "RMC_NETNS_OUT=${CMAKE_CURRENT_BINARY_DIR}/out")

# rmc_netns_test(NAME ID SCRIPT [ARGS...] [SERIAL] [TIMEOUT s]): ID (1..254) is the test's own subnet
# 10.231.ID.0/24 and part of the namespace names, so no two tests share anything.
function(rmc_netns_test name id script)
  cmake_parse_arguments(ARG "SERIAL" "TIMEOUT" "ARGS" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  add_test(NAME netns.${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${id} ${ARG_ARGS})
  set_tests_properties(netns.${name} PROPERTIES LABELS "netns;multiprocess" TIMEOUT ${ARG_TIMEOUT}
                       SKIP_RETURN_CODE 77 ENVIRONMENT "${RMC_NETNS_ENV}" FIXTURES_REQUIRED dds_shm)
  if(ARG_SERIAL)
    set_tests_properties(netns.${name} PROPERTIES RUN_SERIAL TRUE)
  endif()
endfunction()

# The harness itself: namespaces and veth made and removed (also when the test is killed), skip without root.
rmc_netns_test(harness 10 harness_test.sh)

# Lockstep equality with rmc sim across the two hosts: each vendor, mixed, multicast and unicast discovery
# (peers-nomulticast: --peer both addresses, multicast switched off on the veth).
set(_planar ${PROJECT_SOURCE_DIR}/config/scenarios/planar2_adaptive_slotine_li.yaml)
set(_panda ${PROJECT_SOURCE_DIR}/config/scenarios/panda_adaptive_slotine_li.yaml)
rmc_netns_test(lockstep.cyclonedds.multicast 20 lockstep_test.sh ARGS cyclonedds cyclonedds multicast ${_planar} duration_s=1)
rmc_netns_test(lockstep.fastdds.multicast 21 lockstep_test.sh ARGS fastdds fastdds multicast ${_planar} duration_s=1)
rmc_netns_test(lockstep.mixed.multicast 22 lockstep_test.sh ARGS fastdds cyclonedds multicast ${_panda} duration_s=1)
rmc_netns_test(lockstep.cyclonedds.peers_nomulticast 23 lockstep_test.sh
               ARGS cyclonedds cyclonedds peers-nomulticast ${_planar} duration_s=1)
rmc_netns_test(lockstep.fastdds.peers_nomulticast 24 lockstep_test.sh
               ARGS fastdds fastdds peers-nomulticast ${_planar} duration_s=1)
rmc_netns_test(lockstep.mixed.peers_nomulticast 25 lockstep_test.sh
               ARGS cyclonedds fastdds peers-nomulticast ${_planar} duration_s=1)

# Real time at 1 kHz across the link (panda, adaptive_slotine_li, multi-sine): latency, loss, link down, bridge
# restart. Timing-sensitive: RUN_SERIAL.
rmc_netns_test(realtime.latency.cyclonedds 40 realtime_test.sh ARGS latency cyclonedds cyclonedds SERIAL)
rmc_netns_test(realtime.latency.fastdds 41 realtime_test.sh ARGS latency fastdds fastdds SERIAL)
rmc_netns_test(realtime.latency.mixed 42 realtime_test.sh ARGS latency fastdds cyclonedds SERIAL)
rmc_netns_test(realtime.latency.cyclonedds.peers 43 realtime_test.sh ARGS latency cyclonedds cyclonedds peers SERIAL)
rmc_netns_test(realtime.loss1.cyclonedds 44 realtime_test.sh ARGS loss:1 cyclonedds cyclonedds SERIAL)
rmc_netns_test(realtime.loss5.cyclonedds 45 realtime_test.sh ARGS loss:5 cyclonedds cyclonedds SERIAL)
rmc_netns_test(realtime.loss20.cyclonedds 46 realtime_test.sh ARGS loss:20 cyclonedds cyclonedds SERIAL)
rmc_netns_test(realtime.loss20.fastdds 47 realtime_test.sh ARGS loss:20 fastdds fastdds SERIAL)
rmc_netns_test(realtime.linkdown.cyclonedds 48 realtime_test.sh ARGS linkdown cyclonedds cyclonedds SERIAL)
rmc_netns_test(realtime.linkdown.fastdds 49 realtime_test.sh ARGS linkdown fastdds fastdds SERIAL)
rmc_netns_test(realtime.bridgekill.cyclonedds 50 realtime_test.sh ARGS bridgekill cyclonedds cyclonedds SERIAL)
rmc_netns_test(realtime.bridgekill.fastdds 51 realtime_test.sh ARGS bridgekill fastdds fastdds SERIAL)

# The deployment manifests across the two hosts (rmc launch --manifest M --host robot|workstation): lockstep
# equality (unicast, multicast off, mixed vendors) and a supervised restart of the killed bridge (real time).
rmc_netns_test(manifest.lockstep.mixed.unicast 26 manifest_test.sh)
rmc_netns_test(manifest.bridgekill.cyclonedds 52 supervised_test.sh ARGS cyclonedds SERIAL)
rmc_netns_test(manifest.bridgekill.fastdds 53 supervised_test.sh ARGS fastdds SERIAL)
