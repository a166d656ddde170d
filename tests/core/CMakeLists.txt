# Tests of core/, one folder per stage as in core/.
foreach(stage camera tof filters scene signals gating pipeline rt)
  add_subdirectory(${stage})
endforeach()

# The build's layering check rejects an upward include and a thread header (fixtures in layering/).
foreach(fixture camera_includes_gating gating_includes_thread)
  string(REGEX MATCH "^[a-z]+" stage ${fixture})
  add_test(NAME core_layering_rejects_${fixture}
    COMMAND ${CMAKE_COMMAND} -DSTAGE=${stage} -DALLOWED= "-DFILES=${CMAKE_CURRENT_SOURCE_DIR}/layering/${fixture}.hpp"
            -DSTAMP=${CMAKE_CURRENT_BINARY_DIR}/${fixture}.stamp -P ${PROJECT_SOURCE_DIR}/cmake/check_stage_includes.cmake)
  set_tests_properties(core_layering_rejects_${fixture} PROPERTIES PASS_REGULAR_EXPRESSION "layering violated")
endforeach()
