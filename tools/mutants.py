"""Mutation check: deliberate errors put into a scratch copy of the package, one at a time; the tests
must catch every one, and the test named for it must be among the failures (it fails for the right
reason, not by accident).

    python tools/mutants.py            the whole list (about 10-15 min on a quiet machine)
    python tools/mutants.py --fast     the CI subset (about 1 min)
    python tools/mutants.py --list     print the list
    python tools/mutants.py --only G-LEAD-SIGN,P66-FB-SIGN   some of them

The package (src/, tests/, tools/, pyproject.toml) is copied to a temporary directory; each mutant
replaces one exact piece of text in one file (the tool stops with an error if that text is not
found exactly once: code moved, update the list), runs the tests named for it with the scratch
``src`` first on PYTHONPATH and APOLLO_DESCENT_NOJIT=1 (the flight software as plain Python: the
same code, bit-identical results, no numba compile per mutant; a whole descent takes about 1 s),
and puts the file back. The unmutated copy is run first (baseline): a test that fails there would
make the check meaningless. Prints one line per mutant and ends with ``N mutants, K caught``; the
exit status is non-zero if any mutant survives, is caught only by other tests than the one named,
or cannot be applied.
"""

# ruff: noqa: E501  (the table of mutants holds exact lines of code)
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PKG = "src/apollo_descent/"


@dataclass(frozen=True)
class Mutant:
    id: str
    file: str  # relative to src/apollo_descent/
    old: str  # exact text, found exactly once
    new: str
    breaks: str  # what it breaks
    expect: tuple[str, ...]  # each must match (substring of) at least one failing test id
    run: tuple[str, ...] = ()  # ignored: the tests run are the expected ones (node ids without parameters)
    fast: bool = False

    def tests(self) -> list[str]:
        """pytest node ids to run: the expected tests, all their parameters."""
        return sorted({e.split("[")[0] for e in self.expect})


FLIGHT = "tests/test_flight.py"
CHECK = "tests/test_checklist.py"
GUID = "tests/test_guidance.py"
TERM = "tests/test_terminal.py"
THR = "tests/test_throttle.py"
PIN = "tests/test_constants_pinned.py"

