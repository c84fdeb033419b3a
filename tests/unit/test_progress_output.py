#!/usr/bin/env python3
"""ctest: what `kdem run` prints while a two-phase scene runs, on a pseudo-terminal and on a pipe
(docs/scenes.md "The kdem command"):
- every phase's start and end line is a line of its own, never glued to a progress line
  (the terminal's screen is replayed: \\r returns to the line's start, \\n starts a new one);
- the phase names, the `until` phase's condition values, the servo wall's stress against its
  target, and (for the phase that ends after its steps) an ETA within 20 % of the time the
  phase really took to end, beyond the display's rounding to whole seconds (median over the
  lines printed from 1.5 s into the phase to 3 s before its end), on a run during which the
  machine's speed stayed steady (no ETA can foresee another process taking the CPU: up to
  three runs per kind);
- the final summary: the exit reason, the grains at the end after a removal, and every file in
  the output directory with its exact size; summary.json's grains_final and files.
usage: test_progress_output.py KDEM_EXE WORKDIR"""
import fcntl
import json
import os
import pty
import re
import select
import shutil
import statistics
import struct
import subprocess
import sys
import termios
import time

kdem, work = os.path.abspath(sys.argv[1]), sys.argv[2]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
env = dict(os.environ, OMP_NUM_THREADS="1")

SCENE = """[run]
dt = "auto"
steps = 100000000
thermo_every = 100
seed = 5

[domain]
box = [[0.0, 0.01], [0.0, 0.01], [0.0, 0.01]]
periodic = [true, true, false]
gravity = [0.0, 0.0, 0.0]

[[material]]
name = "glass"
density = 2500.0
friction = 0.3

[contact]
law = "hooke"
kn = 2.0e4
kt = 5.7e3
gamma_n = 2.0e4

[grains]
material = "glass"
generate = {{ count = 300, radius = {{ distribution = "uniform", min = 0.4e-3, max = 0.5e-3 }}, region = "box", method = "random-loose", velocity_rms = 0.5 }}

[[wall]]
name = "zlo"
axis = "z"
side = "lo"
position = 0.0
[[wall]]
name = "zhi"
axis = "z"
side = "hi"
position = 0.01

[[phase]]
name = "cool"
steps = 100000000
until = "time >= {t_cool}"

[[phase]]
name = "press"
steps = {press_steps}
remove_grains = [[0.0, 0.01], [0.0, 0.01], [0.009, 0.01]]
[[phase.wall]]
name = "zhi"
servo = {{ stress = 20.0, gain = "auto", max_speed = 0.002 }}

[output]
dir = "out"
{extra}
"""


def write_scene(name, **kw):
    path = os.path.join(work, name)
    with open(path, "w") as f:
        f.write(SCENE.format(**kw))
    return path


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


# Calibrate: steps per second of this machine now, and dt (from summary.json).
cal = write_scene("cal.toml", t_cool=1.0, press_steps=10, extra="")
r = subprocess.run([kdem, "run", cal, "--quiet", "--set", "run.steps=10000", "--out", os.path.join(work, "cal")],
                   env=env, capture_output=True, text=True)
if r.returncode != 0:
    fail("calibration run: " + r.stderr)
with open(os.path.join(work, "cal", "summary.json")) as f:
    s = json.load(f)
rate = s["steps"] / max(s["wall_seconds"], 1e-3)
dt = s["dt"]
version = subprocess.run([kdem, "--version"], capture_output=True, text=True).stdout


