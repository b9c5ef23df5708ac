#!/usr/bin/env python3
"""Tests of bench/side_by_side.py against its definitions (ctest: side_by_side_helper)."""
import math
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import side_by_side as sbs  # noqa: E402


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]


def matmul3(A, B):
    return [[sum(A[r][k] * B[k][c] for k in range(3)) for c in range(3)] for r in range(3)]


def rot_from_quat(q):
    x, y, z, w = q
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


def t_bs_yaml(R, t):
    rows = [R[r] + [t[r]] for r in range(3)] + [[0.0, 0.0, 0.0, 1.0]]
    flat = ", ".join(repr(v) for row in rows for v in row)
    return "T_BS:\n  cols: 4\n  rows: 4\n  data: [%s]\n" % flat


CAM = ("%%YAML:1.0\nsensor_type: camera # a comment\n%s"
       "rate_hz: 20\nresolution: [752, 480]\ncamera_model: pinhole\n"
       "intrinsics: [458.6, 457.3, 367.2, 248.4] #fu, fv, cu, cv\n"
       "distortion_model: radial-tangential\n"
       "distortion_coefficients: [-0.28, 0.07, 0.0002, 1.8e-05]\n")
IMU = ("%%YAML:1.0\nsensor_type: imu\n%srate_hz: 200\n"
       "gyroscope_noise_density: 1.6968e-04     # [ rad / s / sqrt(Hz) ]\n"
       "gyroscope_random_walk: 1.9393e-05\naccelerometer_noise_density: 2.0000e-3\n"
       "accelerometer_random_walk: 3.0000e-3\n")


class CalibTest(unittest.TestCase):
    def test_quaternion_reproduces_the_rotation(self):
        for R in (rot_z(0.3), rot_x(2.9), matmul3(rot_z(3.1), rot_x(-3.0)), rot_z(math.pi)):
            q = sbs.quat_from_rot(R)
            self.assertGreaterEqual(q[3], 0.0)
            back = rot_from_quat(q)
            for r in range(3):
                for c in range(3):
                    self.assertAlmostEqual(back[r][c], R[r][c], places=12)

    def test_t_imu_cam_is_inverse_imu_times_camera(self):
        R_bi, t_bi = rot_z(0.5), [0.1, -0.2, 0.3]  # imu0 T_BS (not the identity)
        R_bc, t_bc = matmul3(rot_z(1.2), rot_x(0.4)), [0.02, 0.05, -0.01]
        with tempfile.TemporaryDirectory() as d:
            for sub, text in (("imu0", IMU % t_bs_yaml(R_bi, t_bi)),
                              ("cam0", CAM % t_bs_yaml(R_bc, t_bc)),
                              ("cam1", CAM % t_bs_yaml(R_bi, t_bi))):
                os.makedirs(os.path.join(d, "mav0", sub))
                with open(os.path.join(d, "mav0", sub, "sensor.yaml"), "w") as f:
                    f.write(text)
            c = sbs.make_calib(d)["value0"]
        # Expected: R_ic = R_bi^T R_bc, t_ic = R_bi^T (t_bc - t_bi).
        Rt = [[R_bi[c][r] for c in range(3)] for r in range(3)]
        R_ic = matmul3(Rt, R_bc)
        t_ic = [sum(Rt[r][k] * (t_bc[k] - t_bi[k]) for k in range(3)) for r in range(3)]
        p = c["T_imu_cam"][0]
        for got, want in zip((p["px"], p["py"], p["pz"]), t_ic):
            self.assertAlmostEqual(got, want, places=12)
        back = rot_from_quat([p["qx"], p["qy"], p["qz"], p["qw"]])
        for r in range(3):
            for k in range(3):
                self.assertAlmostEqual(back[r][k], R_ic[r][k], places=12)
        p1 = c["T_imu_cam"][1]  # camera at the IMU's pose: identity
        self.assertAlmostEqual(p1["qw"], 1.0, places=12)
        self.assertAlmostEqual(abs(p1["px"]) + abs(p1["py"]) + abs(p1["pz"]), 0.0, places=12)
        i = c["intrinsics"][0]
        self.assertEqual(i["camera_type"], "pinhole-radtan8")
        self.assertEqual([i["intrinsics"][k] for k in ("fx", "cy", "k1", "p2", "k5", "rpmax")],
                         [458.6, 248.4, -0.28, 1.8e-05, 0.0, -1.0])
        self.assertEqual(c["resolution"], [[752, 480], [752, 480]])
        self.assertEqual(c["imu_update_rate"], 200.0)
        self.assertEqual(c["gyro_noise_std"], [1.6968e-04] * 3)
        self.assertEqual(c["accel_noise_std"], [2.0e-3] * 3)
        self.assertEqual(c["gyro_bias_std"], [1.9393e-05] * 3)
        self.assertEqual(c["accel_bias_std"], [3.0e-3] * 3)


