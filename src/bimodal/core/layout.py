"""Index layout of the flat parameter, state and output arrays shared by the kernels.

Module-level integers are compile-time constants for numba, so naming slots
costs nothing at run time.
"""

# --- global parameter vector p ------------------------------------------------
P_M = 0          # body mass (kg)
P_I = 1          # body moment of inertia (kg m^2)
P_G = 2          # gravity along -Y (m/s^2)
P_GX = 3         # gravity along +X (m/s^2)
P_MERE = 4       # m_e r_e (kg m)
P_JM = 5         # rotor + eccentric weight inertia (kg m^2)
P_AXX = 6        # motor axis v_M, body X (m)
P_AXY = 7        # motor axis v_M, body Y (m)
P_THM0 = 8       # initial eccentric phase (rad)
P_WD = 9         # omega_Md (rad/s)
P_TMD = 10       # T_Md (N m)
P_TSTART = 11    # motor start (s)
P_TBRAKE = 12    # braking start (s), < 0: none
P_KY = 13        # Eq. 23
P_DY = 14
P_KX = 15        # Eq. 24
P_DX = 16
P_MUES = 17
P_MUED = 18
P_DT = 19        # time step (s)
P_MOTOR = 20     # MOTOR_* below
P_KT = 21
P_RM = 22
P_VMAX = 23
P_KP = 24
P_KI = 25
P_KD = 26
P_CTRL_DT = 27   # control period (s)
P_VLIMIT = 28    # runaway speed limit (m/s); angular limit is this / 0.1 m
P_STOPHOP = 29   # stop this long after a hop's lift-off (s); < 0: never
P_INERTIAL = 30  # INERTIAL_* below: how the eccentric weight acts on the body
P_CSLIP = 31     # CSLIP_* below: the corner slider rule (Eq. 24)
P_CHUNK = 32     # 1: run() stops before evaluating its last step (the next chunk does it)

MOTOR_IDEAL = 0        # the Fig. 1(b) speed profile, exactly
MOTOR_PID = 1          # DC motor under discrete PID speed control
P_RLOAD = 33     # LOAD_* below: does the PID rotor feel the eccentric weight's load (Eq. 5, T_r)
P_STOPLAND = 34  # stop this long after a hop's landing (s); < 0: never
# 35-39: free

LOAD_COUPLED = 0       # Eq. 5 with T_r: K_T I = Q_M, what the rotor needs (core/rotor_load.py)
LOAD_NONE = 1          # Eq. 5 with T_r = 0 as printed: J_M omega_M' = K_T I

P_TKIND = 40     # TERRAIN_* below: how the ground profile is evaluated (core/terrain.py)
P_TTAN = 41      # slope: tan(alpha), the height gained per metre along +X
P_TTOP = 41      # grid: the highest point of the profile (m): corners above it skip the contact
P_TCOS = 42      # slope: cos(alpha)
P_TSIN = 43      # slope: sin(alpha)
P_TX0 = 44       # grid: x of the first knot (m)
P_TDX = 45       # grid: knot spacing (m)
P_TVX = 46       # grid with a vertex: the terrain's convex corner (step edge), x (m)
P_TVY = 47       # ... and y (m)
NP = 48

TERRAIN_FLAT = 0    # the line y = 0: height 0, normal (0, 1), exactly today's arithmetic
TERRAIN_SLOPE = 1   # the line y = x tan(alpha), evaluated analytically
TERRAIN_GRID = 2    # C1 cubic (Catmull-Rom) through heights on a uniform grid
TERRAIN_GRID_VERTEX = 3  # as GRID, plus a convex terrain corner that the body's edges touch

INERTIAL_MOMENTUM = 0  # point mass on the body: absolute acceleration (docs/model.md)
INERTIAL_EQ4 = 1       # Eq. 4 as printed: m_e r_e omega_M^2, motor speed relative to the body

CSLIP_SUSTAINED = 0    # a slipping corner keeps kinetic friction until its velocity reverses
CSLIP_LITERAL = 1      # Eq. 24 as printed, anchor fixed at first contact

# --- per-rod parameter rows rp[i, :] -------------------------------------------
R_RX = 0         # root, body X (m)
R_RY = 1         # root, body Y (m)
R_H0 = 2
R_PHI0 = 3
R_K1 = 4
R_D1 = 5
R_K2 = 6
R_D2 = 7
R_MUS = 8
R_MUD = 9
R_KA = 10
R_FRIC = 11      # FRIC_* below
R_CAP = 12
R_C0 = 13        # cos(phi0), precomputed
R_S0 = 14        # sin(phi0), precomputed
NRP = 15

FRIC_CAPPED = 0  # Eqs. 14/16, apparent coefficient capped at R_CAP * mu
FRIC_APPARENT = 1  # Eqs. 14/16 as printed (wedges when 1 - mu tan(psi2) <= 0)
FRIC_COULOMB = 2  # plain mu_s / mu_d

