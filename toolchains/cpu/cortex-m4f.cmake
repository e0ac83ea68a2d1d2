# Cortex-M4F: single-precision FPU (FPv4-SP-D16: STM32F4, nRF52), hard-float ABI;
# double arithmetic is software (libgcc). newlib multilib: thumb/v7e-m+fp/hard.
set(OSFTDE_CPU_FLAGS -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard)
