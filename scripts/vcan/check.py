#!/usr/bin/env python3
"""Judges one vcan case from what scripts/vcan/guest.sh recorded, and prints PASS or FAIL.

    check.py CASE CASEDIR --repo REPO --hillsim BIN

It runs outside the emulated machine (on the host), reads candump's recordings (candump -L
lines), the plant's --log, its TELEMETRY line and the guest's timestamps (meta.env), and
compares them with the DBC (through cantools, the independent reference) and, for the closed
loop, with `hillsim sim` of the same scenario. Every figure it prints is measured from those
files. Exit status: 0 PASS, 1 FAIL. The last line of its output is `PASS CASE` or `FAIL CASE`.
"""

import argparse
import csv
import json
import math
import os
import re
import subprocess
import sys

import cantools

LINE_RE = re.compile(
    r"^\((\d+\.\d{6})\) (\S+) ([0-9A-F]{3}|[0-9A-F]{8})(#[0-9A-F]*|##[0-9A-F][0-9A-F]*|#R\d*)$"
)
PLANT_IDS = ("200", "201", "202", "203")

# ---- The limits of this judge ---------------------------------------------------------------
# Each limit is derived once, here or where it is used, from the quantities stated below, and
# is fixed: no limit grows with the run it judges. What the emulated guest may disturb is one
# budget, STALL_BUDGET_S; a run whose own figure (the ECU's longest send gap, the clock map's
# largest jump) exceeds it fails as too disturbed to judge, with that figure, instead of being
# judged under a wider band. Every check prints its limit and the run's figure beside it.
BUS_CYCLE_S = 0.010     # GenMsgCycleTime of 0x100, 0x101, 0x200..0x202 (dbc/hillsim.dbc),
                        # and the python-can ECU's cycle
GUEST_SCHED_S = 2 * BUS_CYCLE_S  # scheduling delay of one event in the emulated guest: 2 cycles
STALL_BUDGET_S = 0.120  # longest stall of the guest a run may have and still be judged: the
                        # largest clock-map error measured under load (commit e638e6e, ~120 ms)
SKIP_SHARE = 0.01       # share of transmit slots a plant may skip (rt::periodic skips a slot
                        # more than a period late): the 1 % of periods a p99 leaves unjudged
MEAN_PERIOD_CAP = 0.05  # cap of the mean-period limit: a window so short that its edges alone
                        # allow more (n - 1 < 2 GUEST_SCHED_S / (4 % cycle)) is too short to judge
# The closed loop (scenarios/wheel-torque-ramp.toml on truck-9500.toml):
RAMP_NM_PER_S = 9000.0 / 10.0       # the wheel-torque ramp, 0 to 9,000 N m in 10 s
X_PER_NM = 1.0 / (2.0e6 * 0.475)    # stuck body position per wheel N m, 1 / (c_t r_dw) [m/(N m)]
X_LSB_M = 1e-5                      # BodyDisplacement: 1e-5 m per bit (dbc/hillsim.dbc)
TORQUE_LSB_WHEEL_NM = 0.1 * 40.0 * 0.87  # EngineTorque 0.1 N m per bit, at the wheels (u_tr eta_tr)


class Case:
    def __init__(self, name):
        self.name = name
        self.failures = []

    def ok(self, cond, what):
        print(f"  {'ok  ' if cond else 'FAIL'} {self.name}: {what}")
        if not cond:
            self.failures.append(what)
        return cond

    def info(self, what):
        print(f"  info {self.name}: {what}")


def read_meta(d):
    meta = {}
    path = os.path.join(d, "meta.env")
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                if "=" in line:
                    k, v = line.rstrip("\n").split("=", 1)
                    meta[k] = v
    return meta


def parse_candump(path):
    """candump -L lines -> ([(t, id, data bytes)], drops reported by candump -d, bad lines)."""
    frames, drops, bad = [], 0, []
    if not os.path.exists(path):
        return frames, drops, ["missing file"]
    with open(path, errors="replace") as f:
        for n, line in enumerate(f, 1):
            line = line.rstrip("\n")
            if line.startswith("DROPCOUNT"):
                m = re.search(r"dropped (\d+)", line)
                drops += int(m.group(1)) if m else 1
                continue
            m = LINE_RE.match(line)
            if not m:
                bad.append(f"line {n}: {line!r}")
                continue
            payload = m.group(4).lstrip("#")
            hexdata = payload[1:] if m.group(4).startswith("##") else payload
            data = b"" if hexdata.startswith("R") else bytes.fromhex(hexdata)
            frames.append((float(m.group(1)), m.group(3), data))
    return frames, drops, bad


def telemetry(d):
    path = os.path.join(d, "plant.stdout")
    if not os.path.exists(path):
        return None
    with open(path, errors="replace") as f:
        for line in f:
            if line.startswith("TELEMETRY "):
                try:
                    return json.loads(line[len("TELEMETRY "):])
                except json.JSONDecodeError:
                    return None
    return None


def dig(obj, *keys):
    for k in keys:
        if not isinstance(obj, dict) or k not in obj:
            return None
        obj = obj[k]
    return obj


def rx_count(tele, name):
    """Frames of input `name` the plant received (rx.by_message: any length)."""
    v = dig(tele, "rx", "by_message", name)
    return v.get("received") if isinstance(v, dict) else v


def rx_accepted(tele, name):
    """Frames of input `name` the plant accepted (rx.detail.NAME.accepted)."""
    return dig(tele, "rx", "detail", name, "accepted")


