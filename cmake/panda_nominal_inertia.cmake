# The offline A_bar of the Panda (targets/nominal_inertia_tool), one definition
# for every build that generates it (the host's targets/, the Cortex-M7 image),
# so that host_sim's Gauss Table I, the firmware's figure eight, the benchmark,
# the step replay and the Cortex-M7 image run the same A_bar: grid +/- 0.3 rad
# per joint around the ready posture q_ready = (0, -pi/4, 0, -3pi/4, 0, pi/2,
# pi/4) rad (written to 17 digits, so the grid is bit for bit the one the Gauss
# scenario used to search at start-up), 3 points per joint (3^7 = 2187
# postures), scale chosen by the energy norm. The 2-norm box search is off
# (--norm2-box off): on 7 joints it would cost some 30 further passes over the
# grid, for a figure nothing reads.
set(OSFTDE_PANDA_NOMINAL_ARGS
    --center-rad 0.0,-0.7853981633974483,0.0,-2.356194490192345,0.0,1.5707963267948966,0.7853981633974483
    --half-width-rad 0.3 --points 3 --norm energy --norm2-box off)

# Beyond the paper: the Panda's configuration-scheduled A_bar (README, "A
# scheduled A_bar"), exact model: cells over joints 2 and 4 (shoulder and
# elbow pitch, which move A(q) the most), 3 x 3 cells of 20 deg around q_ready
# (q2 in [-75, -15] deg, q4 in [-165, -105] deg), 1 deg of hysteresis; each
# cell's scale by the energy norm over the cell widened by it (3 points per
# scheduled joint) and the other joints +/- 0.3 rad around q_ready (2 points
# each: 288 postures per cell), every cell below 0.9 or no table.
set(OSFTDE_PANDA_NOMINAL_SCHEDULE_ARGS
    --center-rad 0.0,-0.7853981633974483,0.0,-2.356194490192345,0.0,1.5707963267948966,0.7853981633974483
    --half-width-rad 0.3 --points 3 --other-points 2 --norm energy
    --schedule-joints 2,4 --schedule-lower-deg -75,-165 --schedule-width-deg 20,20 --schedule-cells 3,3
    --hysteresis-deg 1 --schedule-max-norm 0.9)

# Beyond the paper: a schedule for the Panda stretched (tests/sim/
# test_singular_posture.cpp, README "Known limits"): the path from q_ready's
# shoulder with q4 = -1.2 rad out to -0.25 rad through the singular posture
# q4* = -0.4625 rad. One constant A_bar over that path meets the energy-norm
# condition only at 0.95 (s = 0.26 of A at its middle); 12 cells of 5 deg over
# q4 in [-70, -10] deg, the other joints checked +/- 0.05 rad around the path
# (2 points each: 192 postures per cell), hold 0.37 or less.
set(OSFTDE_PANDA_STRETCH_SCHEDULE_ARGS
    --center-rad 0.0,-0.7853981633974483,0.0,-1.2,0.0,1.5707963267948966,0.7853981633974483
    --half-width-rad 0.05 --points 3 --other-points 2 --norm energy
    --schedule-joints 4 --schedule-lower-deg -70 --schedule-width-deg 5 --schedule-cells 12
    --hysteresis-deg 0.5 --schedule-max-norm 0.5)
