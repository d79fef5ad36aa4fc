# Installation: `cmake --install build --prefix P` gives a working host under P (executables in
# bin/, the QoS and vendor XML, scenarios, security scripts and deployment examples in
# share/palm/, settings in etc/palm/ (/etc/palm/ for the prefix /usr), systemd units in
# lib/systemd/system/) and the level libraries with a CMake package (find_package(palm)). The
# executables find share/palm relative to their own prefix (transport::FindShareDir; in the build
# tree build/share/palm, nodes/transport/CMakeLists.txt).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# --- What a host runs -------------------------------------------------------------------------
set(_palm_programs palm_run palm_modbot_emulator palm_dxl_emulator palm_dxl_probe)
if(PALM_WITH_DDS)
  list(APPEND _palm_programs palm_world palm_planner palm_coordinator palm_finger
       palm_record palm_replay palm_monitor palm_foxglove palm_modbot_world_emulator
       palm_dxl_world_emulator)
endif()
install(TARGETS ${_palm_programs} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
install(PROGRAMS deploy/palm_launch.py DESTINATION ${CMAKE_INSTALL_BINDIR} RENAME palm_launch
        COMPONENT runtime)
install(PROGRAMS deploy/palm_peers.py DESTINATION ${CMAKE_INSTALL_BINDIR} RENAME palm_peers
        COMPONENT runtime)
install(PROGRAMS nodes/tools/plot/palm_plot.py DESTINATION ${CMAKE_INSTALL_BINDIR} RENAME palm_plot
        COMPONENT runtime)
install(FILES deploy/palm_proc.py deploy/palm_peers.py nodes/tools/plot/palm_mcap.py DESTINATION ${CMAKE_INSTALL_DATADIR}/palm/python COMPONENT runtime)
install(DIRECTORY deploy/dds deploy/scenarios deploy/deployments deploy/dynamixel
        DESTINATION ${CMAKE_INSTALL_DATADIR}/palm COMPONENT runtime)
install(DIRECTORY deploy/security DESTINATION ${CMAKE_INSTALL_DATADIR}/palm USE_SOURCE_PERMISSIONS
        COMPONENT runtime)
# Settings (etc/palm, conffiles of the Debian package), the systemd units (their paths are the
# install prefix's) and the realtime limits of the palm group: laid out at install time, when the
# prefix is known (cmake --install --prefix, or /usr for the package).
install(CODE "set(PALM_SOURCE_DIR \"${PROJECT_SOURCE_DIR}\")\nset(PALM_BINARY_DIR \"${PROJECT_BINARY_DIR}\")"
        COMPONENT runtime)
install(SCRIPT cmake/install/palm_install_host.cmake COMPONENT runtime)

# --- The level libraries as a CMake package -----------------------------------------------------
# palm::messages (header-only), palm::sim, palm::planner, palm::coordinator, palm::finger_control
# (no DDS). Their include directories are the source's in the build tree and include/ once
# installed.
function(palm_export_library target export_name include_dir)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${export_name})
  set_property(TARGET ${target} PROPERTY INTERFACE_INCLUDE_DIRECTORIES
               "$<BUILD_INTERFACE:${include_dir}>" "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
  install(DIRECTORY ${include_dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)
endfunction()
palm_export_library(palm_messages messages ${PROJECT_SOURCE_DIR}/idl/messages/include)
palm_export_library(palm_sim sim ${PROJECT_SOURCE_DIR}/sim/include)
palm_export_library(palm_control_planner planner ${PROJECT_SOURCE_DIR}/nodes/control/planner/include)
palm_export_library(palm_control_coordinator coordinator
                    ${PROJECT_SOURCE_DIR}/nodes/control/coordinator/include)
palm_export_library(palm_control_finger finger_control
                    ${PROJECT_SOURCE_DIR}/nodes/control/finger/include)
# The libraries link palm_warnings privately (compile options only): exported for the link line.
set_target_properties(palm_warnings PROPERTIES EXPORT_NAME warnings)
install(TARGETS palm_messages palm_sim palm_control_planner palm_control_coordinator palm_control_finger palm_warnings
        EXPORT palmTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev)
set(_palm_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/palm)
install(EXPORT palmTargets NAMESPACE palm:: DESTINATION ${_palm_cmake_dir} COMPONENT dev)
configure_package_config_file(cmake/install/palmConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/palmConfig.cmake
                              INSTALL_DESTINATION ${_palm_cmake_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/palmConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/palmConfig.cmake ${PROJECT_BINARY_DIR}/palmConfigVersion.cmake
        DESTINATION ${_palm_cmake_dir} COMPONENT dev)