def counter_count(tele, name):
    """Rolling-counter errors (gaps + repeats) of input `name`: an int, or a dict's sum."""
    v = dig(tele, "counter_errors", name)
    if isinstance(v, dict):
        return sum(x for x in v.values() if isinstance(x, int))
    return v


def pct(values, q):
    if not values:
        return float("nan")
    s = sorted(values)
    return s[min(len(s) - 1, max(0, int(math.ceil(q * len(s))) - 1))]


def period_stats(times):
    d = [b - a for a, b in zip(times, times[1:])]
    if not d:
        return None
    return {"n": len(times), "mean": sum(d) / len(d), "p50": pct(d, 0.5), "p99": pct(d, 0.99),
            "max": max(d)}


def load_db(repo):
    return cantools.database.load_file(os.path.join(repo, "dbc", "hillsim.dbc"))


def id_key(msg):
    return f"{msg.frame_id:08X}" if msg.is_extended_frame else f"{msg.frame_id:03X}"


def check_cycles(c, db, frames, t_from, t_to, ids=PLANT_IDS, label=""):
    """Each plant message on its GenMsgCycleTime, judged on the mean and on the p99 period.

    The plant sends on a fixed grid (rt::periodic), so over n frames the mean period is the
    cycle plus (skipped slots x cycle + the last frame's lateness - the first's) / (n - 1):
    limit SKIP_SHARE + GUEST_SCHED_S / ((n - 1) cycle), capped at MEAN_PERIOD_CAP. One period
    is at most a cycle plus the lateness of its second frame: the p99 period within
    cycle + GUEST_SCHED_S (a skipped slot is a period of 2 cycles: past that for 10 ms
    messages, so the p99 allows skips in at most 1 % of the periods)."""
    for key in ids:
        msg = db.get_message_by_frame_id(int(key, 16))
        cycle = msg.cycle_time / 1000.0
        ts = [t for t, i, _ in frames if i == key and t_from <= t <= t_to]
        st = period_stats(ts)
        if st is None:
            c.ok(False, f"{label}0x{key} {msg.name}: fewer than 2 frames in {t_to - t_from:.1f} s")
            continue
        err = (st["mean"] - cycle) / cycle
        limit = SKIP_SHARE + GUEST_SCHED_S / ((st["n"] - 1) * cycle)
        if not c.ok(limit <= MEAN_PERIOD_CAP,
                    f"{label}0x{key} {msg.name}: {st['n']} frames are enough to judge the mean "
                    f"(its limit {limit * 100:.2f} % <= cap {MEAN_PERIOD_CAP * 100:.0f} %)"):
            continue
        c.ok(abs(err) <= limit,
             f"{label}0x{key} {msg.name}: {st['n']} frames, mean period {st['mean'] * 1e3:.3f} ms "
             f"({err * 100:+.2f} % of {cycle * 1e3:.0f} ms; limit {limit * 100:.2f} % = "
             f"{SKIP_SHARE * 100:.0f} % skipped slots + {GUEST_SCHED_S * 1e3:.0f} ms edge "
             f"lateness over {st['n'] - 1} periods)")
        c.ok(st["p99"] <= cycle + GUEST_SCHED_S,
             f"{label}0x{key} {msg.name}: p99 period {st['p99'] * 1e3:.2f} ms (limit "
             f"{(cycle + GUEST_SCHED_S) * 1e3:.0f} ms = cycle + {GUEST_SCHED_S * 1e3:.0f} ms of "
             f"guest scheduling), p50 {st['p50'] * 1e3:.2f} ms, max {st['max'] * 1e3:.2f} ms")


def check_exit(c, meta, tele, sig="TERM"):
    c.ok(meta.get("alive_before_stop") == "1", "plant still running when it was signalled")
    c.ok(meta.get("plant_exit") == "0" and "killed_after_timeout" not in meta,
         f"plant exited with status {meta.get('plant_exit')} on SIG{sig} (want 0"
         f"{', had to be killed' if 'killed_after_timeout' in meta else ''})")
    c.ok(tele is not None, "plant printed a parsable TELEMETRY line")


def case_cycle_times(c, d, args, db):
    meta = read_meta(d)
    c.ok(meta.get("plant_first_frame_after_s", "none") != "none",
         f"plant published its first PlantState {meta.get('plant_first_frame_after_s')} s after start")
    frames, drops, bad = parse_candump(os.path.join(d, "candump.log"))
    c.ok(not bad, f"every candump line parses ({len(bad)} do not{': ' + bad[0] if bad else ''})")
    c.ok(drops == 0, f"candump reported {drops} dropped frames")
    c.ok(len(frames) > 0, f"candump recorded {len(frames)} frames")
    if frames:
        t_from = float(meta.get("t_record_start", frames[0][0]))
        t_to = float(meta.get("t_record_end", frames[-1][0]))
        c.info(f"recorded {t_to - t_from:.2f} s")
        check_cycles(c, db, frames, t_from, t_to)
        others = sorted({i for _, i, _ in frames if i not in PLANT_IDS})
        c.ok(not others, f"no other IDs on the bus ({', '.join(others) or 'none'})")
    # cantools decodes every frame of the log.
    with open(os.path.join(d, "candump.log"), "rb") as f:
        out = subprocess.run([sys.executable, "-m", "cantools", "decode", "--single-line",
                              os.path.join(args.repo, "dbc", "hillsim.dbc")], stdin=f,
                             capture_output=True, text=True)
    names = {m.name for m in db.messages}
    lines = [ln for ln in out.stdout.splitlines() if ln.strip()]
    decoded = [ln for ln in lines if re.search(r" :: (\w+)\(", ln)
               and re.search(r" :: (\w+)\(", ln).group(1) in names]
    undecoded = [ln for ln in lines if ln not in decoded]
    with open(os.path.join(d, "cantools-decode.txt"), "w") as f:
        f.write(out.stdout)
    c.ok(out.returncode == 0 and len(decoded) == len(frames) and not undecoded,
         f"cantools decode: {len(decoded)} of {len(frames)} frames decoded (exit "
         f"{out.returncode}){'; first failure: ' + undecoded[0] if undecoded else ''}")
    # Decoded content: nobody sends a brake frame in this case, and the plant does not step
    # before its first one (node::core: paused until then), so every PlantClock's SimTime is
    # 0 ms. A plant that stepped would show 100 ms more per frame; one that ran backwards or
    # reset, any other value.
    clock = [db.decode_message(0x203, data)["SimTime"] for _, i, data in frames if i == "203"]
    if c.ok(bool(clock), f"{len(clock)} PlantClock frames decoded"):
        c.ok(set(clock) == {0},
             f"PlantClock SimTime stays 0 ms before the first brake frame (limit: exactly 0; "
             f"seen {min(clock)}..{max(clock)} ms over {len(clock)} frames)")
    check_exit(c, meta, telemetry(d), "INT")