TIME_V = """\tCommand being timed: "gvio run"
\tUser time (seconds): 1.50
\tSystem time (seconds): 0.25
\tElapsed (wall clock) time (h:mm:ss or m:ss): 1:02.50
\tMaximum resident set size (kbytes): 204800
%s\tExit status: 0
"""
LIMITS = {"timeout_s": 60, "min_poses": 0.5, "max_ate_m": 10.0}


class RunTest(unittest.TestCase):
    def parse(self, extra=""):
        with tempfile.NamedTemporaryFile("w", suffix=".txt", delete=False) as f:
            f.write(TIME_V % extra)
        try:
            return sbs.parse_time_v(f.name)
        finally:
            os.unlink(f.name)

    def test_time_v_fields(self):
        t = self.parse()
        self.assertAlmostEqual(t["wall_s"], 62.5)
        self.assertAlmostEqual(t["cpu_s"], 1.75)
        self.assertAlmostEqual(t["peak_mib"], 200.0)
        self.assertEqual(t["signal"], 0)
        self.assertEqual(self.parse("\tCommand terminated by signal 6\n")["signal"], 6)

    def test_failure_reasons_in_order(self):
        t, sig6 = self.parse(), self.parse("\tCommand terminated by signal 6\n")
        reason = lambda rc, tv, poses, ate, err="": sbs.failure_reason(rc, tv, poses, 100, ate, err, LIMITS)
        self.assertEqual(reason(0, t, 100, 0.05), "")
        self.assertEqual(reason(124, t, 0, None), "timeout 60s")
        self.assertEqual(reason(137, t, 0, None), "timeout 60s")
        self.assertEqual(reason(134, sig6, 10, None), "abort (SIGABRT)")
        self.assertEqual(reason(3, t, 85, 0.02), "exit 3")
        self.assertEqual(reason(0, t, 0, None), "no trajectory")
        self.assertEqual(reason(0, t, 49, 0.02), "49 of 100 poses")
        self.assertEqual(reason(0, t, 50, 0.02), "")
        self.assertEqual(reason(0, t, 100, None, "too few matches"), "eval: too few matches")
        self.assertEqual(reason(0, t, 100, 10.5), "ATE 10.5 m > 10")
        self.assertEqual(reason(0, t, 100, 10.0), "")


def rec(system, rnd, wall, ate, reason=""):
    return {"sequence": "s", "system": system, "round": rnd, "frames": 100, "wall_s": wall,
            "ms_per_frame": wall * 10.0, "cpu_s": wall, "peak_mib": 100.0 + rnd,
            "ate_m": ate, "status": "FAIL" if reason else "ok", "reason": reason}


class TableTest(unittest.TestCase):
    def test_medians_over_successful_rounds_and_failure_cells(self):
        rows = sbs.group_rows([
            rec("gvio default", 1, 2.0, 0.03), rec("basalt", 1, 1.0, 0.02),
            rec("gvio default", 2, 3.0, 0.01), rec("basalt", 2, 9.0, None, "abort (SIGABRT)"),
            rec("gvio default", 3, 1.0, 0.02), rec("basalt", 3, 1.2, 0.04),
            rec("gvio klt", 1, 1.0, 0.5, "exit 3"), rec("gvio klt", 2, 1.0, 0.7, "exit 3")])
        g, b, k = rows
        self.assertEqual((g["system"], b["system"], k["system"]), ("gvio default", "basalt", "gvio klt"))
        self.assertEqual((g["wall_s"], g["ms_per_frame"], g["peak_mib"], g["ate"]), (2.0, 20.0, 102.0, "0.0200"))
        self.assertEqual(b["ok"], 2)
        self.assertAlmostEqual(b["wall_s"], 1.1)  # the aborted round is left out of the medians
        self.assertEqual(b["ate"], "0.0300, 1/3 FAIL (abort (SIGABRT))")
        self.assertEqual(k["ate"], "FAIL (exit 3; ATE 0.5000, exit 3; ATE 0.7000)")
        self.assertEqual(k["wall_s"], 1.0)  # none succeeded: medians over the rounds that ran
        md = sbs.markdown_table(rows)
        self.assertIn("| s | basalt | 100 | 2/3 | 1.100 | 11.0 | 1.100 | 102.0 |", md)


if __name__ == "__main__":
    unittest.main()
