# Cortex-M7 with the double-precision FPU (FPv5-D16: STM32F7x7/H7, i.MX RT, SAM E70),
# hard-float ABI. newlib multilib: thumb/v7e-m+dp/hard.
set(OSFTDE_CPU_FLAGS -mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard)