def read_sim_trace(path):
    with open(path) as f:
        r = csv.DictReader(f)
        return [(float(row["t_s"]), float(row["x_m"])) for row in r]


def tube_deviation(samples, sim, tol_t):
    """For each bus sample (t, x): distance of x from the range of x_sim over [t-T, t+T]."""
    out = []
    j0 = 0
    for t, x in samples:
        while j0 < len(sim) and sim[j0][0] < t - tol_t:
            j0 += 1
        j = j0
        lo, hi = math.inf, -math.inf
        while j < len(sim) and sim[j][0] <= t + tol_t:
            lo, hi = min(lo, sim[j][1]), max(hi, sim[j][1])
            j += 1
        if lo == math.inf:
            continue
        out.append((t, 0.0 if lo <= x <= hi else min(abs(x - lo), abs(x - hi))))
    return out


def first_time(samples, pred):
    for t, x in samples:
        if pred(x):
            return t
    return None


def run_sim(c, args, scenario, out_dir, label):
    r = subprocess.run([args.hillsim, "sim", scenario, "--out", out_dir], capture_output=True,
                       text=True)
    if not c.ok(r.returncode == 0, f"hillsim sim {label} (exit {r.returncode}) "
                f"{r.stderr.strip()[:300]}"):
        return None, None
    with open(os.path.join(out_dir, "summary.json")) as f:
        summary = json.load(f)
    return read_sim_trace(os.path.join(out_dir, "trace.csv")), summary


class PlantTimeMap:
    """Maps the ECU's time (since RESET) onto the plant's: piecewise linear through the
    (receive time, SimTime) pairs of the PlantClock frames received after RESET (SimTime
    restarts at 0 there), slope 1 before the first and after the last."""

    def __init__(self, points):
        self.points = points

    def __call__(self, t):
        p = self.points
        if not p:
            return t
        if t <= p[0][0]:
            return p[0][1] + (t - p[0][0])
        if t >= p[-1][0]:
            return p[-1][1] + (t - p[-1][0])
        lo, hi = 0, len(p) - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if p[mid][0] <= t:
                lo = mid
            else:
                hi = mid
        (t0, s0), (t1, s1) = p[lo], p[hi]
        return s0 + (s1 - s0) * (t - t0) / (t1 - t0) if t1 > t0 else s0


def plant_time_map(clock):
    # Frames sent before RESET may still arrive just after it: start at the first SimTime
    # below 1 s received after RESET, then keep strictly increasing pairs.
    pts = []
    started = False
    for t, s in clock:
        if t < 0:
            continue
        if not started:
            if s >= 1.0:
                continue
            started = True
        if not pts or (t > pts[-1][0] and s > pts[-1][1]):
            pts.append((t, s))
    return PlantTimeMap(pts)


def write_as_sent_scenario(path, tx, duration):
    """The ramp and the brake exactly as the ECU sent them, as a scenario for `hillsim sim`:
    each value held (sample and hold, as the plant holds its latest input) until the next
    frame, 0.5 ms ramps between (the tables are piecewise linear)."""
    torque, brake = [], []
    for k, (t, m_k, p) in enumerate(tx):
        t_next = tx[k + 1][0] if k + 1 < len(tx) else duration
        torque += [[t, m_k], [max(t + 1e-4, t_next - 5e-4), m_k]]
        brake += [[t, p], [max(t + 1e-4, t_next - 5e-4), p]]

    def table(points):
        # Times from 0, strictly increasing (the clock map may bunch them), and only the
        # corners of each table (a held value needs two points, not hundreds).
        mono = []
        for t, v in points:
            t = max(0.0, t)
            if not mono or t > mono[-1][0] + 1e-6:
                mono.append((t, v))
        points = mono
        keep = [points[0]]
        for i in range(1, len(points) - 1):
            if not (points[i - 1][1] == points[i][1] == points[i + 1][1]):
                keep.append(points[i])
        keep.append(points[-1])
        return ",\n  ".join(f"[{t:.6f}, {v:.4f}]" for t, v in keep)

    with open(path, "w") as f:
        f.write("# Written by scripts/vcan/check.py: the wheel torque and the brake pressure the\n"
                "# python-can ECU sent in the closed-loop case, as tables.\n"
                f'name = "closed-loop-as-sent"\nduration_s = {duration:.3f}\n\n'
                f'[torque]\nkind = "wheel"\npoints = [\n  {table(torque)},\n]\n\n'
                f"[brake]\npoints = [\n  {table(brake)},\n]\n")


