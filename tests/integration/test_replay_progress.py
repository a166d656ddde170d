#!/usr/bin/env python3
"""respgatectl replay's progress line: on a terminal (a pty here) one line redrawn in place,
with percent, frames, elapsed time and ETA, at most a few times a second; with stderr not a
terminal, not a byte of it. The CSV is the same either way.

usage: test_replay_progress.py RESPGATECTL RESPGATE_SIM_SESSION WORKDIR
"""
import os
import pty
import re
import subprocess
import sys
import time

ctl, sim, work = sys.argv[1], sys.argv[2], sys.argv[3]
os.makedirs(work, exist_ok=True)
os.environ.setdefault("CYCLONEDDS_URI", "file://" + os.path.join(
    os.path.dirname(os.path.abspath(__file__)), "..", "..", "config", "cyclonedds-loopback.xml"))
session = os.path.join(work, "progress.rgrec")
subprocess.run([sim, "--out", session, "--seconds", "10", "--width", "96", "--height", "96"],
               check=True, stderr=subprocess.DEVNULL)
# Enough passes for a replay of a few seconds: several redraws.
replay = [ctl, "replay", session, "--loops", "20"]
failures = []


def check(condition, what):
    if not condition:
        failures.append(what)


# On a terminal: stderr is the pty's slave side.
master, slave = pty.openpty()
csv_tty = os.path.join(work, "tty.csv")
start = time.monotonic()
proc = subprocess.Popen(replay + ["--csv", csv_tty], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                        stderr=slave)
os.close(slave)
chunks = []
while True:
    try:
        data = os.read(master, 4096)
    except OSError:  # EIO: the child closed the terminal
        break
    if not data:
        break
    chunks.append(data)
proc.wait()
elapsed = time.monotonic() - start
os.close(master)
tty_text = b"".join(chunks).decode("utf-8", "replace")
check(proc.returncode == 0, "replay on a tty exited %s" % proc.returncode)
lines = re.findall(r"\rreplay +([0-9.]+)% +([0-9]+) frames +elapsed ([0-9:]+) +ETA ([0-9:-]+)\x1b\[K", tty_text)
check(len(lines) >= 2, "%d progress lines in %.1f s: %r" % (len(lines), elapsed, tty_text[:400]))
# At most four redraws a second (250 ms apart), plus one.
check(len(lines) <= 4 * elapsed + 1, "%d progress lines in %.1f s: too many" % (len(lines), elapsed))
percents = [float(p) for p, _, _, _ in lines]
frames = [int(f) for _, f, _, _ in lines]
check(percents == sorted(percents) and frames == sorted(frames), "progress goes backwards: %r" % lines)
check(all(0.0 <= p <= 100.0 for p in percents), "percent out of range: %r" % percents)
# The line is cleared before the summary, which stays.
check("\r\x1b[K" in tty_text and "replayed 4000 frames" in tty_text, "no summary after the line: %r" % tty_text[-300:])

# Not a terminal: no progress at all, the summary only.
csv_pipe = os.path.join(work, "pipe.csv")
piped = subprocess.run(replay + ["--csv", csv_pipe], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                       stderr=subprocess.PIPE)
check(piped.returncode == 0, "replay into a pipe exited %s" % piped.returncode)
pipe_text = piped.stderr.decode("utf-8", "replace")
check("\r" not in pipe_text and "ETA" not in pipe_text and "\x1b" not in pipe_text,
      "progress written to a pipe: %r" % pipe_text[:300])
check("replayed 4000 frames" in pipe_text, "no summary: %r" % pipe_text)
with open(csv_tty, "rb") as a, open(csv_pipe, "rb") as b:
    check(a.read() == b.read(), "the CSV differs with and without a terminal")

for f in failures:
    print("FAILED:", f)
print("%d progress lines in %.1f s" % (len(lines), elapsed))
sys.exit(1 if failures else 0)
