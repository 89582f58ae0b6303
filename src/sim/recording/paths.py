"""Timeline names and entity paths of a recording.

The writer, the blueprint and the reader all use these names, so they cannot drift apart.
"""

APPLICATION_ID = "sim"

#: The 1 kHz trajectory's time [s].
SIM_TIME = "sim_time"
#: The time of each MPC solve, t = k T [s].
MPC_TIME = "mpc_time"
TIMELINES = (SIM_TIME, MPC_TIME)

# 3D world, z up, SI units
WORLD = "world"
FLOOR = "world/floor"
COM = "world/com/measured"
COM_PATH = "world/com/measured_path"
COM_REF = "world/com/reference"
COM_REF_PATH = "world/com/reference_path"
ZMP = "world/zmp/measured"
ZMP_PATH = "world/zmp/measured_path"
ZMP_REF = "world/zmp/reference"
ZMP_REF_PATH = "world/zmp/reference_path"
SUPPORT_POLYGON = "world/support_polygon"
FOOTSTEPS = "world/footsteps"
PLAN_FOOTHOLDS = "world/plan/footholds"
PLAN_COM = "world/plan/com"
PLAN_ZMP = "world/plan/zmp"
ROBOT = "world/robot"
BASE = "world/robot/base"
SOLES = {"left": "world/robot/left_sole", "right": "world/robot/right_sole"}
LINKS = "world/robot/links"

# time series; an entity holds the series plotted together, one column each
# (names in its static SeriesLines), e.g. plots/com/x = [measured, reference]
PLOTS = "plots"
COM_SERIES = "plots/com"  # plots/com/{x,y}: [measured, reference]
ZMP_SERIES = "plots/zmp"  # plots/zmp/{x,y}: [measured, reference]
VELOCITY = "plots/velocity"  # plots/velocity/{forward,lateral,yaw_rate}: [measured, command]
WAIST_YAW = "plots/waist_yaw"
CONTACT = "plots/contact"  # [left, right], 1 in contact
BASE_HEIGHT = "plots/base/height"
BASE_TILT = "plots/base/tilt_deg"
FORCES = "plots/forces"  # plots/forces/<trajectory key>: one column per array column
OTHER = "plots/other"  # plots/other/<trajectory key>: the same

# per MPC solve (mpc_time)
MPC = "mpc"
SOLVE_MS = "mpc/solve_ms"  # [cycle_ms, solver_ms]
ITERATIONS = "mpc/iterations"  # [iterations, yaw_iterations]
QP_SIZE = "mpc/qp_size"  # [n_variables, n_constraints]
MPC_SERIES = {
    SOLVE_MS: ("cycle_ms", "solver_ms"),
    ITERATIONS: ("iterations", "yaw_iterations"),
    QP_SIZE: ("n_variables", "n_constraints"),
}
FEASIBLE = "mpc/feasible"  # 1 feasible, 0 not
STATUS = "mpc/status"  # TextLog: proxsuite's status per solve
BASES = "mpc/bases"  # TextDocument, static

RUN_INFO = "run/info"