def case_closed_loop(c, d, args, db):
    meta = read_meta(d)
    tele = telemetry(d)
    c.ok(meta.get("ecu_exit") == "0", f"the python-can ECU completed (exit {meta.get('ecu_exit')}; "
         f"see ecu.stderr)")
    try:
        with open(os.path.join(d, "ecu_meta.json")) as f:
            ecu = json.load(f)
        with open(os.path.join(d, "ecu_x.csv")) as f:
            bus_x = [(float(r["t_s"]), float(r["x_m"])) for r in csv.DictReader(f)]
        with open(os.path.join(d, "ecu_tx.csv")) as f:
            tx = [(float(r["t_s"]), float(r["wheel_torque_nm"]), float(r["pressure_bar"]))
                  for r in csv.DictReader(f)]
    except (OSError, ValueError, KeyError) as err:
        c.ok(False, f"ECU records readable ({err})")
        return
    cycle = 0.010
    dur = ecu["duration_s"]
    bus_x = [s for s in bus_x if 0 <= s[0] <= dur]
    c.ok(len(bus_x) >= 0.25 * dur / cycle and len(tx) >= 0.25 * dur / cycle,
         f"ECU received {len(bus_x)} BodyMotion frames and sent {len(tx)} cycles in {dur:.0f} s "
         f"(>= a quarter of {dur / cycle:.0f} each, for a comparison worth making)")
    late = ecu["lateness_s"]
    gaps = [b[0] - a[0] for a, b in zip(tx, tx[1:])]
    c.info(f"ECU loop lateness p50 {late['p50'] * 1e3:.2f} ms, p99 {late['p99'] * 1e3:.2f} ms, "
           f"max {late['max'] * 1e3:.1f} ms; gap between its sends p99 "
           f"{pct(gaps, 0.99) * 1e3:.1f} ms, max {max(gaps) * 1e3:.1f} ms (emulation)")
    lag = ecu.get("read_lag_s") or {}
    if lag.get("p50") is not None:
        c.info(f"ECU read each frame after it arrived (kernel time stamp): p50 "
               f"{lag['p50'] * 1e3:.1f} ms, p99 {lag['p99'] * 1e3:.1f} ms, max "
               f"{lag['max'] * 1e3:.1f} ms")

    # The tolerances, fixed (derived from the constants at the top):
    # * Time shift T = 5 cycles = 50 ms. Structural delays of the loop: the plant holds each
    #   input frame up to one ECU cycle and applies it on its next 1 ms tick; x reaches the
    #   ECU up to one publishing cycle old; the ECU acts on its next cycle: 3 cycles; vcan
    #   adds microseconds; the guest's scheduling delay GUEST_SCHED_S (2 cycles) on top.
    # * Against the scenario (the ideal ramp), the plant held each torque until the ECU's next
    #   frame: T plus the ECU's send gaps beyond one cycle, at most STALL_BUDGET_S.
    # * Against the inputs as sent, in the plant's time: T plus the clock map's error, which
    #   is at most its largest jump (below), at most STALL_BUDGET_S.
    # * Amplitude: in the elastic zone the tyre sticks and slips every ~0.4 s, and each slip
    #   stops where the torque during it leaves the body, x = (M_k - M_fw0) / (c_t r_dw): a
    #   torque applied at a plant time off by the clock map's error (at most STALL_BUDGET_S)
    #   moves a stuck position by RAMP_NM_PER_S * STALL_BUDGET_S * X_PER_NM (0.114 mm), and the
    #   quantisation adds one BodyDisplacement bit and one torque bit at the wheels
    #   (0.010 + 0.0037 mm): 0.127 mm. Measured before: 0.08 mm, 0.108 mm on a loaded host; a
    #   plant 2 % off in mass is far outside (9.5 mm, tried offline on a recorded run).
    # The run's own figures (longest send gap, largest clock-map jump) are checked against
    # STALL_BUDGET_S first: over it, the run is too disturbed to judge and fails as such.
    tol_t = 5 * cycle
    tol_scen = tol_t + STALL_BUDGET_S
    tol_x = RAMP_NM_PER_S * STALL_BUDGET_S * X_PER_NM + X_LSB_M + TORQUE_LSB_WHEEL_NM * X_PER_NM
    gap_over = max(0.0, max(gaps) - cycle) if gaps else math.inf
    # (A run that fails this is not judged under a wider band; the checks below still print.)
    c.ok(gap_over <= STALL_BUDGET_S,
         f"run judgeable: the ECU's longest send gap beyond one cycle {gap_over * 1e3:.1f} ms "
         f"(limit {STALL_BUDGET_S * 1e3:.0f} ms, the guest's stall budget; over it the run is "
         f"too disturbed to judge)")

    scen = os.path.join(args.repo, "scenarios", "wheel-torque-ramp.toml")
    sim, summary = run_sim(c, args, scen, os.path.join(d, "sim"),
                           "scenarios/wheel-torque-ramp.toml")
    if sim is None:
        return
    e = ecu["vehicle"]["e_m"]
    c.ok(abs(e - summary["e_m"]) < 1e-9, f"e = {e * 1e3:.4f} mm from truck-9500.toml agrees with "
         f"hillsim's {summary['e_m'] * 1e3:.4f} mm")

    # 1. Against the scenario itself, up to x = e (before the ECU's reaction time matters).
    t_e_sim = summary.get("x_reached_e_s")
    t_e_bus = first_time(bus_x, lambda x: x >= e)
    if c.ok(t_e_bus is not None and t_e_sim is not None,
            f"x = e reached on the bus ({t_e_bus}) and offline ({t_e_sim})"):
        c.ok(abs(t_e_bus - t_e_sim) <= tol_scen,
             f"x = e reached at {t_e_bus:.3f} s on the bus, {t_e_sim:.3f} s offline "
             f"(difference {(t_e_bus - t_e_sim) * 1e3:+.1f} ms; limit {tol_scen * 1e3:.0f} ms "
             f"= {tol_t * 1e3:.0f} ms + the stall budget {STALL_BUDGET_S * 1e3:.0f} ms; the "
             f"ECU's longest send gap beyond 10 ms was {gap_over * 1e3:.1f} ms)")
        held = [s for s in bus_x if tol_scen <= s[0] <= t_e_sim - tol_scen]
        dev = tube_deviation(held, sim, tol_scen)
        worst = max(dev, key=lambda s: s[1]) if dev else (float("nan"), float("nan"))
        c.ok(bool(dev) and worst[1] <= tol_x,
             f"braked phase (to x = e): x_bus(t) within {tol_x * 1e3:.2f} mm of x_sim(t') of the "
             f"scenario for some |t - t'| <= {tol_scen * 1e3:.0f} ms at all {len(dev)} samples; "
             f"worst {worst[1] * 1e3:.4f} mm at t = {worst[0]:.3f} s")
        dev5 = tube_deviation(held, sim, tol_t)
        if dev5:
            c.info(f"braked phase with |t - t'| <= {tol_t * 1e3:.0f} ms: worst "
                   f"{max(v for _, v in dev5) * 1e3:.4f} mm, "
                   f"{sum(1 for _, v in dev5 if v <= tol_x)} of {len(dev5)} within")
    rel = ecu.get("released_at_s")
    t_mo_sim = summary.get("time_to_move_off_s")
    t_mo_bus = first_time(bus_x, lambda x: x >= 0.1)
    if rel is not None and t_e_sim is not None:
        c.info(f"ECU released the brake at {rel:.3f} s: {(rel - t_e_bus) * 1e3:+.1f} ms after it "
               f"was sent x >= e, {(rel - t_e_sim) * 1e3:+.1f} ms after the offline x = e")
    if t_mo_bus is not None and t_mo_sim is not None:
        c.info(f"moved off (x >= 0.1 m) at {t_mo_bus:.3f} s on the bus, {t_mo_sim:.3f} s in the "
               f"scenario (difference {(t_mo_bus - t_mo_sim) * 1e3:+.1f} ms)")

    # 2. The whole run against `hillsim sim` of exactly what the ECU sent (its ramp samples
    # and its actual release time): what remains is the bus and the plant, not the ECU's
    # emulated scheduling.
    # In the plant's time: under emulation the plant may fall behind wall time (skipped
    # ticks), so every time is mapped onto the plant's clock as PlantClock published it.
    try:
        with open(os.path.join(d, "ecu_clock.csv")) as f:
            clock = [(float(r["t_s"]), float(r["sim_time_ms"]) / 1000) for r in csv.DictReader(f)]
    except (OSError, ValueError, KeyError):
        clock = []
    tau = plant_time_map(clock)
    lag = [t - s for t, s in tau.points]
    if lag:
        c.info(f"the plant's clock behind the ECU's (receive time minus SimTime): from "
               f"{lag[0] * 1e3:.1f} ms after RESET to {lag[-1] * 1e3:.1f} ms at the end, max "
               f"{max(lag) * 1e3:.1f} ms; TELEMETRY: {dig(tele, 'skipped_ticks')} ticks skipped, "
               f"{dig(tele, 'late_ticks')} late of {dig(tele, 'ticks')}")
    # The map is exact at each PlantClock frame (every 100 ms); between two, the plant may
    # have skipped ticks: the map's error there is at most the lag gained in that interval.
    jumps = [abs((b[0] - a[0]) - (b[1] - a[1])) for a, b in zip(tau.points, tau.points[1:])]
    jump_max = max(jumps) if jumps else math.inf
    c.ok(jump_max <= STALL_BUDGET_S,
         f"run judgeable: {len(tau.points)} PlantClock frames map the ECU's time onto the "
         f"plant's, largest jump {jump_max * 1e3:.1f} ms (limit {STALL_BUDGET_S * 1e3:.0f} ms, "
         f"the guest's stall budget; over it the run is too disturbed to judge)")
    tol_p = tol_t + STALL_BUDGET_S
    tx_p = [(tau(t), m_k, p) for t, m_k, p in tx]
    bus_p = [(tau(t), x) for t, x in bus_x]
    dur_p = tau(dur)
    as_sent = os.path.join(d, "as-sent.toml")
    write_as_sent_scenario(as_sent, tx_p, dur_p)
    sim2, summary2 = run_sim(c, args, as_sent, os.path.join(d, "sim-as-sent"),
                             "of the inputs as sent (as-sent.toml)")
    if sim2 is None:
        return
    dev = tube_deviation([s for s in bus_p if tol_p <= s[0] <= dur_p - tol_p], sim2, tol_p)
    worst = max(dev, key=lambda s: s[1]) if dev else (float("nan"), float("nan"))
    within = sum(1 for _, v in dev if v <= tol_x)
    c.ok(bool(dev) and worst[1] <= tol_x,
         f"whole run, plant time: x_bus within {tol_x * 1e3:.2f} mm of x_sim(t') of the inputs "
         f"as sent, for some |t - t'| <= {tol_p * 1e3:.0f} ms (= {tol_t * 1e3:.0f} ms + the "
         f"stall budget for the clock map's error, {STALL_BUDGET_S * 1e3:.0f} ms; its largest "
         f"jump was {jump_max * 1e3:.1f} ms), at {within} of {len(dev)} samples; worst "
         f"{worst[1] * 1e3:.4f} mm at t = {worst[0]:.3f} s")
    for width in (tol_t, 0.1, 0.2):
        dw = tube_deviation([s for s in bus_p if width <= s[0] <= dur_p - width], sim2, width)
        if dw:
            c.info(f"with |t - t'| <= {width * 1e3:.0f} ms: worst {max(v for _, v in dw) * 1e3:.4f}"
                   f" mm, {sum(1 for _, v in dw if v <= tol_x)} of {len(dw)} within")
    pointwise = tube_deviation(bus_p, sim2, 0.0051)
    if pointwise:
        pw = max(pointwise, key=lambda s: s[1])
        c.info(f"pointwise |x_bus - x_sim| (nearest 10 ms row, inputs as sent): max "
               f"{pw[1] * 1e3:.3f} mm at t = {pw[0]:.3f} s, p99 "
               f"{pct([v for _, v in pointwise], 0.99) * 1e3:.3f} mm")
    t_mo_sim2 = summary2.get("time_to_move_off_s")
    t_mo_bus = first_time(bus_p, lambda x: x >= 0.1)
    if c.ok(t_mo_bus is not None and t_mo_sim2 is not None,
            f"moved off on the bus ({t_mo_bus}) and in the as-sent run ({t_mo_sim2})"):
        c.ok(abs(t_mo_bus - t_mo_sim2) <= tol_p,
             f"moved off at {t_mo_bus:.3f} s plant time on the bus, {t_mo_sim2:.3f} s offline "
             f"with the inputs as sent (difference {(t_mo_bus - t_mo_sim2) * 1e3:+.1f} ms; limit "
             f"{tol_p * 1e3:.0f} ms)")
    # Nothing the ECU sent was lost, and its rolling counters were seen as correct.
    frames, drops, _ = parse_candump(os.path.join(d, "candump.log"))
    for name in ("EngineTorque", "BrakePressure"):
        key = id_key(db.get_message_by_name(name))
        seen = sum(1 for _, i, _ in frames if i == key)
        got = rx_count(tele, name)
        c.ok(got == ecu["sent"][name] == seen,
             f"{name}: ECU sent {ecu['sent'][name]}, candump saw {seen}, plant counted {got}")
        ce = counter_count(tele, name)
        c.ok(ce == 0, f"{name}: plant counted {ce} rolling-counter errors (ECU increments: want 0)")
    c.ok(drops == 0, f"candump reported {drops} dropped frames")
    check_exit(c, meta, tele)