M = Mutant
MUTANTS: tuple[Mutant, ...] = (
    # ---- the nine of issue 19 ---------------------------------------------------------------------
    M("G-LEAD-SIGN", "lgc/guidance.py", "TP = T + K.LEADTIME", "TP = T - K.LEADTIME",
      "LEADTIME sign flipped: the command is predicted for a time 2.2 s in the past (6.14)",
      (f"{GUID}::test_guidance_pass_equals_the_numpy_reference", f"{CHECK}::test_apollo11_targets_automatic_p66_with_rod_clicks"),
      (GUID, CHECK), fast=True),
    M("C-LEAD-0", "lgc/constants.py", "LEADTIME=2.2,  # s [R695]", "LEADTIME=0.0,  # s [R695]",
      "LEADTIME = 0 in the r695 set",
      (f"{PIN}::test_constant_matches_its_source[r695-LEADTIME]",
       f"{GUID}::test_guidance_pass_equals_the_numpy_reference", f"{CHECK}::test_apollo11_targets_automatic_p66_with_rod_clicks[r695]"),
      (PIN, GUID, CHECK)),
    M("C-GAINBRAK-0", "lgc/constants.py", "GAINBRAK=1.0,", "GAINBRAK=0.0,",
      "P63 frame gain K = 0: the braking guidance frame no longer nulls the crossrange jerk (6.22)",
      (f"{PIN}::test_constant_matches_its_source[r695-GAINBRAK]",
       f"{GUID}::test_guidance_pass_equals_the_numpy_reference[p63"),
      (PIN, GUID)),
    M("P66-FB-SIGN", "lgc/terminal.py", "AFCP_Z = -(VP[2] - VMOONP[2]) / K.TAUHZ",
      "AFCP_Z = +(VP[2] - VMOONP[2]) / K.TAUHZ",
      "P66 horizontal feedback sign flipped (downrange, 12.3): the LM accelerates away",
      (f"{TERM}::test_p66_first_pass_values", f"{FLIGHT}::test_lands_gently[r695]"), (TERM, FLIGHT), fast=True),
    M("P66-TAU-2X", "lgc/constants.py", 'TAUHZ=5.0,  # s [R695] "5 seconds', 'TAUHZ=10.0,  # s [R695] "5 seconds',
      "P66 horizontal time constant doubled",
      (f"{PIN}::test_constant_matches_its_source[r695-TAUHZ]", f"{TERM}::test_p66_first_pass_values",
       f"{CHECK}::test_apollo11_targets_automatic_p66_with_rod_clicks"), (PIN, TERM, CHECK)),
    M("ROD-TAU-2X", "lgc/constants.py", "TAUROD=1.5,", "TAUROD=3.0,",
      "P66 ROD time constant doubled",
      (f"{PIN}::test_constant_matches_its_source[r695-TAUROD]", f"{TERM}::test_rod_step_response_r695",
       f"{CHECK}::test_rod_click_step_response_in_flight"), (PIN, TERM, CHECK)),
    M("ROD-NOLAG", "lgc/terminal.py", "VXE = VP_X + ATOT_X * K.LAGROD", "VXE = VP_X",
      "no ROD lag compensation (13.2)",
      (f"{TERM}::test_rod_step_response_r695", f"{CHECK}::test_rod_click_step_response_in_flight"), (TERM, CHECK),
      fast=True),
    M("THR-NODFA", "lgc/throttle.py", "        FA = FP + dFApct_prev\n", "        FA = FP\n",
      "no dFA correction in THROT (18.3)",
      (f"{THR}::test_dead_beat_inside_permitted_region", f"{CHECK}::test_rod_click_step_response_in_flight"),
      fast=True),
    M("ROD-NODFA", "lgc/terminal.py", "ATOT_X = AFP_X + GP_X + (dFA / MASS) * CBP_XX", "ATOT_X = AFP_X + GP_X",
      "no dFA correction in the ROD channel (13.1)",
      (f"{TERM}::test_rod_step_response_r695", f"{TERM}::test_rod_code_form_identity_worked_case"), (TERM,)),
    M("C-FSAT-93", "lgc/constants.py", "FSAT=99.0,", "FSAT=93.0,",
      "DECA saturation at 93 % (the scenario's true DECA follows FSAT): the stop at 93.03 % is never"
      " reached, the engine sits in the forbidden band",
      (f"{PIN}::test_constant_matches_its_source[r695-FSAT]", f"{THR}::test_unwind_pulses_r695",
       f"{FLIGHT}::test_braking_phase_typical_values[r695]")),
    M("THR-UNWIND", "lgc/throttle.py", "FCAUG = FA - K.FSAT", "FCAUG = FA - K.FMAX",
      "policy 3 unwinds to the mechanical stop instead of the DECA saturation (18.7): thrust 6-10 % high",
      (f"{THR}::test_unwind_pulses_r695", f"{CHECK}::test_throttle_recovery_lands_on_the_command")),
    M("C-PRECROOT-16X", "lgc/constants.py", "PRECROOT=1.0 / 128.0,", "PRECROOT=16.0 / 128.0,",
      "Newton tolerance on T 16x looser (6.13)",
      (f"{PIN}::test_constant_matches_its_source[r695-PRECROOT]",
       f"{GUID}::test_guidance_pass_equals_the_numpy_reference"), (PIN, GUID)),
    M("G-NEWTON-TOL", "lgc/guidance.py", "tol = PRECROOT * abs(T)\n    n = 0\n    while n < MAXROOTITER:\n"
      "        n += 1\n        # (6.12)", "tol = 16.0 * PRECROOT * abs(T)\n    n = 0\n    while n < MAXROOTITER:\n"
      "        n += 1\n        # (6.12)",
      "Newton tolerance 16x looser inside solve_T",
      (f"{GUID}::test_solve_T_is_the_lgc_newton_iteration",), (GUID,)),
    # ---- each term of the guidance equation (Eq 11), Eq 12, the frame and the pass -----------------
    M("G-EQ11-R", "lgc/guidance.py", "c_r = (3.0 * r * r - 2.0 * r) * 12.0 / (T * T)",
      "c_r = (3.0 * r * r - 2.0 * r) * 11.0 / (T * T)", "position gain 11 instead of 12 (Eq 11)",
      (f"{GUID}::test_eq11_with_no_lead_is_eq7",), (GUID,), fast=True),
    M("G-EQ11-VT", "lgc/guidance.py", "c_vt = (4.0 * r * r - 3.0 * r) * 6.0 / T",
      "c_vt = (4.0 * r * r - 2.0 * r) * 6.0 / T", "target-velocity term of Eq 11 wrong with a lead",
      (f"{GUID}::test_eq11_is_the_quartic_acceleration_at_TP",), (GUID,)),
    M("G-EQ11-V", "lgc/guidance.py", "c_v = (2.0 * r * r - r) * 6.0 / T", "c_v = -(2.0 * r * r - r) * 6.0 / T",
      "current-velocity term of Eq 11 with the wrong sign",
      (f"{GUID}::test_guidance_pass_with_no_lead_commands_eq7",), (GUID,)),
    M("G-EQ11-A", "lgc/guidance.py", "c_a = 6.0 * r * r - 6.0 * r + 1.0", "c_a = 6.0 * r * r - 6.0 * r - 1.0",
      "target-acceleration term of Eq 11 with the wrong sign",
      (f"{GUID}::test_eq11_at_the_target_point_commands_ATG",), (GUID,)),
    M("G-EQ12-V", "lgc/guidance.py", "(18.0 * VTGZ + 6.0 * VGZ) * T + 24.0", "(18.0 * VTGZ - 6.0 * VGZ) * T + 24.0",
      "Eq 12 jerk criterion: current velocity term sign",
      (f"{GUID}::test_eq12_is_the_z_row_of_eq9_and_fp_its_derivative",), (GUID,)),
    M("G-FRAME-4", "lgc/guidance.py", "D = axpy(-KGAIN * T / 4.0, VREL, sub(RP, LP))",
      "D = axpy(-KGAIN * T / 2.0, VREL, sub(RP, LP))", "frame erection with T/2 instead of T/4 (6.22)",
      (f"{GUID}::test_frame_with_K1_nulls_the_crossrange_target_jerk",), (GUID,)),
    M("G-GRAVITY", "lgc/guidance.py", "AFCP = sub(ACP, GP)", "AFCP = axpy(1.0, ACP, GP)",
      "gravity added instead of subtracted in the thrust command (6.17)",
      (f"{GUID}::test_thrust_command_properties", f"{GUID}::test_guidance_pass_equals_the_numpy_reference"),
      (GUID,)),
    M("G-SITE-ROT", "lgc/guidance.py", "return scale(r, unit(axpy(dt, cross(WMOONP, LP), LP)))",
      "return scale(r, unit(axpy(-dt, cross(WMOONP, LP), LP)))", "site moved against the Moon's rotation (6.1)",
      (f"{GUID}::test_site_moves_2_8_km_in_600_s_toward_minus_Z",), (GUID,)),
    M("G-VREL", "lgc/guidance.py", "VG = mxv(CGP, sub(VP, cross(WMOONP, RP)))",
      "VG = mxv(CGP, sub(VP, cross(RP, WMOONP)))", "surface velocity with the wrong sign (6.9)",
      (f"{GUID}::test_guidance_state_velocity_is_relative_to_the_surface",), (GUID,)),
    M("G-WINDOW", "lgc/guidance.py", "w = (PROJ - K.PROJMIN) / (K.PROJMAX - K.PROJMIN)",
      "w = (PROJ - K.PROJMAX) / (K.PROJMAX - K.PROJMIN)", "window mixture shifted by 10 deg (6.21)",
      (f"{GUID}::test_window_mixture_is_linear_in_cos_lpd",), (GUID,)),
    M("G-T-ADVANCE", "lgc/guidance.py", "    T = T + dt\n    tOLD = t\n", "    T = T - dt\n    tOLD = t\n",
      "the T estimate moved backwards between passes (6.10)",
      (f"{GUID}::test_guidance_pass_equals_the_numpy_reference",), (GUID,)),
    M("G-REDES-SWAP", "lgc/guidance.py", "up0 = u[0] + dAZ * YB[0] + dEL * w[0]", "up0 = u[0] + dEL * YB[0] + dAZ * w[0]",
      "azimuth and elevation clicks swapped in the X row (6.3)",
      (f"{GUID}::test_redesignation_worked_example",), (GUID,)),
    M("C-HIGHESTF", "lgc/constants.py", "HIGHESTF=43454.7,", "HIGHESTF=46706.0,",
      "horizontal limiting at rated instead of the maximum-thrust point",
      (f"{PIN}::test_constant_matches_its_source[r695-HIGHESTF]",
       f"{CHECK}::test_apollo11_targets_automatic_p66_with_rod_clicks")),
    M("C-TENDAPPR", "lgc/constants.py", "TENDAPPR=12.0,  # s: 2 - TAPF", "TENDAPPR=22.0,  # s: 2 - TAPF",
      "P64 ends 10 s early (phase-end constant)",
      (f"{PIN}::test_constant_matches_its_source[r695-TENDAPPR]", f"{CHECK}::test_phase_ends_at_the_pinned_T[r695]",
       f"{CHECK}::test_apollo11_targets_automatic_p66_with_rod_clicks[r695]"),
      (PIN, CHECK)),
    M("C-TENDBRAK", "lgc/constants.py", "TENDBRAK=62.0,  # s: 2 - TBRF", "TENDBRAK=72.0,  # s: 2 - TBRF",
      "P63 ends 10 s early (phase-end constant)",
      (f"{PIN}::test_constant_matches_its_source[r695-TENDBRAK]", f"{CHECK}::test_phase_ends_at_the_pinned_T"),
      (PIN, CHECK)),
    # ---- throttle -----------------------------------------------------------------------------------
    M("THR-HYST-LOW", "lgc/throttle.py", "if FC <= K.LOWCRIT:", "if FC <= K.HIGHCRIT:",
      "no hysteresis: recovery at 65 % instead of 57 % (18.7)",
      (f"{THR}::test_hysteresis_policies", f"{FLIGHT}::test_braking_phase_typical_values[r695]"), fast=True),
    M("THR-HYST-HIGH", "lgc/throttle.py", "if FC > K.HIGHCRIT:", "if FC > K.LOWCRIT:",
      "maximum thrust initiated above 57 % instead of 65 % (18.4)",
      (f"{THR}::test_hysteresis_policies",), (THR,)),
    M("THR-DELAY", "lgc/throttle.py", "FCOLD_new = FC\n", "FCOLD_new = FCOLD\n",
      "one-pass delay: the policy choice looks at the command of two passes ago (18.11)",
      (f"{THR}::test_hysteresis_sequence_from_throttle_up", f"{CHECK}::test_throttle_policy_sequence"),
      (THR, CHECK)),
    M("THR-LAG", "lgc/throttle.py", "abs(dFA) / (2.0 * throttle_rate_percent(K))",
      "abs(dFA) / throttle_rate_percent(K)", "LAG counts the whole slew instead of half (18.13)",
      (f"{THR}::test_dfa_worked_case",), (THR,)),
    # ---- attitude -----------------------------------------------------------------------------------
    M("ATT-RATE", "lgc/attitude.py", "dGZ = limit(dGZ, K.DAMAX)", "dGZ = limit(dGZ, 2.0 * K.DAMAX)",
      "middle-gimbal rate limit doubled (15.24)", ("tests/test_attitude.py::test_rate_limit_single_axes",),
      ("tests/test_attitude.py",)),
    M("ATT-FILTER", "lgc/attitude.py", "dY = limit(K.GAINFLTR * (UNAFRB[1] - UNFRB_Y), K.DUNFVLIM)",
      "dY = limit(K.GAINFLTR * (UNFRB_Y - UNAFRB[1]), K.DUNFVLIM)", "thrust-direction filter diverges (15.3)",
      ("tests/test_attitude.py::test_filter_gain_small_offset",), ("tests/test_attitude.py",)),
    # ---- navigation and the radar weights ---------------------------------------------------------------
    M("NAV-AVG-G", "lgc/navigation.py", "VP[0] + DV[0] + 0.5 * dt * (GP[0] + G1[0])", "VP[0] + DV[0] + dt * G1[0]",
      "average-G uses only the new gravity (vertical)", ("tests/test_navigation.py::test_average_g_coasting_matches_kepler",),
      ("tests/test_navigation.py",)),
    M("NAV-MASS", "lgc/navigation.py", "return MASS - MASS * norm(DV) / DPSVEX", "return MASS - MASS * norm(DV) / (1.02 * DPSVEX)",
      "mass update with a 2 % high exhaust velocity", ("tests/test_navigation.py::test_mass_update_rocket_equation",),
      ("tests/test_navigation.py",)),
    M("LR-WH", "lgc/navigation.py", "W = K.LRWH * (1.0 - HCALC / K.LRHMAX) if HCALC < K.LRHMAX else 0.0",
      "W = K.LRWH if HCALC < K.LRHMAX else 0.0", "altitude weight not reduced with altitude",
      ("tests/test_radar.py::test_altitude_weights_spec_typical_values",), ("tests/test_radar.py",), fast=True),
    M("LR-WV", "lgc/navigation.py", "return wv * (1.0 - abvel / K.LRVMAX)", "return wv * (1.0 - abvel / K.LRVF)",
      "velocity weight scaled by LRVF instead of LRVMAX", ("tests/test_radar.py::test_velocity_weights_spec_typical_values",),
      ("tests/test_radar.py",)),
    M("LR-WVFF", "lgc/navigation.py", "    if terminal:\n        return K.LRWVFF", "    if terminal:\n        return K.LRWVFZ",
      "P65/P66 velocity weight 0.2 instead of 0.1", ("tests/test_radar.py::test_velocity_weights_spec_typical_values",),
      ("tests/test_radar.py",)),
    M("LR-WV-SPEED", "lgc/navigation.py", "phase == 65 or phase == 66, use, norm(V[V_VN]), K)",
      "phase == 65 or phase == 66, use, norm(VREL_U), K)",
      "velocity weight on the surface-relative speed, not the inertial ABVEL of VELUPDAT",
      ("tests/test_servicer.py::test_velocity_update_compares_l099_with_v_u_and_l210_with_this_pass",),
      ("tests/test_servicer.py",)),
    M("LR-READ-TICK", "lgc/navigation.py", "        S[S_LRV_DT + j] = tau - m * h", "        S[S_LRV_DT + j] = 0.0",
      "velocity reads at the tick times (spacing tied to the substep), not the program's read times",
      ("tests/test_servicer.py::test_radar_read_times_are_the_programs_not_the_substeps",), ("tests/test_servicer.py",)),
    M("LR-READ-FORM", "lgc/navigation.py", "    if S[S_LRV_SAME] > 0.5:\n        VBp = mtxv(M[M_CBP_PIP]",
      "    if S[S_LRV_SAME] > 9.5:\n        VBp = mtxv(M[M_CBP_PIP]",
      "L210 reads compared with V_U of the L099 form",
      ("tests/test_servicer.py::test_velocity_update_compares_l099_with_v_u_and_l210_with_this_pass",),
      ("tests/test_servicer.py",)),
    M("LR-TEST", "lgc/navigation.py", "K.DELQFIX + HCALC / K.ALT_TEST_DIV", "K.DELQFIX + HCALC * K.ALT_TEST_DIV",
      "altitude reasonableness test never rejects", ("tests/test_radar.py::test_reasonableness_rejects_500m_spike_after_high_gate",),
      ("tests/test_radar.py",)),
    M("LR-BEAM-NAV", "lgc/navigation.py", "XI = math.radians(20.38)", "XI = math.radians(21.38)",
      "onboard altimeter beam 1 deg off (beam geometry)", ("tests/test_radar.py::test_beam_vectors_match_spec_table",),
      ("tests/test_radar.py",)),
    M("LR-BEAM-WORLD", "world/radar.py", "XI = math.radians(20.38)", "XI = math.radians(22.38)",
      "true altimeter beam 2 deg off what the LGC believes: a slant-range bias of its own making",
      (f"{CHECK}::test_radar_altitude_is_unbiased",)),
    M("LR-CONV", "world/radar.py", "(D[0] + D[2]) / 2.0", "(D[0] + D[1]) / 2.0",
      "velocity converter mixes the wrong beams (article Eq 1)",
      ("tests/test_radar.py::test_converter_recovers_antenna_velocity",), ("tests/test_radar.py",)),
    M("LR-COUNT-X", "world/radar.py", "(VEL_BIAS_COUNT - math.floor(V_A[0] / LSB_X + 0.5)",
      "(VEL_BIAS_COUNT + math.floor(V_A[0] / LSB_X + 0.5)", "X velocity count not reversed",
      ("tests/test_radar.py::test_counts_and_signed_scales",), ("tests/test_radar.py",)),
    # ---- the world ---------------------------------------------------------------------------------------
    M("LGC-GRAVITY", "lgc/ignition.py", "return scale(-MU / (r * r * r), RP)", "return scale(-1.003 * MU / (r * r * r), RP)",
      "the LGC's gravity (MUNGRAV) 0.3 % stronger than the Moon's: navigation and guidance",
      ("tests/test_ignition.py::test_gravity_is_point_mass", f"{CHECK}::test_inertial_navigation_alone_does_not_drift")),
    M("W-MU", "units.py", "MU_MOON = 4.902778e12", "MU_MOON = 4.8e12",
      "lunar GM 2 % low (truth and onboard alike: the orbit and every flight change)",
      ("tests/test_constants_pinned.py::test_world_constants_match_their_sources",
       "tests/test_golden.py::test_flight_matches_its_golden_file[r695]")),
    M("W-FMAX", "world/engine.py", "        if Fcmd > P.FMAX_N:\n            Fcmd = P.FMAX_N\n", "",
      "no mechanical stop: the engine gives what the saturated DECA commands",
      (f"{FLIGHT}::test_braking_phase_typical_values",), (FLIGHT,)),
    M("W-DECA-RATE", "world/engine.py", "step = FRATE * h", "step = 0.5 * FRATE * h",
      "DECA issues pulses at half the rate", (f"{CHECK}::test_throttle_slew_rate_is_the_deca_rate",)),
    M("W-PIPA", "world/imu.py", "return math.floor(x / quantum + 0.5) * quantum", "return math.floor(x / quantum) * quantum",
      "PIPA pulses truncated instead of rounded (a 0.5 cm/s bias per read)",
      (f"{CHECK}::test_inertial_navigation_alone_does_not_drift",), fast=True),
    # ---- ground targeting and campaigns -------------------------------------------------------------------
    M("GR-APPR-TIF", "ground/targeting_approach.py", "    TIF = TAPI - TAPF\n\n", "    TIF = TAPI + TAPF\n\n",
      "approach targeting with the wrong initial time (21.1)",
      ("tests/test_targeting_approach.py::test_constraints_met",), ("tests/test_targeting_approach.py",)),
    M("GR-BRK-GRAV", "ground/targeting.py", "XBRFG[2] = b.FBRF / MBRF * UNFBRFG - np.array([GM, 0.0, 0.0])",
      "XBRFG[2] = b.FBRF / MBRF * UNFBRFG + np.array([GM, 0.0, 0.0])",
      "braking design with gravity added (22.3)", ("tests/test_checklist.py::test_braking_design_terminal_state",),
      (CHECK,)),
    M("CAMP-SEED-DRAW", "campaign/runner.py", "draw_ss = np.random.SeedSequence(master_seed, spawn_key=(run_id, 0))",
      "draw_ss = np.random.SeedSequence(master_seed, spawn_key=(0, 0))", "every run draws the same inputs",
      ("tests/test_checklist.py::test_runs_draw_distinct_reproducible_inputs",), (CHECK,), fast=True),
    M("CAMP-SEED-NOISE", "campaign/runner.py", "spawn_key=(run_id, 1)).generate_state", "spawn_key=(run_id, 0)).generate_state",
      "the flight-noise stream is the input-drawing stream",
      ("tests/test_checklist.py::test_runs_draw_distinct_reproducible_inputs",), (CHECK,)),
    M("CAMP-SIGMA", "campaign/dispersions.py", "return float(p.get(\"mean\", nominal) + p[\"sigma\"] * rng.standard_normal())",
      "return float(p.get(\"mean\", nominal) + 2.0 * p[\"sigma\"] * rng.standard_normal())",
      "normal dispersions drawn with twice the sigma",
      ("tests/test_checklist.py::test_dispersion_draws_have_the_stated_statistics",), (CHECK,)),
    M("CAMP-UNIFORM", "campaign/dispersions.py", "return float(p[\"low\"] + (p[\"high\"] - p[\"low\"]) * rng.random())",
      "return float(p[\"low\"] + (p[\"high\"] - p[\"low\"]) * rng.random() ** 2)",
      "uniform dispersions skewed toward the low bound",
      ("tests/test_checklist.py::test_dispersion_draws_have_the_stated_statistics",), (CHECK,)),
)


