# Catch2 v2 (Debian's catch2 package); each TEST_CASE becomes one ctest test.
find_package(Catch2 2 REQUIRED CONFIG)
include(Catch)

add_executable(shearcell_tests
  support/main.cpp
  support/tolerance.cpp
  support/test_tolerance.cpp
  support/test_validation_json.cpp
  support/test_stiffness_runs.cpp
  support/test_quasistatic_resume.cpp
  core/test_contact.cpp
  contact/test_hertz.cpp
  core/test_single_grain.cpp
  core/test_reversibility.cpp
  core/test_fixed_grains.cpp
  core/test_guards.cpp
  core/test_cell_drive.cpp
  core/test_loaded_wall.cpp
  core/test_impose.cpp
  core/test_collision_energy.cpp
  core/test_observables.cpp
  core/test_body_forces.cpp
  core/test_threads.cpp
  core/test_pass_threads.cpp
  core/test_auto_dt.cpp
  neighbor/test_neighbor_list.cpp
  cell/test_cell.cpp
  cell/test_roughness.cpp
  protocol/test_deposit.cpp
  protocol/test_checkpoint.cpp
  protocol/test_cell_failure.cpp
  protocol/test_cell_overlaps.cpp
  protocol/test_cell_ledger.cpp
  protocol/test_cell_auto_dt.cpp
  integrate/test_implicit.cpp
  integrate/test_implicit_run.cpp
  integrate/test_implicit_drive.cpp
  wall/test_wall_law.cpp
  io/test_config.cpp
  io/test_import_export.cpp
  io/test_hdf5.cpp
  io/test_hdf5_decoding.cpp
  io/test_xdmf.cpp
  io/test_run_command.cpp
  io/test_ensemble.cpp
  io/test_contacts.cpp
  io/test_analysis_io.cpp
  analysis/test_steinhardt.cpp
  analysis/test_voronoi.cpp
  analysis/test_crystal.cpp
  analysis/test_distribution.cpp
)
target_include_directories(shearcell_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# HDF5 itself: test_hdf5.cpp writes files in HDF5's latest format with the C API.
target_link_libraries(shearcell_tests PRIVATE shearcell_validation shearcell_lib shearcell_options Catch2::Catch2
                      HDF5::HDF5)
target_compile_definitions(shearcell_tests PRIVATE
  SHEARCELL_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
  SHEARCELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# --warn NoTests: a test name the filter fails to match must fail, not pass
# silently (a ";" or "[" in a name once hid 40 tests from ctest).
catch_discover_tests(shearcell_tests EXTRA_ARGS --warn NoTests)
# The whole binary in one process (a case that leaves state behind for the
# next) runs in scripts/test-sanitize, under the sanitizers, without the
# cell-protocol cases; it used to run here as catch.all_cases (190 s).

# The command line itself, end to end (exit codes and messages).
add_test(NAME cli.version COMMAND shearcell --version)
set_tests_properties(cli.version PROPERTIES PASS_REGULAR_EXPRESSION "shearcell [0-9]+\\.[0-9]+\\.[0-9]+")
add_test(NAME cli.info_demo COMMAND shearcell info ${PROJECT_SOURCE_DIR}/configs/demo.toml)
set_tests_properties(cli.info_demo PROPERTIES PASS_REGULAR_EXPRESSION "steps per collision t_c/dt +8\\.86")
add_test(NAME cli.info_warns_large_dt
         COMMAND shearcell info ${PROJECT_SOURCE_DIR}/configs/examples/box.toml --set time.dt=2e-4)
set_tests_properties(cli.info_warns_large_dt PROPERTIES PASS_REGULAR_EXPRESSION "warning: dt = 0.0002 s")
add_test(NAME cli.unknown_key_exits_2
         COMMAND sh -c "$<TARGET_FILE:shearcell> run ${PROJECT_SOURCE_DIR}/configs/demo.toml --set material.stifness=1 --out ${CMAKE_CURRENT_BINARY_DIR}/tmp/cli_unknown; test $? -eq 2")
add_test(NAME cli.bench_smoke COMMAND shearcell bench --grains 300 --steps 50 --repeat 1)
if(SHEARCELL_WIDE_PASS_BUILT)
  set(_wide wide_pass)
  if(SHEARCELL_WIDE_PASS512_BUILT)
    list(APPEND _wide wide_pass512)
  endif()
  add_test(NAME cli.wide_pass_symbols
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/wide_pass_symbols.sh $<TARGET_FILE:shearcell_lib> ${_wide})
endif()
set_tests_properties(cli.bench_smoke PROPERTIES PASS_REGULAR_EXPRESSION
                     "bench: per step: drift [0-9.]+ us, list builds [0-9.]+ us, contacts [0-9.]+ us, kick [0-9.]+ us.*grain-steps/s: [0-9.e+]+\n$")
# Above 10^4 grains the packing is tiled (k^3 relaxed copies, O(N)): 20000 = 8 x 2500.
add_test(NAME cli.bench_tiled COMMAND shearcell bench --grains 20000 --steps 20 --repeat 1)
set_tests_properties(cli.bench_tiled PROPERTIES PASS_REGULAR_EXPRESSION
                     "20000 free grains.*tiled 2 x 2 x 2 \\(copies of 2500 grains\\).*grain-steps/s: [0-9.e+]+\n$")
# run --phases: where each shear cycle's time went, per grain step.
add_test(NAME cli.demo_phases
         COMMAND shearcell run ${PROJECT_SOURCE_DIR}/configs/demo.toml --set scene.cell.cycles=1 --phases --threads 2
                 --out ${CMAKE_CURRENT_BINARY_DIR}/tmp/cli_demo_phases --force)
set_tests_properties(cli.demo_phases PROPERTIES PASS_REGULAR_EXPRESSION
                     "cycle 1 per step \\(2 threads; passes now on drift [12], drive [12], contacts [12], kick [12]\\): drift [0-9.]+ us, wall drive [0-9.]+ us, list builds [0-9.]+ us, contacts [0-9.]+ us, kick [0-9.]+ us, the rest -?[0-9.]+ us\ncycle 1: ")
add_test(NAME cli.demo_runs
         COMMAND shearcell run ${PROJECT_SOURCE_DIR}/configs/demo.toml --out ${CMAKE_CURRENT_BINARY_DIR}/tmp/cli_demo --force)
# ... and no free grain leaves the cell (printed only when every row counts them all).
set_tests_properties(cli.demo_runs PROPERTIES PASS_REGULAR_EXPRESSION "cycle 4: .*containment: all [0-9]+ free grains inside the cell at every row.*output: .*run.h5")
# spec section 1: P d / k = 4.4e-3 and I = A omega d sqrt(rho/P) ~ 6e-4 at A = 0.05
add_test(NAME cli.info_cell COMMAND shearcell info ${PROJECT_SOURCE_DIR}/configs/cell.toml)
set_tests_properties(cli.info_cell PROPERTIES PASS_REGULAR_EXPRESSION "P d/k +0\\.00438.*sqrt\\(rho/P\\) +0\\.000574")
# Checkpoint/restart under a real SIGKILL (tests/cli/kill_resume.sh), compared with h5diff.
add_test(NAME cli.kill_resume
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/kill_resume.sh $<TARGET_FILE:shearcell> ${CMAKE_CURRENT_BINARY_DIR}/tmp/kill_resume)
set_tests_properties(cli.kill_resume PROPERTIES PASS_REGULAR_EXPRESSION "kill_resume: identical after resume: cycle [0-9]+")

# SIGTERM: exit 143, "interrupted", and `run --resume DIR` without a config (tests/cli/term_resume.sh).
add_test(NAME cli.term_resume
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/term_resume.sh $<TARGET_FILE:shearcell>
                 ${CMAKE_CURRENT_BINARY_DIR}/tmp/term_resume ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.term_resume PROPERTIES PASS_REGULAR_EXPRESSION "term_resume: identical after resume: cycle [0-9]+")

# The exports keep the run's analysis (LAMMPS data and XYZ), and real clients
# read them: LAMMPS's pair forces equal shearcell's, ASE sees the grains
# (tests/cli/export_clients.py; lammps and python3-ase are installed by
# scripts/test; without them the test is skipped).
add_test(NAME cli.export_clients COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/export_clients.py
                                         $<TARGET_FILE:shearcell> ${CMAKE_CURRENT_BINARY_DIR}/tmp/export_clients)
set_tests_properties(cli.export_clients PROPERTIES SKIP_RETURN_CODE 77
  PASS_REGULAR_EXPRESSION "export_clients: LAMMPS reads the data file.*pair energy of the same spring equals.*export_clients: ASE reads the XYZ export")

# ParaView (pvpython, Debian's python3-paraview, installed by scripts/test; without it
# the test is skipped) opens run.xdmf and sees every frame with its points and
# the per-grain analysis, equal to run.h5 (tests/cli/xdmf_client.py).
add_test(NAME cli.xdmf_client COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/xdmf_client.py
                                      $<TARGET_FILE:shearcell> ${CMAKE_CURRENT_BINARY_DIR}/tmp/xdmf_client)
set_tests_properties(cli.xdmf_client PROPERTIES SKIP_RETURN_CODE 77
  PASS_REGULAR_EXPRESSION "xdmf_client: ParaView reads run.xdmf opened 3 ways")

# A full disk (a file-size limit) stops analyze, convert and run with exit 2,
# naming the file, and replaces nothing (tests/cli/full_disk.sh).
add_test(NAME cli.full_disk
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/full_disk.sh $<TARGET_FILE:shearcell>
                 ${CMAKE_CURRENT_BINARY_DIR}/tmp/full_disk ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.full_disk PROPERTIES PASS_REGULAR_EXPRESSION "full_disk: analyze, convert and run stop")

# Hostile input (issue 20's reproducers): usage errors, scenes too large,
# non-regular files, a planted link, bad LAMMPS columns, edited checkpoints.
add_test(NAME cli.hostile_inputs
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/hostile_inputs.sh $<TARGET_FILE:shearcell>
                 ${CMAKE_CURRENT_BINARY_DIR}/tmp/hostile_inputs ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.hostile_inputs PROPERTIES PASS_REGULAR_EXPRESSION "hostile_inputs: every case refused")

# The example bed is extended XYZ that ASE reads (valid symbols, the roles in their own column).
add_test(NAME cli.bed_xyz_ase
         COMMAND /usr/bin/python3 -c "import sys, ase.io; a = ase.io.read(sys.argv[1], format='extxyz'); r = list(a.arrays['role']); assert len(a) == 264 and sorted(set(a.get_chemical_symbols())) == ['C', 'Si'] and list(a.pbc) == [True, False, True] and r.count('fixed') == 64 and r.count('free') == 200, a; print('bed.xyz: ASE reads', len(a), 'grains')"
                 ${PROJECT_SOURCE_DIR}/configs/examples/bed.xyz)
set_tests_properties(cli.bed_xyz_ase PROPERTIES PASS_REGULAR_EXPRESSION "bed.xyz: ASE reads 264 grains")

# The onset of crystallization of the ensemble figures on series with a known answer.
add_test(NAME cli.onset_check COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/onset_check.py ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.onset_check PROPERTIES PASS_REGULAR_EXPRESSION "onset_check: onset at cycle")

# Ensembles (tests/cli/ensemble.sh): serial, --jobs and mpirun give the same
# member files; an MPI ensemble killed part-way resumes to them; the figures.
find_program(MPIEXEC_PROGRAM NAMES mpirun mpiexec)
if(MPI_CXX_FOUND AND MPIEXEC_PROGRAM)
  add_test(NAME cli.ensemble
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/ensemble.sh $<TARGET_FILE:shearcell>
                   ${CMAKE_CURRENT_BINARY_DIR}/tmp/ensemble ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.ensemble PROPERTIES PASS_REGULAR_EXPRESSION "ensemble: all checks passed" TIMEOUT 600)
else()
  message(WARNING "MPI or mpirun not found: shearcell ensemble runs serially and with --jobs only, and cli.ensemble is not built")
endif()
# The cost estimate of a paper cell (L = 13 d: 12124 grains poured into a container 4 d wider on each side, 1000 cycles of 45600 steps).
add_test(NAME cli.info_estimate COMMAND shearcell info ${PROJECT_SOURCE_DIR}/configs/paper/L13_A0p05.toml)
set_tests_properties(cli.info_estimate PROPERTIES PASS_REGULAR_EXPRESSION
  "~12124 poured, ~5190 in the cell.*4\\.56e\\+07 of shear \\(1000 cycles\\).*run file.*shear time at [0-9.e+]+ grain-steps/s +~[0-9.]+ h")
# shearcell analyze: the last line is one JSON object; no free grain exits 2.
add_test(NAME cli.analyze_json
         COMMAND shearcell analyze ${PROJECT_SOURCE_DIR}/configs/examples/bed.xyz --diameter 3e-3 --json)
set_tests_properties(cli.analyze_json PROPERTIES
  PASS_REGULAR_EXPRESSION "^\\{\"file\": .*\"n_free\": 200,.*\"crystalline_fraction\": [0-9.e-]+,.*\"min_bonds\": 7,.*\\}\n$")
add_test(NAME cli.analyze_no_free_exits_2
         COMMAND sh -c "$<TARGET_FILE:shearcell> analyze ${PROJECT_SOURCE_DIR}/configs/examples/bed.xyz --diameter 3e-3 --wall Si --wall C; test $? -eq 2")
add_test(NAME cli.analyze_out_refuses_overwrite
         COMMAND sh -c "rm -f ${CMAKE_CURRENT_BINARY_DIR}/tmp/cli_analyze.h5; $<TARGET_FILE:shearcell> analyze ${PROJECT_SOURCE_DIR}/configs/examples/bed.xyz --diameter 3e-3 --out ${CMAKE_CURRENT_BINARY_DIR}/tmp/cli_analyze.h5 || exit 1; $<TARGET_FILE:shearcell> analyze ${PROJECT_SOURCE_DIR}/configs/examples/bed.xyz --diameter 3e-3 --out ${CMAKE_CURRENT_BINARY_DIR}/tmp/cli_analyze.h5; test $? -eq 2")
# A run file's final frame (the demo run's output; walls from the file's roles).
set_tests_properties(cli.demo_runs PROPERTIES FIXTURES_SETUP demo_run)
add_test(NAME cli.analyze_run_file COMMAND shearcell analyze ${CMAKE_CURRENT_BINARY_DIR}/tmp/cli_demo/run.h5 --json)
set_tests_properties(cli.analyze_run_file PROPERTIES FIXTURES_REQUIRED demo_run
  PASS_REGULAR_EXPRESSION "\"frame\": \"final\".*\"n_grains\": [0-9]+, \"n_free\": [0-9]+,.*\"phi_mean\": 0\\.[0-9]+")
add_test(NAME cli.analyze_bad_neighbors_exits_2
         COMMAND sh -c "$<TARGET_FILE:shearcell> analyze ${PROJECT_SOURCE_DIR}/configs/examples/bed.xyz --diameter 3e-3 --neighbors nearest:0; test $? -eq 2")
# The integrators' work-precision study (validation/implicit_study.cpp), quick
# mode: k x 1 and x 1e4, 30 grains, a few seconds.
add_test(NAME validation.implicit_study_quick COMMAND implicit_study --quick --grains 30)
set_tests_properties(validation.implicit_study_quick PROPERTIES PASS_REGULAR_EXPRESSION "\\| overdamped \\| 6\\.54e\\+06 \\|")
# The validation harness, quick mode (issue 6): every study runs and asserts
# its criteria; those listed in validation/known_failures.txt are reported as
# failing but do not fail the test. A few minutes on one core.
add_test(NAME validation.quick
         COMMAND sh -c "SHEARCELL=$<TARGET_FILE:shearcell> bash ${PROJECT_SOURCE_DIR}/validation/run --quick --out ${CMAKE_CURRENT_BINARY_DIR}/tmp/validation && test -s ${CMAKE_CURRENT_BINARY_DIR}/tmp/validation/report.md && ls ${CMAKE_CURRENT_BINARY_DIR}/tmp/validation/timestep_positions.png")
set_tests_properties(validation.quick PROPERTIES TIMEOUT 900)
# Every study again from its runs file (validate --reanalyze): the
# same sections and results, with nothing run.
add_test(NAME validation.reanalyze
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/cli/reanalyze.sh $<TARGET_FILE:shearcell>
                 ${CMAKE_CURRENT_BINARY_DIR}/tmp/validation ${PROJECT_SOURCE_DIR}/validation/known_failures.txt)
set_tests_properties(validation.reanalyze PROPERTIES DEPENDS validation.quick)
