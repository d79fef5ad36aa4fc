# Install-time part of palm's installation (install(SCRIPT), after PALM_SOURCE_DIR is set): the
# files whose contents or places depend on the prefix the install goes to (cmake --install
# --prefix P, or /usr for the Debian package). Settings go to P/etc/palm, or /etc/palm for the
# prefix /usr; the systemd units to P/lib/systemd/system with the prefix's paths; the realtime
# limits of the palm group to <etc>/security/limits.d. file(INSTALL) honours DESTDIR.
set(_prefix "${CMAKE_INSTALL_PREFIX}")
if(_prefix STREQUAL "/usr")
  set(_etc "/etc")
else()
  set(_etc "${_prefix}/etc")
endif()
set(PALM_BINDIR "${_prefix}/bin")
set(PALM_SHAREDIR "${_prefix}/share/palm")
set(PALM_DOCDIR "${_prefix}/share/doc/palm")
set(PALM_ETCDIR "${_etc}/palm")
set(_stage "${PALM_BINARY_DIR}/palm_install_host")
file(REMOVE_RECURSE "${_stage}")

set(_units palm-world.service palm-planner.service palm-coordinator@.service palm-finger@.service
    palm-finger-host@.service palm-record.service palm.target)
foreach(_unit IN LISTS _units)
  configure_file("${PALM_SOURCE_DIR}/deploy/systemd/${_unit}.in" "${_stage}/units/${_unit}" @ONLY)
endforeach()
foreach(_env palm.env plant.env)
  configure_file("${PALM_SOURCE_DIR}/deploy/etc/${_env}" "${_stage}/etc/${_env}" @ONLY)
endforeach()
# The host's scenario and deployment: copies of the shipped examples, the host's to edit.
configure_file("${PALM_SOURCE_DIR}/deploy/scenarios/demo_rotation.yaml" "${_stage}/etc/scenario.yaml"
               COPYONLY)
configure_file("${PALM_SOURCE_DIR}/deploy/deployments/two_hosts.yaml" "${_stage}/etc/deployment.yaml"
               COPYONLY)
configure_file("${PALM_SOURCE_DIR}/deploy/etc/limits-palm.conf" "${_stage}/limits/palm.conf" COPYONLY)

list(TRANSFORM _units PREPEND "${_stage}/units/")
file(INSTALL ${_units} DESTINATION "${_prefix}/lib/systemd/system")
file(INSTALL "${_stage}/etc/palm.env" "${_stage}/etc/plant.env" "${_stage}/etc/scenario.yaml"
     "${_stage}/etc/deployment.yaml" DESTINATION "${PALM_ETCDIR}")
file(INSTALL "${_stage}/limits/palm.conf" DESTINATION "${_etc}/security/limits.d")
file(INSTALL "${PALM_SOURCE_DIR}/docs/installation.md"
     DESTINATION "${PALM_DOCDIR}")
