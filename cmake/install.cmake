# The build tree's share/rmc (README "Install"): rmc finds its files relative to its executable, in
# bin/../share/rmc, and no path of the build machine is compiled into a binary. build/share/rmc/{config,scripts,
# deploy} are symbolic links to the source's folders made here at configure time (edits in the source are seen at
# once, as before).

# ---- the build tree's share/rmc
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/rmc)
foreach(dir config scripts deploy)
  set(_link ${CMAKE_BINARY_DIR}/share/rmc/${dir})
  if(IS_SYMLINK ${_link} OR EXISTS ${_link})
    file(REMOVE ${_link})
  endif()
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${dir} ${_link} SYMBOLIC RESULT _result)
  if(NOT _result EQUAL 0)
    message(FATAL_ERROR "${_link}: cannot create a symbolic link to ${PROJECT_SOURCE_DIR}/${dir} (${_result}); "
                        "build/bin/rmc finds its files in build/share/rmc/: use a build folder on a file system "
                        "with symbolic links")
  endif()
endforeach()
