"""Array layouts of the batched plant: the state vector and the per-vehicle parameter row.

The engine steps ``N`` vehicles at once. Their states live in one ``(N, NX)`` array and their
(true, uncertain) parameters in one ``(N, NP)`` array, so the compiled kernels read plain
floats and never touch Python objects. The index names below are the only place the layout
is written down; everything else uses them.
"""

from __future__ import annotations

__all__ = [
    "CONTACT_PHASE",
    "NX",
    "X_POS",
    "X_VEL",
    "X_EUL",
    "X_RATE",
    "X_OMEGA",
    "STATE_NAMES",
    "MAX_WAVES",
    "NP",
]

# --- state: NED position, body velocity, Euler angles 3-2-1, body rates, rotor speeds -------
X_POS = 0  # x, y, z (NED, m)
X_VEL = 3  # u, v, w (body, m/s)
X_EUL = 6  # phi, theta, psi (rad)
X_RATE = 9  # p, q, r (body, rad/s)
X_OMEGA = 12  # Omega_1..4 (rad/s), rotor order of buoyland.plant.rotors
NX = 16
STATE_NAMES = (
    "x", "y", "z", "u", "v", "w", "phi", "theta", "psi", "p", "q", "r",
    "omega1", "omega2", "omega3", "omega4",
)  # fmt: skip

# --- parameters --------------------------------------------------------------------------
#: heave components a parameter row holds: the thesis's three sinusoids, or the components of a
#: sea spectrum (:mod:`buoyland.plant.sea`)
MAX_WAVES = 64
(
    P_MASS, P_IXX, P_IYY, P_IZZ, P_JR, P_CDAD, P_CT, P_CMQ, P_R, P_ARM, P_GEAR, P_ROTOR_H,
    P_TAU, P_KM, P_ETA_R3_JT, P_UMAX, P_GYRO,
    P_RHO0, P_TISA, P_LAPSE, P_RGAS, P_G0, P_RE, P_TMSL,
    P_WIND_V, P_WIND_H, P_WIND_P, P_WIND_DIR, P_WIND_HMIN,
    P_PLAT_N, P_PLAT_E, P_PLAT_H, P_PLAT_R,
    P_GSIGN,
) = range(34)  # fmt: skip
# P_GSIGN: four coefficients c_i of the gyro residual rate Omega_r = sum c_i Omega_i (Eq. 3-31)
P_MDIST = P_GSIGN + 4  # three constant body disturbance moments (N m)
# turbulence (:mod:`buoyland.plant.turbulence`): the current gust, held over a control step --
# linear (N, E, D, m/s) and angular about the wind axes (p, q, r, rad/s), the bearing the mean
# wind blows toward (rad), and the rotor-inflow thrust factor; then the filter's settings
P_GUST = P_MDIST + 3
P_GUST_CHI = P_GUST + 6
P_INFLOW = P_GUST + 7
P_TURB = P_GUST + 8  # 0: no turbulence, 1: Dryden
P_TURB_W20 = P_GUST + 9  # wind at 6.1 m (20 ft) setting the intensity; < 0: from the wind profile
P_TURB_VMIN = P_GUST + 10  # least convection speed (m/s)
P_TURB_SPAN = P_GUST + 11  # rotor span b (m)
P_NOISE_SEED = P_GUST + 12  # the vehicle's noise key (seed, vehicle number), as the sensors'
P_NOISE_ID = P_GUST + 13
# deck motion (:func:`buoyland.plant.environment.deck_slope_p`): 1 when the deck rolls and
# pitches with the wave slope, the bearing the waves travel toward (rad), the buoy's natural
# frequency (rad/s) and damping ratio
P_DECK_TILT = P_GUST + 14
P_WAVE_DIR = P_GUST + 15
P_DECK_WN = P_GUST + 16
P_DECK_ZETA = P_GUST + 17
# touchdown contact (:mod:`buoyland.plant.contact`): 1 when the feet meet the deck (in
# flight: the first touch ends the flight, so no contact force acts before it), 2 once a
# vehicle is in the contact phase (the feet's forces act); their stiffness (N/m per foot),
# damping (N s/m), friction coefficient, the time the contact phase lasts before the outcome
# is judged (s); then the phase's bookkeeping for each vehicle
P_CONTACT = P_GUST + 18
#: :data:`P_CONTACT` of a vehicle on its feet: the contact forces act
CONTACT_PHASE = 2.0
P_FOOT_K = P_GUST + 19
P_FOOT_C = P_GUST + 20
P_FOOT_MU = P_GUST + 21
P_SETTLE = P_GUST + 22
P_FOOT_R = P_GUST + 23  # feet radius from the centre, under the rotor arms (m)
P_LIFT = P_GUST + 24  # highest lowest-foot clearance since the first contact (m)
P_DECK_TOP = P_GUST + 25  # the highest the deck can reach anywhere (m above MSL): no foot
# can touch while the centre of mass is higher than this plus the feet's reach
P_NWAVES = P_GUST + 26  # heave components in use
P_WAVES = P_GUST + 27
# waves: amplitude, angular frequency, phase for each of MAX_WAVES components
# then, with the deck following the waves, each component's slope term g sin(a - lag) (the
# gain g = a k |H(w)|, the lag arg H(w), :func:`wave_slope_terms`) as the coefficients of
# sin(a) and cos(a), a = w t + phase: g cos(lag) and -g sin(lag), so that the heave's cosine
# and one sine give the slope (constants of the row, not of the time)
P_SLOPE_SIN = P_WAVES + 3 * MAX_WAVES
P_SLOPE_COS = P_SLOPE_SIN + MAX_WAVES
# the cosine and sine of the wind's direction (P_WIND_DIR), constants of the row
P_WIND_COS = P_SLOPE_COS + MAX_WAVES
P_WIND_SIN = P_WIND_COS + 1
# the cosine and sine of the bearing the waves travel toward (P_WAVE_DIR)
P_WAVE_COS = P_WIND_SIN + 1
P_WAVE_SIN = P_WAVE_COS + 1
# the deck's planes at an RK4 step's later times (:func:`buoyland.plant.environment.
# deck_planes_p`): the half step they are for (s; 0 until the first), and each component's
# rotation over it, cos(w h / 2) and sin(w h / 2), filled at the first step of that length
P_ROT_H = P_WAVE_SIN + 1
P_ROT_C = P_ROT_H + 1
P_ROT_S = P_ROT_C + MAX_WAVES
# each component's angle carried from one RK4 step's end to the next step (deck_planes_p) in
# two slots: each slot's time (s), the steps it may still be carried (0: empty, the zeros of a
# new row), then each component's cosine and sine at that time, MAX_WAVES a slot
P_PH_T = P_ROT_S + MAX_WAVES
P_PH_LEFT = P_PH_T + 2
P_PH_C = P_PH_LEFT + 2
P_PH_S = P_PH_C + 2 * MAX_WAVES
NP = P_PH_S + 2 * MAX_WAVES
#: gravity of the deep-water dispersion relation k = w^2 / g (m/s^2)
G_WAVE = 9.80665
