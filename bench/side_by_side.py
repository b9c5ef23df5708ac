#!/usr/bin/env python3
"""Helper of bench/side_by_side.sh (standard library only).

  side_by_side.py calib DATASET OUT.json   BASALT calibration JSON from mav0/*/sensor.yaml
  side_by_side.py summarize OUT_DIR        OUT_DIR/runs.tsv -> runs.csv, table.csv, table.md

Calibration: T_imu_cam = inverse(T_BS of imu0) * T_BS of the camera; a pinhole camera with
radial-tangential distortion becomes BASALT's pinhole-radtan8 (k1 k2 p1 p2, k3..k6 = 0,
rpmax -1: BASALT computes it), equidistant becomes kb4, double-sphere ds. IMU: BASALT's
*_noise_std are continuous-time noise densities and *_bias_std random walks, which is what
imu0/sensor.yaml holds.
"""
import csv
import json
import math
import os
import re
import statistics
import sys


def fail(msg):
    sys.stderr.write("side_by_side.py: error: %s\n" % msg)
    sys.exit(2)


# ---------------------------------------------------------------- calibration


def read_yaml_fields(path):
    """The EuRoC sensor.yaml subset we need: 'key: scalar' and 'key: [list]' (lists may span
    lines), plus T_BS's data list. Comments (#...) are dropped."""
    try:
        with open(path) as f:
            text = "\n".join(line.split("#", 1)[0] for line in f)
    except OSError as e:
        fail("%s: %s" % (path, e.strerror))
    out = {}
    m = re.search(r"T_BS:.*?data:\s*\[(.*?)\]", text, re.S)
    if m:
        out["T_BS"] = [float(v) for v in m.group(1).split(",") if v.strip()]
    for m in re.finditer(r"^(\w+):[ \t]*\[(.*?)\]", text, re.S | re.M):
        out.setdefault(m.group(1), [float(v) for v in m.group(2).split(",") if v.strip()])
    for m in re.finditer(r"^(\w+):[ \t]*([^\s\[][^\n]*)$", text, re.M):
        out.setdefault(m.group(1), m.group(2).strip())
    return out


def need(fields, key, path, count=None):
    if key not in fields:
        fail("%s: missing field '%s'" % (path, key))
    v = fields[key]
    if count is not None and (not isinstance(v, list) or len(v) != count):
        fail("%s: field '%s' must be a list of %d numbers" % (path, key, count))
    return v


def need_float(fields, key, path):
    try:
        return float(need(fields, key, path))
    except (TypeError, ValueError):
        fail("%s: field '%s' is not a number" % (path, key))


def mat_from_rows(v):
    return [v[0:4], v[4:8], v[8:12], v[12:16]]


def mat_inverse_rigid(T):
    R = [[T[c][r] for c in range(3)] for r in range(3)]  # transpose
    t = [-sum(R[r][k] * T[k][3] for k in range(3)) for r in range(3)]
    return [R[0] + [t[0]], R[1] + [t[1]], R[2] + [t[2]], [0.0, 0.0, 0.0, 1.0]]


def mat_mul(A, B):
    return [[sum(A[r][k] * B[k][c] for k in range(4)) for c in range(4)] for r in range(4)]


