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
#: A frame moved with the walk (recording/follow.py): the 3D views render in it
FOLLOW = "world/follow"
FLOOR = "world/floor"
COM = "world/com/measured"
COM_TRAIL = "world/com/measured_trail"
COM_REF = "world/com/reference"
COM_GROUND = "world/com/ground"  # the measured CoM projected on the floor
COM_LINE = "world/com/vertical"  # a line from COM_GROUND up to the measured CoM
COM_REF_TRAIL = "world/com/reference_trail"
ZMP = "world/zmp/measured"
ZMP_TRAIL = "world/zmp/measured_trail"
ZMP_REF = "world/zmp/reference"
ZMP_REF_TRAIL = "world/zmp/reference_trail"
SUPPORT_POLYGON = "world/support_polygon"
FOOTSTEPS = "world/footsteps"
PLAN = "world/plan"
PLAN_FOOTHOLDS = "world/plan/footholds"
PLAN_COM = "world/plan/com"
PLAN_ZMP = "world/plan/zmp"
ROBOT = "world/robot"
BASE = "world/robot/base"
SOLES = {"left": "world/robot/left_sole", "right": "world/robot/right_sole"}
LINKS = "world/robot/links"  # LINKS/<body>: Transform3D of each link, every scene tick
LINK_MESH = "mesh"  # LINKS/<body>/mesh: its visual Mesh3D in the body frame, static
SKELETON = "world/robot/skeleton"  # LineStrips3D: one strip per kinematic chain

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
ZMP_MARGIN = "plots/other/zmp_margin"  # full model: ZMP distance inside the polygon [m]
DCM_ERROR = "plots/other/dcm_error"  # full model: [x, y] of ξ - ξ_ref [m]

# per MPC solve: on mpc_time, and on sim_time at the solve's t = k T
MPC = "mpc"
SOLVE_MS = "mpc/solve_ms"  # [cycle_ms, solver_ms]
ITERATIONS = "mpc/iterations"  # [iterations, yaw_iterations]
QP_SIZE = "mpc/qp_size"  # [n_variables, n_constraints]
#: entity -> (SolveStats field, series name with its unit), one column each, in order
MPC_SERIES = {
    SOLVE_MS: (("cycle_ms", "cycle: build + solve [ms]"), ("solver_ms", "solver only [ms]")),
    ITERATIONS: (("iterations", "x/y QP iterations"), ("yaw_iterations", "yaw QP iterations")),
    QP_SIZE: (("n_variables", "QP variables"), ("n_constraints", "QP inequality rows")),
}
FEASIBLE = "mpc/feasible"  # 1 feasible, 0 not
STATUS = "mpc/status"  # TextLog: proxsuite's status per solve
BASES = "mpc/bases"  # TextDocument, static

RUN_INFO = "run/info"
#: TextDocument, static: the run's headline numbers (velocity error, tilt, ZMP margin, slip)
HEADLINE = "run/headline"
#: TextDocument, static, logged last: how the run ended; a recording without it is incomplete
RUN_END = "run/end"