def failing_tests(junit: Path) -> set[str]:
    """Node ids (tests/test_x.py::name[param]) of the failed or errored tests in a JUnit XML report."""
    if not junit.exists():
        return set()
    out = set()
    for tc in ET.parse(junit).getroot().iter("testcase"):
        if tc.find("failure") is not None or tc.find("error") is not None:
            cls = tc.get("classname", "")
            path = cls.replace(".", "/") + ".py"
            out.add(f"{path}::{tc.get('name')}")
    return out


def run_tests(scratch: Path, tests, junit: Path, timeout: float) -> tuple[int, set[str], str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(scratch / "src")
    env["APOLLO_DESCENT_NOJIT"] = "1"
    env["PYTHONWARNINGS"] = "ignore"
    env.pop("NUMBA_CACHE_DIR", None)
    if junit.exists():
        junit.unlink()
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--tb=line", "-o", "addopts=", "--hypothesis-seed=0",
           f"--junitxml={junit}", *sorted(set(tests))]
    try:
        p = subprocess.run(cmd, cwd=scratch, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return -1, set(), "timeout"
    return p.returncode, failing_tests(junit), p.stdout[-2000:] + p.stderr[-2000:]


def make_scratch() -> Path:
    d = Path(tempfile.mkdtemp(prefix="apollo-mutants-"))
    ign = shutil.ignore_patterns("__pycache__", "*.pyc", ".hypothesis", "*.nbi", "*.nbc", "*.egg-info")
    for sub in ("src", "tests", "tools"):
        shutil.copytree(ROOT / sub, d / sub, ignore=ign)
    shutil.copy2(ROOT / "pyproject.toml", d / "pyproject.toml")
    # hypothesis: report the first failing example without shrinking it (a caught mutant needs no
    # minimal example, and shrinking takes minutes); appended to any conftest the tests have
    with open(d / "tests" / "conftest.py", "a") as f:
        f.write("\n\nfrom hypothesis import Phase as _Phase, settings as _settings\n"
                "_settings.register_profile('mutants', phases=[_Phase.explicit, _Phase.reuse, _Phase.generate])\n"
                "_settings.load_profile('mutants')\n")
    return d


def check_applicable(m: Mutant) -> str | None:
    p = ROOT / PKG / m.file
    if not p.exists():
        return f"{m.file} does not exist"
    n = p.read_text().count(m.old)
    if n != 1:
        return f"old text found {n} times in {m.file} (must be exactly once): {m.old!r}"
    for node in m.tests():
        path, _, func = node.partition("::")
        tf = ROOT / path
        if not tf.exists() or f"def {func}(" not in tf.read_text():
            return f"expected test {node} does not exist"
    return None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="mutation check of the apollo-descent tests")
    ap.add_argument("--fast", action="store_true", help="only the CI subset")
    ap.add_argument("--only", help="comma-separated mutant ids")
    ap.add_argument("--list", action="store_true", help="print the list and exit")
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds per test run (default 600)")
    ap.add_argument("--keep", action="store_true", help="keep the scratch directory")
    a = ap.parse_args(argv)
    ids = [m.id for m in MUTANTS]
    assert len(set(ids)) == len(ids), "duplicate mutant ids"
    sel = [m for m in MUTANTS if (not a.fast or m.fast)]
    if a.only:
        want = [s.strip() for s in a.only.split(",") if s.strip()]
        bad = [w for w in want if w not in ids]
        if bad:
            print(f"mutants: unknown mutant {bad[0]!r}; allowed: {', '.join(ids)}", file=sys.stderr)
            return 2
        sel = [m for m in MUTANTS if m.id in want]
    if a.list:
        for m in sel:
            print(f"{m.id:16s} {m.file:30s} {m.breaks}\n{'':16s} expected: {', '.join(m.expect)}")
        print(f"{len(sel)} mutants")
        return 0
    problems = [(m, check_applicable(m)) for m in sel]
    problems = [(m, e) for m, e in problems if e]
    for m, e in problems:
        print(f"NOT APPLICABLE {m.id}: {e}")
    t0 = time.time()
    scratch = make_scratch()
    junit = scratch / "junit.xml"
    try:
        # baseline: every test that a selected mutant runs must pass on the unmutated copy
        runnable = [m for m in sel if not any(m is p for p, _ in problems)]
        all_tests = sorted({t for m in runnable for t in m.tests()})
        rc, failed, out = run_tests(scratch, all_tests, junit, a.timeout)
        if rc != 0:
            print(f"baseline FAILED ({len(failed)} failing tests): {sorted(failed)[:5]}\n{out}")
            return 1
        print(f"baseline: {len(all_tests)} tests pass unmutated ({time.time() - t0:.0f} s)", flush=True)
        caught = 0
        for m in runnable:
            t1 = time.time()
            target = scratch / PKG / m.file
            original = target.read_text()
            target.write_text(original.replace(m.old, m.new, 1))
            try:
                rc, failed, out = run_tests(scratch, m.tests(), junit, a.timeout)
            finally:
                target.write_text(original)
            missing = [e for e in m.expect if not any(e in f for f in failed)]
            if rc == -1:
                verdict = "SURVIVED (timeout)"
            elif not failed and rc == 0:
                verdict = "SURVIVED"
            elif missing:
                verdict = f"WRONG REASON (expected failures missing: {', '.join(missing)})"
            else:
                verdict = "caught"
                caught += 1
            dt = time.time() - t1
            print(f"{m.id:16s} {verdict:8s} {len(failed):3d} failing {dt:4.0f} s  {m.breaks}", flush=True)
            if verdict != "caught":
                print(f"    failing: {sorted(failed)[:8]}")
                if not failed:
                    print("    " + out[-600:].replace("\n", "\n    "))
        n = len(sel)
        print(f"{n} mutants, {caught} caught ({time.time() - t0:.0f} s)")
        return 0 if caught == n else 1
    finally:
        if a.keep:
            print(f"scratch kept: {scratch}")
        else:
            shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
