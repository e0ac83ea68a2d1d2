# emulator_tests (unit): the CiA 402 drive emulator over the virtual CAN bus.
osftde_add_test_suite(emulator_tests LABEL unit
  SOURCES test_emulated_drive.cpp
  LIBS osftde::drive_emulator osftde::sim)
# The test compares the emulated drive's object dictionary with its EDS.
target_compile_definitions(emulator_tests PRIVATE
  OSFTDE_DRIVE_EDS="${PROJECT_SOURCE_DIR}/sim/drives/osftde_drive.eds")
