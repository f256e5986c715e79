# Fuzz targets (README "Fuzzing, sanitizers and security"). Entered from the top level only when
# QUADSMC_FUZZ is ON.
#
# * With clang: fuzz_<target> are libFuzzer binaries (-fsanitize=fuzzer), and the libraries they
#   exercise are built with coverage instrumentation (-fsanitize=fuzzer-no-link). Configure with
#   QUADSMC_SANITIZE=ON as well (ASan + UBSan); fuzz/run.sh does all of it in build-fuzz.
# * With any compiler: replay_<target> links the same target to replay_main.cpp (runs the given
#   files once, no fuzzing), and the ctest tests fuzz.<target>.replay run every file of
#   fuzz/regressions/<target>/ (past crashes) and fuzz/corpus/<target>/ (the seeds) under the
#   sanitizers of the build. build-asan (gcc, QUADSMC_SANITIZE=ON) runs them too.
option(QUADSMC_FUZZ "Build the fuzz targets in fuzz/ (pass -DQUADSMC_FUZZ=ON)" OFF)
if(NOT QUADSMC_WITH_DDS)
  message(FATAL_ERROR "QUADSMC_FUZZ needs QUADSMC_WITH_DDS (the codec and CDR targets use libddsc)")
endif()

set(QUADSMC_FUZZ_LIBFUZZER OFF)
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  set(QUADSMC_FUZZ_LIBFUZZER ON)
  if(NOT QUADSMC_SANITIZE)
    message(WARNING "QUADSMC_FUZZ with clang: also set QUADSMC_SANITIZE=ON (ASan + UBSan)")
  endif()
  # Coverage feedback from the project code the targets reach (loader, validation, codecs).
  foreach(lib quadsmc_mcap quadsmc_config quadsmc_sim quadsmc_dds quadsmc_msg quadsmc_plant quadsmc_guidance
              quadsmc_disturbance quadsmc_controller quadsmc_monitor)
    if(TARGET ${lib})
      target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link)
    endif()
  endforeach()
endif()

enable_testing()  # for a fuzz-only build (QUADSMC_BUILD_TESTS=OFF): ctest --test-dir B/fuzz
set(QUADSMC_FUZZ_TARGETS scenario codec cdr mcap)
set(fuzz_libs_scenario quadsmc::config)
set(fuzz_libs_codec quadsmc::msg)
set(fuzz_libs_cdr quadsmc::msg)
set(fuzz_libs_mcap quadsmc::mcap)

foreach(t ${QUADSMC_FUZZ_TARGETS})
  add_executable(replay_${t} fuzz_${t}.cpp replay_main.cpp)
  target_link_libraries(replay_${t} PRIVATE ${fuzz_libs_${t}} quadsmc_warnings)
  if(QUADSMC_FUZZ_LIBFUZZER)
    target_compile_options(replay_${t} PRIVATE -fsanitize=fuzzer-no-link)
    add_executable(fuzz_${t} fuzz_${t}.cpp)
    target_link_libraries(fuzz_${t} PRIVATE ${fuzz_libs_${t}} quadsmc_warnings)
    target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  endif()
  add_test(NAME fuzz.${t}.replay
           COMMAND replay_${t} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t}
                   ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
  set_tests_properties(fuzz.${t}.replay PROPERTIES LABELS fuzz TIMEOUT 120)
endforeach()

add_custom_target(fuzz_all)
foreach(t ${QUADSMC_FUZZ_TARGETS})
  add_dependencies(fuzz_all replay_${t})
  if(QUADSMC_FUZZ_LIBFUZZER)
    add_dependencies(fuzz_all fuzz_${t})
  endif()
endforeach()

# Regenerates the binary seeds of codec and cdr (committed): cmake --build B --target fuzz_seeds
add_executable(fuzz_seedgen seedgen.cpp)
target_link_libraries(fuzz_seedgen PRIVATE quadsmc::msg quadsmc::mcap quadsmc_warnings)
add_custom_target(fuzz_seeds
  COMMAND fuzz_seedgen ${CMAKE_CURRENT_SOURCE_DIR}/corpus
  DEPENDS fuzz_seedgen
  COMMENT "writing fuzz/corpus/{codec,cdr,mcap} seeds")
