# The offline A_bar of the paper's arm (targets/nominal_inertia_tool), one
# definition for every build that generates it (the host's targets/, the
# Cortex-M7 image), so both run the same A_bar: grid +/- 15 deg per joint
# around the initial posture (30, 60, 30) deg, 7 points per joint, scale
# chosen by the energy norm.
set(OSFTDE_NOMINAL_ARGS --center 30,60,30 --half-width 15 --points 7 --norm energy)