# --- per-rod state rows rs[i, :] -----------------------------------------------
S_MODE = 0       # CONTACT_* below
S_PX = 1         # tip x on the ground (m)
S_B = 2          # knee half-angle b, phi_2 = 2 b (rad)
S_PHI1P = 3      # phi_1 at the previous step (damping)
S_BP = 4         # b at the previous step (damping)
S_NX = 5         # natural tip x at the previous step (touch-down interpolation)
S_NY = 6         # natural tip y at the previous step
S_SLIPS = 7      # cumulative count of stick -> slip onsets
S_AIRT = 8       # cumulative time in the air (s)
S_WFRIC = 9      # cumulative friction work at the tip (J)
S_N = 10         # last normal force (N)
S_F = 11         # last friction force (N)
S_U = 12         # last elastic energy (J)
S_PHI1 = 13      # last phi_1
S_DP = 14        # last slip displacement (m): first guess of the next slip solve
S_SLOPE = 15     # last slip solve's d(balance)/d(distance) (N/m): secant prediction
S_GX = 16        # last force on the body from this rod, world x (N)
S_GY = 17        # last force on the body from this rod, world y (N)
S_TQ = 18        # its moment about the CoM (N m)
S_WB = 19        # work the body did on the rod over the last step (J): the slip's booking
S_WNEG = 20      # cumulative negative friction parts (J, <= 0): flagged, not booked
NRS = 21

CONTACT_AIR = 0
CONTACT_STICK = 1
CONTACT_SLIP_FWD = 2
CONTACT_SLIP_BWD = 3

# --- per-corner state rows cs[j, :] --------------------------------------------
C_ON = 0         # 1 while in contact
C_XC = 1         # slider anchor x_c (m)
C_FX = 2         # last F_gx (N)
C_FY = 3         # last F_gy (N)
C_SLIP = 4       # while slipping: the sign of the corner's sliding velocity; 0 stuck
C_PRESSED = 5    # 1 while below the ground with no force (F_gy <= 0): the normal spring's
                 # energy is still recorded, and booked as it relaxes (core/energy.py)
C_U = 6          # the tangential spring's stretch after the last update (m, along the ground)
NCS = 7

# --- body / motor state vector q -----------------------------------------------
Q_X = 0
Q_Y = 1
Q_TH = 2
Q_VX = 3
Q_VY = 4
Q_W = 5
Q_THM = 6        # motor angle relative to the body (rad)
Q_WM = 7         # motor speed relative to the body (rad/s)
Q_T = 8          # time (s)
Q_VCMD = 9       # PID: held voltage command (V)
Q_IERR = 10      # PID: integral of the speed error (rad)
Q_EPREV = 11     # PID: previous speed error (rad/s)
Q_NEXTCTRL = 12  # PID: time of the next control update (s)
Q_TM = 13        # last motor torque T_M on the rotor (N m)
Q_STRUCK = 14    # 1 once a corner has touched the ground
Q_TLIFT = 15     # time the body left every contact after a strike (s), -1 before
Q_STEP = 16      # global step count: t = Q_STEP * dt, so a run can be cut into chunks
Q_EDRAWN = 17    # cumulative energy drawn, braking not recovered: int max(P_in, 0) dt (J)
Q_EMOTOR = 18    # cumulative drive work on the mechanical system, int Q_M dtheta_M (J)
Q_EELEC = 19     # PID: cumulative electrical energy int V I dt (J)
Q_ECOPPER = 20   # PID: cumulative copper loss int I^2 R_M dt (J)
Q_LROD = 21      # cumulative rod joint damping (Eq. 11) and released rod energy (J)
Q_LCDAMP = 22    # cumulative corner dashpot loss, d_y and d_x (Eqs. 23-24) (J)
Q_LCSLIDE = 23   # cumulative corner slider loss and released corner energy (Eq. 24) (J)
Q_TAIR = 24      # start of the current flight after a strike (s), -1 while touching
Q_TLAND = 25     # time of a hop's landing: first touch after a flight >= MIN_LAND_FLIGHT (s)
NQ = 26

# --- output columns ------------------------------------------------------------
O_T = 0
O_X = 1
O_Y = 2
O_TH = 3
O_VX = 4
O_VY = 5
O_W = 6
O_THM = 7
O_WM = 8
O_FMX = 9
O_FMY = 10
O_TREACT = 11    # reaction torque on the body, -T_M (N m)
O_ENERGY = 12    # kinetic + gravitational + elastic (rods, ground springs) (J)
O_GFX = 13       # sum of corner F_gx (N)
O_GFY = 14       # sum of corner F_gy (N)
O_NCORNER = 15   # number of corners in contact
O_EMOTOR = 16    # Q_EMOTOR ... Q_LCSLIDE, recorded (docs/energy.md)
O_EELEC = 17
O_ECOPPER = 18
O_LROD = 19
O_LCDAMP = 20
O_LCSLIDE = 21
O_LFRIC = 22     # sum over the rods of S_WFRIC (tip friction work) (J)
O_EDRAWN = 23    # Q_EDRAWN: the energy_J of the metrics
O_S = 24         # progress along the ground: arc length to the CoM's foot point (m)
O_HN = 25        # CoM height above the local ground, along the normal (m)
O_NEDGE = 26     # body edges touching the terrain's corner (step edge)
O_LFNEG = 27     # sum over the rods of S_WNEG: slip steps' negative friction parts (J, <= 0)
NO_BASE = 28

# per rod, after the base block
OR_ROOTX = 0
OR_ROOTY = 1
OR_TIPX = 2
OR_TIPY = 3
OR_DPHI1 = 4     # Delta phi_1 = phi0 - phi_1 (Eq. 10)
OR_PHI2 = 5      # Delta phi_2 = phi_2 (Eq. 10)
OR_N = 6
OR_F = 7
OR_MODE = 8
OR_SLIPS = 9
OR_AIRT = 10
OR_WFRIC = 11
OR_U = 12
NOR = 13

# status codes returned by the integrator
ST_OK = 0
ST_NONFINITE = 1
ST_BELOW_GROUND = 2
ST_ROD = 3       # rod geometry impossible (root under the ground, knee did not converge)
ST_RUNAWAY = 4   # speed above the runaway limit: the step is too large for the contact stiffness