def counter_errors(frames, length=8):
    """Frames whose 4-bit counter (bits 56..59) is not the previous one + 1 (mod 16)."""
    errs, prev = 0, None
    for _, _, data in frames:
        if len(data) != length:
            continue
        cnt = data[7] & 0x0F
        if prev is not None and cnt != (prev + 1) % 16:
            errs += 1
        prev = cnt
    return errs


def case_malformed_flood(c, d, args, db):
    meta = read_meta(d)
    tele = telemetry(d)
    check_exit(c, meta, tele)
    with open(os.path.join(d, "candump.drops")) as f:
        drop_lines = [ln for ln in f if ln.strip()]
    c.ok(not drop_lines, f"the reference candump lost nothing ({len(drop_lines)} DROPCOUNT lines"
         f"{': ' + drop_lines[-1].strip() if drop_lines else ''})")
    counts = {}
    with open(os.path.join(d, "candump-counts.txt")) as f:
        for line in f:
            ident, length, n = line.split()
            counts[(ident, int(length))] = int(n)
    inputs = {id_key(m): m for m in db.messages if m.senders != ["Plant"]}
    expected = {"total": 0, "unknown_id": 0, "wrong_length": 0,
                "by_message": {m.name: 0 for m in inputs.values()},
                "accepted": {m.name: 0 for m in inputs.values()}}
    for (ident, length), n in counts.items():
        if ident in PLANT_IDS:
            continue
        expected["total"] += n
        m = inputs.get(ident)
        if m is None:
            expected["unknown_id"] += n
            continue
        expected["by_message"][m.name] += n
        if length != m.length:
            expected["wrong_length"] += n
        else:
            expected["accepted"][m.name] += n
    c.info(f"sent (from candump): {expected['total']} frames: {expected['unknown_id']} unknown "
           f"ID, {expected['wrong_length']} wrong length; per input message (any length) "
           f"{expected['by_message']}, of the right length {expected['accepted']}")
    for key in ("total", "unknown_id", "wrong_length"):
        got = dig(tele, "rx", key)
        c.ok(got == expected[key], f"rx.{key}: plant counted {got}, sent {expected[key]}"
             f"{'' if got is None else f' (lost {expected[key] - got})'}")
    for name, n in expected["by_message"].items():
        got = rx_count(tele, name)
        c.ok(got == n, f"rx.by_message.{name}: plant counted {got}, sent {n}")
        got = rx_accepted(tele, name)
        c.ok(got == expected["accepted"][name], f"rx.detail.{name}.accepted: plant counted "
             f"{got}, sent {expected['accepted'][name]} of the right length")
    for field in ("rx_dropped", "kernel_rx_dropped"):
        v = dig(tele, "bus", field)
        if v is not None:
            c.ok(v == 0, f"bus.{field} = {v}")
    for name, fname in (("EngineTorque", "candump-0x100.log"), ("BrakePressure", "candump-0x101.log")):
        frames, _, _ = parse_candump(os.path.join(d, fname))
        want = counter_errors(frames, db.get_message_by_name(name).length)
        got = counter_count(tele, name)
        c.ok(got == want, f"counter_errors.{name}: plant counted {got}; recounted from candump "
             f"(frames whose counter is not the previous + 1 mod 16): {want}")
    # PlantState keeps its cycle during the flood.
    plant, _, _ = parse_candump(os.path.join(d, "candump-plant.log"))
    t0, t1 = float(meta["t_flood_start"]), float(meta["t_flood_end"])
    c.info(f"flood lasted {t1 - t0:.2f} s; {sum(counts.values())} frames on the bus in the case")
    check_cycles(c, db, plant, t0, t1, ids=("202",), label="during the flood: ")


