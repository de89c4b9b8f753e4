# idlc_generate (Cyclone 0.10) has no output-directory option: it writes into this directory's binary dir,
# build/idl/rmc_cyclone/, which gives the "rmc_cyclone/" include prefix.
idlc_generate(TARGET rmc_msgs_cyclone_idl FILES ${RMC_IDL} WARNINGS no-implicit-extensibility)
add_library(rmc_msgs_cyclone STATIC)
target_link_libraries(rmc_msgs_cyclone PRIVATE rmc_msgs_cyclone_idl PUBLIC CycloneDDS::ddsc)
target_include_directories(rmc_msgs_cyclone SYSTEM PUBLIC ${RMC_IDL_INCLUDE_ROOT})
