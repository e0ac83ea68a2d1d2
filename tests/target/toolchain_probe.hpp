// Preprocessed by check_toolchain.cmake with arm-none-eabi-g++: fails without libstdc++ for newlib.
#include <array>
#include <cmath>
#include <tuple>