def case_link_down(c, d, args, db):
    meta = read_meta(d)
    tele = telemetry(d)
    c.ok(meta.get("alive_after_up") == "1", "plant alive 4 s after the interface came back up")
    check_exit(c, meta, tele)
    frames, drops, _ = parse_candump(os.path.join(d, "candump.log"))
    t_down, t_up, t_stop = float(meta["t_down"]), float(meta["t_up"]), float(meta["t_stop"])
    before = [f for f in frames if f[0] < t_down and f[1] in PLANT_IDS]
    c.ok(len(before) > 0, f"{len(before)} plant frames before the interface went down")
    # `ip link` itself takes a while in the emulated guest: the interface is surely down
    # from when the command returned until the command to bring it up started. That no frame
    # is on a down interface is the kernel's doing, not the plant's: recorded, not judged.
    t_dd, t_us = float(meta.get("t_down_done", t_down)), float(meta.get("t_up_start", t_up))
    during = [f for f in frames if t_dd + 0.05 < f[0] < t_us - 0.05]
    c.info(f"{len(during)} frames seen while vcan0 was down ({t_us - t_dd - 0.1:.2f} s); ip link "
           f"set down took {t_dd - t_down:.2f} s")
    # The plant's side. Resuming: down, the bus layer retries opening every RETRY_S
    # (bus::socketcan_bus, default 1 s), so it reopens within RETRY_S of the interface coming
    # up, and each message is sent in its next slot: limit RETRY_S + its cycle + the guest's
    # stall budget.
    retry_s = 1.0
    first_after = {}
    for key in PLANT_IDS:
        msg = db.get_message_by_frame_id(int(key, 16))
        limit = retry_s + msg.cycle_time / 1000.0 + STALL_BUDGET_S
        after = [t for t, i, _ in frames if i == key and t >= t_up]
        if c.ok(bool(after), f"0x{key} {msg.name} published again after up"):
            first_after[key] = after[0]
            c.ok(after[0] - t_up <= limit,
                 f"0x{key} {msg.name} resumed {after[0] - t_up:.3f} s after up (limit "
                 f"{limit:.2f} s = the 1 s retry + one cycle + the stall budget)")
    resumed = [t for t, i, _ in frames if i == "202" and t >= t_up]
    if resumed:
        check_cycles(c, db, frames, resumed[0] + 0.2, t_stop, label="after resuming: ")
    # Failed sends: the plant keeps its transmit schedule while down and every send fails and
    # is counted (bus::SocketCanTx::send). At least the slots of the surely-down interval
    # [t_down_done, t_up_start] less those a stall of the budget may skip; at most the slots
    # from t_down to each message's first frame after up.
    sf = dig(tele, "bus", "send_failed")
    lo = hi = 0
    for key in PLANT_IDS:
        cyc = db.get_message_by_frame_id(int(key, 16)).cycle_time / 1000.0
        lo += max(0, math.floor((t_us - t_dd) / cyc) - math.ceil(STALL_BUDGET_S / cyc))
        hi += math.ceil((first_after.get(key, t_stop) - t_down) / cyc) + 1
    c.ok(isinstance(sf, int) and lo <= sf <= hi,
         f"TELEMETRY bus.send_failed = {sf}: the plant counted its failed sends while down "
         f"(limits {lo}..{hi}: the slots due while surely down less a stall, to the slots from "
         f"the down command to its frames after up)")
    rc = dig(tele, "bus", "reconnects")
    c.ok(isinstance(rc, int) and rc >= 1, f"TELEMETRY bus.reconnects = {rc} (>= 1)")
    c.info(f"TELEMETRY tx.failed = {dig(tele, 'tx', 'failed')}")
    c.ok(drops == 0, f"candump reported {drops} dropped frames")


