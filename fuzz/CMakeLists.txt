# Fuzz targets, one per parser (fuzz/README.md). Every target is a libFuzzer entry point in
# fuzz_<name>.cpp.
#  - GVIO_FUZZ=ON (clang; `make fuzz`): libFuzzer binaries fuzz_<name>, with ASan+UBSan.
#  - otherwise, with the tests: replay binaries fuzz_<name>_replay (fuzz/replay_main.cpp) and
#    the ctest `fuzz.<name>`, which runs the target on its seed corpus (fuzz/corpus/<name>,
#    fixtures under ../shared) and on every input a fuzz run found (fuzz/regressions/<name>).
set(S ${GVIO_SHARED_DIR})
set(gvio_fuzz_names)

function(gvio_fuzz_target name)
  cmake_parse_arguments(F "" "" "SOURCES;DEPS;SEEDS" ${ARGN})
  set(seeds)
  foreach(s ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name}
          ${F_SEEDS})
    if(EXISTS ${s})
      list(APPEND seeds ${s})
    endif()
  endforeach()
  if(GVIO_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp ${F_SOURCES})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set(exe fuzz_${name})
  elseif(GVIO_BUILD_TESTS)
    add_executable(fuzz_${name}_replay fuzz_${name}.cpp replay_main.cpp ${F_SOURCES})
    add_test(NAME fuzz.${name} COMMAND fuzz_${name}_replay ${seeds})
    set_tests_properties(fuzz.${name} PROPERTIES TIMEOUT 300)
    set(exe fuzz_${name}_replay)
  else()
    return()
  endif()
  target_include_directories(${exe} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${exe} PRIVATE ${F_DEPS})
  set_target_properties(${exe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  # The seed folders, for scripts/fuzz.sh.
  string(REPLACE ";" " " seed_line "${seeds}")
  file(APPEND ${CMAKE_BINARY_DIR}/fuzz/targets.txt "${name} ${seed_line}\n")
endfunction()

file(REMOVE ${CMAKE_BINARY_DIR}/fuzz/targets.txt)
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
gvio_fuzz_target(calibration DEPS gvio_core
  SEEDS ${S}/fixtures/calib ${S}/fixtures/euroc/V1_01_static95/mav0/cam0/sensor.yaml
        ${S}/fixtures/euroc/V1_01_static95/mav0/cam1/sensor.yaml
        ${S}/fixtures/euroc/V1_01_static95/mav0/imu0/sensor.yaml)
gvio_fuzz_target(trajectory DEPS gvio_io SEEDS ${S}/fixtures/eval/tum_fr2_desk)
gvio_fuzz_target(asl DEPS gvio_io ${OpenCV_LIBS})
gvio_fuzz_target(image DEPS gvio_io ${OpenCV_LIBS}
  SEEDS ${S}/searaft/fixture/case_a_128x160/image1.png)
gvio_fuzz_target(rosbag DEPS gvio_io SEEDS ${S}/fixtures/rosbag)
gvio_fuzz_target(ply DEPS gvio_mapping)
gvio_fuzz_target(safetensors SOURCES ${PROJECT_SOURCE_DIR}/gvio/learned/safetensors.cpp
  DEPS nlohmann_json::nlohmann_json)
gvio_fuzz_target(npy SOURCES ${PROJECT_SOURCE_DIR}/gvio/learned/npy.cpp
  SEEDS ${S}/searaft/fixture/case_a_128x160/image1.npy)
if(TARGET gvio_pipeline)
  gvio_fuzz_target(config DEPS gvio_pipeline SEEDS ${PROJECT_SOURCE_DIR}/configs/euroc.yaml
    ${PROJECT_SOURCE_DIR}/configs/sim.yaml)
endif()
