# The offline A_bar of the paper's arm (targets/nominal_inertia_tool), one
# definition for every build that generates it (the host's targets/, the
# Cortex-M7 image), so both run the same A_bar: grid +/- 15 deg per joint
# around the initial posture (30, 60, 30) deg, 7 points per joint, scale
# chosen by the energy norm.
set(OSFTDE_NOMINAL_ARGS --center 30,60,30 --half-width 15 --points 7 --norm energy)

# Beyond the paper: the configuration-scheduled A_bar of the paper's arm
# (README, "A scheduled A_bar"): cells over joints 2 and 3 (A(q) does not
# depend on joint 1), q2 in [0, 105] deg by 21 deg, q3 in [-90, 90] deg by
# 30 deg (the amplitude sweep's paths lie within), 1 deg of hysteresis; each
# cell's scale chosen by the energy norm over the cell widened by the
# hysteresis, 7 points per scheduled joint, and every cell's worst case below
# 0.5 or no table.
set(OSFTDE_NOMINAL_SCHEDULE_ARGS --center 30,60,30 --half-width 0 --points 7 --norm energy
    --schedule-joints 2,3 --schedule-lower-deg 0,-90 --schedule-width-deg 21,30 --schedule-cells 5,6
    --hysteresis-deg 1 --schedule-max-norm 0.5)
