# End-to-end check of fas-eval: runs it on the fixture written by eval_fixture and checks the
# exit codes, the JSON and the report files. Variables: FAS_EVAL, FIXTURE, DIR.
file(REMOVE_RECURSE "${DIR}")
file(MAKE_DIRECTORY "${DIR}")
execute_process(COMMAND "${FIXTURE}" "${DIR}" RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "eval_fixture failed: ${rc}")
endif()

execute_process(COMMAND "${FAS_EVAL}" "${DIR}/torus.ply" "${DIR}/torus.gltf" --size 64 --json "${DIR}/eval.json"
                        --report "${DIR}/report" --threads 2
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "fas-eval failed (${rc}): ${err}")
endif()
file(READ "${DIR}/eval.json" json)
string(JSON levels LENGTH "${json}" levels)
if(NOT levels EQUAL 3)
  message(FATAL_ERROR "expected 3 levels in the JSON, got ${levels}")
endif()
# Level 0 is the original: no geometric error, full coverage.
string(JSON geo0 GET "${json}" levels 0 geo_max)
string(JSON cov0 GET "${json}" levels 0 coverage)
if(NOT geo0 EQUAL 0 OR NOT cov0 EQUAL 1)
  message(FATAL_ERROR "level 0: geo_max ${geo0}, coverage ${cov0} (expected 0 and 1)")
endif()
# The coarsest level has a positive error, a finite image PSNR and 8 views.
string(JSON geo2 GET "${json}" levels 2 geo_rms)
string(JSON psnr2 GET "${json}" levels 2 image_psnr)
string(JSON views2 LENGTH "${json}" levels 2 views)
if(NOT geo2 GREATER 0 OR psnr2 STREQUAL "" OR NOT views2 EQUAL 8)
  message(FATAL_ERROR "level 2: geo_rms ${geo2}, image_psnr ${psnr2}, views ${views2}")
endif()
foreach(f report.html plot.png original_px.png level2_d1.png exr/level1_pz.exr)
  if(NOT EXISTS "${DIR}/report/${f}")
    message(FATAL_ERROR "missing report file ${f}")
  endif()
endforeach()

# Usage and input errors: distinct exit codes, no output.
execute_process(COMMAND "${FAS_EVAL}" "${DIR}/torus.ply" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
if(NOT rc EQUAL 1)
  message(FATAL_ERROR "missing argument: exit ${rc}, expected 1")
endif()
execute_process(COMMAND "${FAS_EVAL}" "${DIR}/none.ply" "${DIR}/torus.gltf" --json "${DIR}/bad.json"
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR EXISTS "${DIR}/bad.json")
  message(FATAL_ERROR "missing original: exit ${rc} (expected 2), message: ${err}")
endif()
execute_process(COMMAND "${FAS_EVAL}" "${DIR}/torus.ply" "${DIR}/torus.ply" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
if(NOT rc EQUAL 2)
  message(FATAL_ERROR "a PLY given as the asset: exit ${rc}, expected 2")
endif()
# --viewpoint takes X,Y,Z or 'none' (propagation even where the file records a viewpoint).
execute_process(COMMAND "${FAS_EVAL}" "${DIR}/torus.ply" "${DIR}/torus.gltf" --size 16 --no-images --viewpoint none
                        --json "${DIR}/none.json" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT EXISTS "${DIR}/none.json")
  message(FATAL_ERROR "--viewpoint none: exit ${rc}, expected 0: ${err}")
endif()
execute_process(COMMAND "${FAS_EVAL}" "${DIR}/torus.ply" "${DIR}/torus.gltf" --viewpoint nowhere
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 1 OR NOT err MATCHES "X,Y,Z or 'none'")
  message(FATAL_ERROR "--viewpoint nowhere: exit ${rc} (expected 1), message: ${err}")
endif()