def align(a, b, edge=2):
    """True if sequences a and b are equal after trimming at most `edge` items at each end of
    either; returns (ok, matched length, shift)."""
    best = (False, 0, None)
    for s in range(-edge, edge + 1):
        # b[i] should equal a[i + s]
        lo = max(0, -s)
        hi = min(len(b), len(a) - s)
        if hi <= lo:
            continue
        if all(a[i + s] == b[i] for i in range(lo, hi)):
            unmatched_a = (lo + s) + (len(a) - (hi + s))
            unmatched_b = lo + (len(b) - hi)
            ok = (lo + s) <= edge and len(a) - (hi + s) <= edge and lo <= edge \
                and len(b) - hi <= edge
            if ok and (not best[0] or hi - lo > best[1]):
                best = (True, hi - lo, s, unmatched_a, unmatched_b)
    return best


def case_sigterm(c, d, args, db):
    meta = read_meta(d)
    tele = telemetry(d)
    check_exit(c, meta, tele)
    path = os.path.join(d, "plant.log")
    if not c.ok(os.path.exists(path) and os.path.getsize(path) > 0, "plant wrote its --log"):
        return
    with open(path, "rb") as f:
        raw = f.read()
    c.ok(raw.endswith(b"\n"), f"the log ends with a whole line (last byte {raw[-1:]!r})")
    log, _, bad = parse_candump(path)
    c.ok(not bad, f"every one of {len(log)} log lines parses as candump -l"
         f"{' (first bad: ' + bad[0] + ')' if bad else ''}")
    dump, drops, _ = parse_candump(os.path.join(d, "candump.log"))
    c.ok(drops == 0, f"candump reported {drops} dropped frames")
    for key in PLANT_IDS:
        name = db.get_message_by_frame_id(int(key, 16)).name
        a = [data for _, i, data in log if i == key]
        b = [data for _, i, data in dump if i == key]
        res = align(a, b)
        c.ok(res[0], f"0x{key} {name}: log {len(a)} frames, candump {len(b)}; same payloads in "
             f"the same order, at most 2 unmatched at either edge"
             f"{f' (matched {res[1]}, shift {res[2]})' if res[0] else ''}")
        got = dig(tele, "tx", "by_message", name)
        if isinstance(got, dict):
            got = got.get("sent")
        c.ok(got == len(a), f"0x{key} {name}: TELEMETRY tx.by_message {got} = log {len(a)}")
    # Frames the plant received: all in the log, in order, identical to candump's.
    a = [data for _, i, data in log if i == "100"]
    b = [data for _, i, data in dump if i == "100"]
    c.ok(a == b and len(b) == 50, f"received EngineTorque: log {len(a)}, candump {len(b)} "
         f"(cangen sent 50), identical")
    c.ok(rx_count(tele, "EngineTorque") == 50,
         f"TELEMETRY rx.by_message.EngineTorque = {rx_count(tele, 'EngineTorque')} (50)")
    # The clocks of the two recordings, for the record: the same frames, their time stamps.
    tl = {(i, data): t for t, i, data in log if i == "203"}
    offs = [t - tl[(i, data)] for t, i, data in dump if i == "203" and (i, data) in tl]
    if offs:
        c.info(f"candump time minus log time of the same PlantClock frames: median "
               f"{pct(offs, 0.5) * 1e6:.0f} us, max {max(offs) * 1e6:.0f} us")