def quat_from_rot(R):
    """(qx, qy, qz, qw) of a rotation matrix, qw >= 0 (Shepperd's method)."""
    tr = R[0][0] + R[1][1] + R[2][2]
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = [(R[2][1] - R[1][2]) / s, (R[0][2] - R[2][0]) / s, (R[1][0] - R[0][1]) / s, s / 4]
    elif R[0][0] > R[1][1] and R[0][0] > R[2][2]:
        s = 2.0 * math.sqrt(1.0 + R[0][0] - R[1][1] - R[2][2])
        q = [s / 4, (R[0][1] + R[1][0]) / s, (R[0][2] + R[2][0]) / s, (R[2][1] - R[1][2]) / s]
    elif R[1][1] > R[2][2]:
        s = 2.0 * math.sqrt(1.0 + R[1][1] - R[0][0] - R[2][2])
        q = [(R[0][1] + R[1][0]) / s, s / 4, (R[1][2] + R[2][1]) / s, (R[0][2] - R[2][0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + R[2][2] - R[0][0] - R[1][1])
        q = [(R[0][2] + R[2][0]) / s, (R[1][2] + R[2][1]) / s, s / 4, (R[1][0] - R[0][1]) / s]
    n = math.sqrt(sum(c * c for c in q))
    q = [c / n for c in q]
    return [-c for c in q] if q[3] < 0 else q


def camera_intrinsics(f, path):
    p = need(f, "intrinsics", path)
    model = f.get("camera_model", "pinhole")
    dist = f.get("distortion_model", "none")
    d = f.get("distortion_coefficients", [])
    if not isinstance(p, list) or not isinstance(d, list):
        fail("%s: intrinsics and distortion_coefficients must be lists" % path)
    names = ["fx", "fy", "cx", "cy"]
    if model == "pinhole" and dist in ("radial-tangential", "radtan", "none"):
        if len(p) != 4 or len(d) not in (0, 4):
            fail("%s: pinhole radial-tangential needs 4 intrinsics and 4 coefficients" % path)
        d = d or [0.0] * 4
        intr = dict(zip(names + ["k1", "k2", "p1", "p2"], p + d))
        intr.update({"k3": 0.0, "k4": 0.0, "k5": 0.0, "k6": 0.0, "rpmax": -1.0})
        return {"camera_type": "pinhole-radtan8", "intrinsics": intr}
    if model == "pinhole" and dist == "equidistant" and len(p) == 4 and len(d) == 4:
        return {"camera_type": "kb4", "intrinsics": dict(zip(names + ["k1", "k2", "k3", "k4"], p + d))}
    if model == "double-sphere" and len(p) == 4 and len(d) == 2:
        return {"camera_type": "ds", "intrinsics": dict(zip(names + ["xi", "alpha"], p + d))}
    fail("%s: camera_model '%s' with distortion_model '%s' is not supported" % (path, model, dist))


def make_calib(dataset):
    mav0 = os.path.join(dataset, "mav0")
    ipath = os.path.join(mav0, "imu0", "sensor.yaml")
    imu = read_yaml_fields(ipath)
    T_b_i = mat_from_rows(need(imu, "T_BS", ipath, 16))
    T_i_b = mat_inverse_rigid(T_b_i)
    poses, intrinsics, resolution = [], [], []
    for cam in ("cam0", "cam1"):
        cpath = os.path.join(mav0, cam, "sensor.yaml")
        c = read_yaml_fields(cpath)
        T = mat_mul(T_i_b, mat_from_rows(need(c, "T_BS", cpath, 16)))
        q = quat_from_rot([row[:3] for row in T[:3]])
        poses.append(dict(zip(["px", "py", "pz", "qx", "qy", "qz", "qw"], [T[0][3], T[1][3], T[2][3]] + q)))
        intrinsics.append(camera_intrinsics(c, cpath))
        resolution.append([int(v) for v in need(c, "resolution", cpath, 2)])
    g = need_float(imu, "gyroscope_noise_density", ipath)
    a = need_float(imu, "accelerometer_noise_density", ipath)
    gw = need_float(imu, "gyroscope_random_walk", ipath)
    aw = need_float(imu, "accelerometer_random_walk", ipath)
    return {"value0": {
        "T_imu_cam": poses, "intrinsics": intrinsics, "resolution": resolution,
        "calib_accel_bias": [0.0] * 9, "calib_gyro_bias": [0.0] * 12,
        "imu_update_rate": need_float(imu, "rate_hz", ipath),
        "accel_noise_std": [a] * 3, "gyro_noise_std": [g] * 3,
        "accel_bias_std": [aw] * 3, "gyro_bias_std": [gw] * 3,
        "cam_time_offset_ns": 0, "vignette": []}}


# ---------------------------------------------------------------- one run


def parse_time_v(path):
    """Wall s, CPU s (user + system), peak RSS MiB, signal (0: none) of `/usr/bin/time -v`."""
    r = {"wall_s": None, "cpu_s": None, "peak_mib": None, "signal": 0}
    try:
        with open(path) as f:
            text = f.read()
    except OSError:
        return r
    m = re.search(r"Elapsed \(wall clock\) time.*\):\s*([\d:.]+)", text)
    if m:
        wall = 0.0
        for part in m.group(1).split(":"):
            wall = wall * 60 + float(part)
        r["wall_s"] = wall
    u = re.search(r"User time \(seconds\):\s*([\d.]+)", text)
    s = re.search(r"System time \(seconds\):\s*([\d.]+)", text)
    if u and s:
        r["cpu_s"] = float(u.group(1)) + float(s.group(1))
    m = re.search(r"Maximum resident set size \(kbytes\):\s*(\d+)", text)
    if m:
        r["peak_mib"] = int(m.group(1)) / 1024.0
    m = re.search(r"Command terminated by signal (\d+)", text)
    if m:
        r["signal"] = int(m.group(1))
    return r


SIGNAL_NAMES = {6: "abort (SIGABRT)", 9: "killed (SIGKILL)", 11: "crash (SIGSEGV)",
                8: "crash (SIGFPE)", 7: "crash (SIGBUS)", 4: "crash (SIGILL)", 15: "SIGTERM"}


def count_poses(path):
    try:
        with open(path) as f:
            return sum(1 for line in f if line.strip() and not line.startswith("#"))
    except OSError:
        return 0


def failure_reason(rc, t, poses, frames, ate, eval_err, limits):
    """The first failure of one run, '' when it succeeded."""
    if rc in (124, 137) and not t["signal"]:  # timeout's status (137: after its SIGKILL)
        return "timeout %gs" % limits["timeout_s"]
    if t["signal"]:
        return SIGNAL_NAMES.get(t["signal"], "signal %d" % t["signal"])
    if rc != 0:
        return "exit %d" % rc
    if poses == 0:
        return "no trajectory"
    if poses < limits["min_poses"] * frames:
        return "%d of %d poses" % (poses, frames)
    if ate is None:
        return "eval: " + (eval_err or "failed")
    if not math.isfinite(ate) or ate > limits["max_ate_m"]:
        return "ATE %.3g m > %g" % (ate, limits["max_ate_m"])
    return ""


def read_eval(path):
    try:
        with open(path) as f:
            return float(json.load(f)["ate_rmse_m"]), ""
    except (OSError, ValueError, KeyError):
        pass
    err = ""
    try:
        with open(os.path.splitext(path)[0] + ".log") as f:
            lines = [l.strip() for l in f if "error" in l]
            err = lines[-1].split("error:", 1)[-1].strip() if lines else ""
    except OSError:
        pass
    return None, err


def evaluate_run(row, limits):
    """row: the runs.tsv fields. Returns the runs.csv record of one run."""
    seq, system, rnd, rundir, frames, rc, traj = row
    frames, rc = int(frames), int(rc)
    t = parse_time_v(os.path.join(rundir, "time.txt"))
    poses = count_poses(traj)
    ate, eval_err = read_eval(os.path.join(rundir, "eval.json"))
    reason = failure_reason(rc, t, poses, frames, ate, eval_err, limits)
    ms = t["wall_s"] * 1000.0 / frames if t["wall_s"] is not None and frames else None
    return {"sequence": seq, "system": system, "round": int(rnd), "frames": frames,
            "poses": poses, "exit": rc, "wall_s": t["wall_s"], "ms_per_frame": ms,
            "cpu_s": t["cpu_s"], "peak_mib": t["peak_mib"], "ate_m": ate,
            "status": "FAIL" if reason else "ok", "reason": reason, "dir": rundir}


# ---------------------------------------------------------------- table


def median_of(runs, key):
    vals = [r[key] for r in runs if r[key] is not None]
    return statistics.median(vals) if vals else None


def fmt(v, digits):
    return "-" if v is None else "%.*f" % (digits, v)


def ate_cell(runs):
    ok = [r for r in runs if r["status"] == "ok"]
    bad = [r for r in runs if r["status"] != "ok"]
    reasons = []
    for r in bad:
        text = r["reason"] + ("; ATE %.4f" % r["ate_m"] if r["ate_m"] is not None else "")
        if text not in reasons:
            reasons.append(text)
    if not bad:
        return "%.4f" % median_of(ok, "ate_m")
    if not ok:
        return "FAIL (%s)" % ", ".join(reasons)
    return "%.4f, %d/%d FAIL (%s)" % (median_of(ok, "ate_m"), len(bad), len(runs), ", ".join(reasons))


def group_rows(records):
    order, groups = [], {}
    for r in records:
        key = (r["sequence"], r["system"])
        if key not in groups:
            order.append(key)
            groups[key] = []
        groups[key].append(r)
    rows = []
    for key in order:
        runs = groups[key]
        ok = [r for r in runs if r["status"] == "ok"]
        timed = ok or [r for r in runs if r["reason"] and not r["reason"].startswith("timeout")] or runs
        rows.append({"sequence": key[0], "system": key[1], "frames": runs[0]["frames"],
                     "rounds": len(runs), "ok": len(ok),
                     "wall_s": median_of(timed, "wall_s"), "ms_per_frame": median_of(timed, "ms_per_frame"),
                     "cpu_s": median_of(timed, "cpu_s"), "peak_mib": median_of(timed, "peak_mib"),
                     "ate": ate_cell(runs)})
    return rows


def cell(v):
    if v is None:
        return ""
    return round(v, 6) if isinstance(v, float) else v


def write_csv(path, records, fields):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        for r in records:
            w.writerow({k: cell(r.get(k)) for k in fields})


def markdown_table(rows):
    head = ("| sequence | system/config | frames | ok/rounds | wall s | ms a frame | CPU s | "
            "peak MiB | ATE m |\n|---|---|---:|---:|---:|---:|---:|---:|---|\n")
    body = "".join(
        "| %s | %s | %d | %d/%d | %s | %s | %s | %s | %s |\n" % (
            r["sequence"], r["system"], r["frames"], r["ok"], r["rounds"], fmt(r["wall_s"], 3),
            fmt(r["ms_per_frame"], 1), fmt(r["cpu_s"], 3), fmt(r["peak_mib"], 1), r["ate"])
        for r in rows)
    return head + body


def summarize(out_dir):
    limits = {"timeout_s": 0.0, "min_poses": 0.5, "max_ate_m": 10.0}
    try:
        with open(os.path.join(out_dir, "limits.json")) as f:
            limits.update(json.load(f))
        with open(os.path.join(out_dir, "runs.tsv")) as f:
            rows = [line.rstrip("\n").split("\t") for line in f if line.strip()]
    except (OSError, ValueError) as e:
        fail("%s: cannot read runs.tsv/limits.json (%s)" % (out_dir, e))
    records = [evaluate_run(r, limits) for r in rows if len(r) == 7]
    write_csv(os.path.join(out_dir, "runs.csv"), records,
              ["sequence", "system", "round", "frames", "poses", "exit", "wall_s", "ms_per_frame",
               "cpu_s", "peak_mib", "ate_m", "status", "reason", "dir"])
    rows = group_rows(records)
    write_csv(os.path.join(out_dir, "table.csv"), rows,
              ["sequence", "system", "frames", "rounds", "ok", "wall_s", "ms_per_frame", "cpu_s",
               "peak_mib", "ate"])
    md = markdown_table(rows)
    header = ""
    if os.path.exists(os.path.join(out_dir, "header.md")):
        with open(os.path.join(out_dir, "header.md")) as f:
            header = f.read()
    with open(os.path.join(out_dir, "table.md"), "w") as f:
        f.write(header + md)
    sys.stdout.write(md)


def main(argv):
    if len(argv) == 3 and argv[0] == "calib":
        with open(argv[2], "w") as f:
            json.dump(make_calib(argv[1]), f, indent=4)
            f.write("\n")
        return 0
    if len(argv) == 2 and argv[0] == "summarize":
        summarize(argv[1])
        return 0
    sys.stderr.write(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