def make_scene(rate):
    """The two-phase scene for this machine's speed now (steps/s): cool ~4.5 s (progress lines,
    from 2 s on, with the until values), press ~9 s (ETA lines from 1.5 s into the phase to 3 s
    before its end); checkpoints, series and VTK frames where this kdem writes them."""
    global press_steps, scene
    cool_steps, press_steps = int(4.5 * rate), int(9.0 * rate)
    print(f"{rate:.0f} steps/s: cool {cool_steps} steps, press {press_steps} steps")
    extra = "progress_interval = 0.5\n"
    if "HDF5 on" in version:
        extra += "checkpoint_every = {0}\ncheckpoint_keep = 2\nseries_every = {0}\n".format(max(1, press_steps // 3))
    if "VTK on" in version:
        extra += "vtk_every = {0}\n".format(max(1, (cool_steps + press_steps) // 4))
    scene = write_scene("two.toml", t_cool=cool_steps * dt, press_steps=press_steps, extra=extra)


def run_pipe(out):
    p = subprocess.Popen([kdem, "run", scene, "--out", out], env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE)
    return collect(p, [p.stderr.fileno(), p.stdout.fileno()], p.stderr.fileno())


def run_pty(out):
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 50, 400, 0, 0))
    p = subprocess.Popen([kdem, "run", scene, "--out", out], env=env, stdout=slave, stderr=slave)
    os.close(slave)
    return collect(p, [master], master)


def collect(p, fds, err_fd):
    """[(arrival time, bytes)] of err_fd (on a pty: stdout and stderr together), stdout text."""
    chunks, other = [], b""
    open_fds = list(fds)
    while open_fds:
        ready, _, _ = select.select(open_fds, [], [], 120)
        if not ready:
            p.kill()
            fail("no output for 120 s")
        for fd in ready:
            try:
                b = os.read(fd, 65536)
            except OSError:  # a pty master reads EIO once the child has gone
                b = b""
            if not b:
                open_fds.remove(fd)
                continue
            if fd == err_fd:
                chunks.append((time.monotonic(), b))
            else:
                other += b
    if p.wait() != 0:
        fail("kdem exit status %d: %r" % (p.returncode, b"".join(c for _, c in chunks)[-2000:]))
    return chunks, other.decode()


def screen(chunks):
    """Replay a terminal: [(time the line was last written, its text)] per screen line; and the
    raw pieces between control characters with their times."""
    lines, cur, col, when = [], [], 0, 0.0
    pieces = []
    for t, b in chunks:
        text = b.decode()
        for piece in re.split(r"(\r|\n)", text):
            if piece == "\r":
                col = 0
            elif piece == "\n":
                lines.append((when, "".join(cur).rstrip()))
                cur, col = [], 0
            elif piece:
                pieces.append((t, piece))
                when = t
                for ch in piece:
                    if col < len(cur):
                        cur[col] = ch
                    else:
                        cur.append(ch)
                    col += 1
    if "".join(cur).strip():
        lines.append((when, "".join(cur).rstrip()))
    return lines, pieces


def eta_errors(kind, lines, press):
    """Relative ETA errors in phase press beyond the display's rounding to whole seconds, for
    the lines from 1.5 s into the phase to 3 s before its end (the rate is measured over 1.5 s
    at least); and whether this machine's speed stayed steady over the phase (the steps per
    second of its first and second half within 15 %: another process may take the CPU)."""
    start_t = [t for t, l in lines if l.startswith("kdem: phase 2/2 press: starts at step ")][0]
    end_t = [t for t, l in lines if l.startswith("kdem: phase press: steps ")][0]
    errors, pairs, points = [], [], [(start_t, 0)]
    for t, p in press:
        m = re.search(r"ETA (\d+):(\d\d)", p)
        points.append((t, int(re.search(r": (\d+)/\d+ steps", p).group(1))))
        truth = end_t - t
        if m and truth >= 3.0 and t - start_t >= 1.5:
            eta = int(m.group(1)) * 60 + int(m.group(2))
            errors.append(max(0.0, abs(eta - truth) - 0.5) / truth)
            pairs.append(f"{eta}/{truth:.1f}")
    points.append((end_t, press_steps))
    mid = min(points, key=lambda q: abs(q[0] - (start_t + end_t) / 2))
    r1 = mid[1] / max(mid[0] - start_t, 1e-9)
    r2 = (press_steps - mid[1]) / max(end_t - mid[0], 1e-9)
    steady = abs(r2 / r1 - 1) < 0.15 if r1 > 0 else False
    med = statistics.median(errors) if errors else None
    global measured_rate
    measured_rate = press_steps / max(end_t - start_t, 1e-9)
    global end_seconds
    end_seconds = end_t - start_t
    print(f"{kind}: {len(press)} progress lines in press, {r1:.0f} then {r2:.0f} steps/s; "
          f"ETA/truth (s): {' '.join(pairs)}" + (f"; error median {100 * med:.1f} %" if errors else ""))
    return med, steady


PHASE_LINE = re.compile(r"starts at step|\(ended by |\(run\.steps reached")
PROGRESS = "grain-steps/s"


def check(kind, chunks, stdout, out):
    lines, pieces = screen(chunks)
    raw = b"".join(c for _, c in chunks).decode()
    if kind == "pipe" and "\r" in raw:
        fail("pipe: a carriage return in the log")
    for _, l in lines:
        if PHASE_LINE.search(l) and (not l.startswith("kdem: phase ") or PROGRESS in l):
            fail(f"{kind}: a phase line glued to a progress line: {l!r}")
        if PROGRESS in l and not l.startswith("kdem: "):
            fail(f"{kind}: a progress line that does not start a line: {l!r}")
    text = [l for _, l in lines]
    for want in ("kdem: phase 1/2 cool: starts at step 0", "kdem: phase cool: steps 0 to ",
                 "kdem: phase 2/2 press: starts at step ", "kdem: phase press: steps "):
        if not any(l.startswith(want) for l in text):
            fail(f"{kind}: no line starting {want!r} in:\n" + "\n".join(text))
    ended = [l for l in text if l.startswith("kdem: phase cool: steps")][0]
    if "(ended by until: time " not in ended:
        fail(f"{kind}: the until phase's end line lacks its values: {ended!r}")
    # Progress pieces (on the pty, every rewrite counts, not only what stayed on screen).
    progress = [(t, p) for t, p in pieces if PROGRESS in p]
    cool = [p for _, p in progress if p.startswith("kdem: phase 1/2 cool: ")]
    if not cool or not all(re.search(r"steps \(<= 100000000\), until time [0-9.e+-]+ / [0-9.e+-]+", p) for p in cool):
        fail(f"{kind}: the until phase's progress lacks 'until time X / T': {cool[:3]}")
    press = [(t, p) for t, p in progress if p.startswith("kdem: phase 2/2 press: ")]
    if not press:
        fail(f"{kind}: no progress line in phase press")
    if not any(re.search(r"zhi_stress \S+/20\b", p) for _, p in press):
        fail(f"{kind}: the servo wall's stress is not shown against its target 20 Pa: {press[-1][1]!r}")
    med, steady = eta_errors(kind, lines, press)
    # The final summary on stdout (on the pty it came with stderr).
    report = stdout if kind == "pipe" else raw.replace("\r\n", "\n")
    if "kdem: ended: phase 2/2 \"press\" ended by steps (%d)" % press_steps not in report:
        fail(f"{kind}: no exit reason in:\n{report}")
    with open(os.path.join(out, "summary.json")) as f:
        summ = json.load(f)
    removed = sum(p["grains_removed"] for p in summ["phases"])
    if removed <= 0 or summ["grains_final"] != 300 - removed:
        fail(f"{kind}: grains_final {summ.get('grains_final')} with {removed} removed")
    if f"kdem: {300 - removed} grains at the end (300 at the start, {removed} removed); " not in report:
        fail(f"{kind}: the grains at the end are not in:\n{report}")
    listed = {}
    for m in re.finditer(r"^  (\S+)\s+(.*)$", report, re.M):
        size = re.search(r"\((\d+) bytes\)|^(?:.*, )?(\d+) B$", m.group(2))
        listed[m.group(1)] = int(size.group(1) or size.group(2)) if size else None
    on_disk = {}
    for name in os.listdir(out):
        if name == ".kdem.lock":
            continue  # the folder lock (docs/output.md), not an output of the run
        path = os.path.join(out, name)
        if os.path.isdir(path):
            on_disk[name + "/"] = sum(os.path.getsize(os.path.join(path, f)) for f in os.listdir(path))
        else:
            on_disk[name] = os.path.getsize(path)
    if listed != on_disk:
        fail(f"{kind}: files listed {listed} != in {out}: {on_disk}")
    in_json = {f["path"]: f["bytes"] for f in summ["files"]}
    expect = dict(on_disk)
    del expect["summary.json"]  # summary.json lists the files written before it
    if in_json != expect:
        fail(f"{kind}: summary.json files {in_json} != {expect}")
    print(f"{kind}: OK ({len(lines)} lines; files {sorted(on_disk)})")
    return med, steady


# The ETA is compared with the truth on a run during which the machine's speed was steady (up
# to three tries per kind); if none was, the ETA comparison is reported as not made.
measured_rate = rate
for kind, fn in (("pipe", run_pipe), ("pty", run_pty)):
    for attempt in range(3):
        make_scene(measured_rate)
        out = os.path.join(work, f"{kind}{attempt}")
        chunks, stdout = fn(out)
        med, steady = check(kind, chunks, stdout, out)
        if steady and med is None and end_seconds < 6.0:
            steady = False  # faster than calibrated: too short a phase for the ETA lines
        if steady:
            if med is None:
                fail(f"{kind}: no ETA line from 1.5 s into phase press to 3 s before its end")
            if med > 0.2:
                fail(f"{kind}: the ETA is {100 * med:.0f} % off the truth (median)")
            break
        print(f"{kind}: the machine's speed changed during the phase (or it was too short); again")
    else:
        print(f"{kind}: NOTE: the speed was never steady over three runs; the ETA was not compared")
print("progress output OK")