def case_hsa_tests(c, d, args, db):
    """hillsim test -i vcan0: shipped scenarios and two outside ECUs: all PASS, JUnit well formed."""
    import xml.etree.ElementTree as ET

    meta = read_meta(d)
    out = open(os.path.join(d, "stdout"), encoding="utf-8", errors="replace").read()
    for line in out.splitlines():
        if line.startswith(("PASS", "FAIL", "  PASS", "  FAIL")) or "scenarios passed" in line:
            c.info(line)
    c.ok(meta.get("test_exit") == "0", f"hillsim test exit status {meta.get('test_exit')} (0: all passed)")
    c.ok("6 of 6 scenarios passed" in out, "6 of 6 scenarios passed")
    try:
        root = ET.parse(os.path.join(d, "junit.xml")).getroot()
    except (OSError, ET.ParseError) as err:
        c.ok(False, f"junit.xml: {err}")
        return
    cases = root.findall(".//testcase")
    failures = root.findall(".//failure")
    suites = root.findall(".//testsuite")
    c.ok(len(suites) == 6 and len(cases) >= 16 and not failures,
         f"JUnit: {len(suites)} suites, {len(cases)} test cases, {len(failures)} failures")
    for name in ("hillsim-ecu-safe-step", "python-ecu-slow-ramp"):
        c.ok(os.path.exists(os.path.join(d, "out", name, "plot.png")), f"{name}: plot.png written")


CASES = {
    "cycle-times": case_cycle_times,
    "closed-loop": case_closed_loop,
    "malformed-flood": case_malformed_flood,
    "link-down": case_link_down,
    "sigterm": case_sigterm,
    "hsa-tests": case_hsa_tests,
}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case", choices=sorted(CASES))
    ap.add_argument("dir")
    ap.add_argument("--repo", required=True)
    ap.add_argument("--hillsim", required=True)
    args = ap.parse_args()
    c = Case(args.case)
    if not os.path.exists(os.path.join(args.dir, "meta.env")):
        c.ok(False, f"no record in {args.dir}: the case did not run (see the guest's log)")
    else:
        try:
            CASES[args.case](c, args.dir, args, load_db(args.repo))
        except Exception as err:  # a record that breaks the checker is a failed case, loudly
            c.ok(False, f"checker error: {type(err).__name__}: {err}")
    print(f"{'FAIL' if c.failures else 'PASS'} {args.case}")
    return 1 if c.failures else 0


if __name__ == "__main__":
    sys.exit(main())
