# The level libraries and the policies (no DDS) first, then the DDS seam, the runtime, the
# executables and the tools.
add_subdirectory(control)
add_subdirectory(plant)
add_subdirectory(policy)
add_subdirectory(tools)
if(PALM_WITH_DDS)
  add_subdirectory(transport)
  add_subdirectory(runtime)
endif()
add_subdirectory(apps)
