"""Array layouts, statuses and event kinds shared by every simulator (private).

Plain Python (no Numba), so the packing layer and the result classes load
without the compiler; the rules are those of :mod:`emva._core`.
"""

# -- array layouts shared by every plant -------------------------------------------
P_M, P_K, P_X0, P_XMIN, P_XMAX, P_FC, P_FS, P_VS, P_DELTA, P_B, P_R, P_XM = range(12)
P_SIZE = 12

T_ON, T_XC, T_RX, T_RV, T_TERMINAL = range(5)
T_SIZE = 5

# control: the slots every plant reads; a plant appends its own from C_CORE_SIZE
(C_LAW, C_K, C_EPS, C_ESTAR, C_KICK_T, C_KICK_F, C_KICK_DIR, C_KICK_N, C_CATCH,
 C_CATCH_DIR) = range(10)
# strategy hook: the open-loop square wave of LAW_RESONANCE (emva._strategy_laws)
C_WAVE_F, C_WAVE_FREQ, C_WAVE_DUTY, C_WAVE_PHASE = range(10, 14)
C_CORE_SIZE = 14
CATCH_FEEDFORWARD, CATCH_SOFT = 1.0, 2.0  # values of C[C_CATCH] (0: no catch)
LAW_NONE, LAW_PAPER, LAW_ENERGY, LAW_RESONANCE = 0, 1, 2, 3
# the current-limit bound of emva.strategies runs on the energy law's code
LAW_CODES = {"none": LAW_NONE, "paper": LAW_PAPER, "energy": LAW_ENERGY,
             "bound": LAW_ENERGY, "resonance": LAW_RESONANCE}

(O_RTOL, O_ATOL_X, O_ATOL_V, O_ATOL_I, O_HMAX, O_H0, O_MAX_STEPS, O_MAX_EVENTS, O_EVENT_TOL,
 O_ZENO_V, O_STOP_WHEN_HELD) = range(11)
O_SIZE = 11
#: the option field behind each slot, in order (a plant without currents packs 0 for atol_i)
OPTION_FIELDS = ("rtol", "atol_x", "atol_v", "atol_i", "h_max", "h0", "max_steps",
                 "max_events", "event_tol", "zeno_v", "stop_when_held")
assert len(OPTION_FIELDS) == O_SIZE

# info written by every kernel; a plant appends its own from I_CORE_SIZE
(I_NEVENTS, I_NSTEPS, I_NREJECT, I_NRHS, I_NOUT, I_T, I_X, I_V, I_TK, I_XK,
 I_VK) = range(11)
I_CORE_SIZE = 11

# sample columns: the state components first, then the plant's own (force first)
OUT_X, OUT_V = 0, 1

ST_RUNNING, ST_COMPLETED, ST_REST, ST_HELD, ST_TARGET, ST_MAX_STEPS, ST_MAX_EVENTS, \
    ST_UNDERFLOW = range(8)
STATUS_NAMES = ("running", "completed", "rest", "held", "target", "max_steps",
                "max_events", "step_size_underflow")

(EV_TURN, EV_STICK, EV_SLIP, EV_IMPACT, EV_REST_ON_STOP, EV_LEAVE_STOP, EV_SAT_ON,
 EV_SAT_OFF, EV_DZ_IN, EV_DZ_OUT, EV_ENERGY, EV_TARGET, EV_KICK_END, EV_START,
 EV_SLIDE_END, EV_CATCH_START, EV_DZ_SLIDE) = range(17)
EVENT_NAMES = ("turn", "stick", "slip", "impact", "rest_on_stop", "leave_stop",
               "saturate", "unsaturate", "deadzone_in", "deadzone_out", "energy_switch",
               "target_entry", "kickoff_end", "start", "energy_slide_end", "catch_start",
               "deadzone_slide")

PH_KICK, PH_KEYON, PH_CATCH = 0, 1, 2
