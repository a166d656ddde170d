#!/usr/bin/env python3
"""Fault driver of the multi-host test (run_network_faults.sh sets up the namespaces).

  faults.py write-config --room R --out F --record-dir D [--arm-at-start] [--unplug-file P]
  faults.py run      (environment: NET_RUN, NET_WORK, NET_BIN, NET_REPS, RESPGATE_NET_FAULTS)

`run` starts room1's daemon on host d1, has the console (host c1) arm it, and repeats each
fault NET_REPS times back to back: wait until the LINAC's permit has been ON for a moment,
inject, hold the fault, heal, and go on. Every injection and healing is written to
events.jsonl with its time on CLOCK_MONOTONIC (time.monotonic_ns(), the clock every
namespace shares with respgate-linac's mono_ns=). The analysis is analyse_faults.py's.
"""
import json
import os
import re
import signal
import subprocess
import sys
import time

RATE_BPM = 25.0           # fast phantom: a breathing period of 2.4 s keeps the test short
HOLD_S = 1.0              # how long a fault lasts (several deadlines, under a breathing period)
LOSSY_HOLD_S = 2.0        # loss: long enough for 40 decisions to cross the lossy path
DELAY_HOLD_S = 4.0        # delay: longer than a breathing cycle, so a permit that followed the
                          # delayed decisions would be seen (and re-qualification could finish)
ENABLE_TIMEOUT_S = 15.0   # waiting longer for the permit to come back counts as "not re-enabled"
ON_SETTLE_S = 0.1         # inject this long after the permit came on (it is then on for ~1 s)

ADDR = {"d1": "10.99.0.11", "l1": "10.99.0.12", "c1": "10.99.0.13", "mon": "10.99.0.14", "d2": "10.99.0.15"}
FAULTS = ["kill", "stop", "link", "loss", "delay", "partition", "unplug"]


def daemon_config(room, record_dir, arm_at_start, unplug_file):
    lines = [
        "[daemon]", f'room_id = "{room}"', "realtime = false", "status_period_ms = 500",
        "couch_check_period_s = 600.0",  # the periodic couch re-check is not what this test is about
        "[recording]", f'directory = "{record_dir}"', "frames = true",
        # 128x128 is the smallest image on which the couch is found reliably; the abdomen's
        # surrogate (its plane's mean rise) is then about a sixth of the crest's 12 mm, and the
        # window covers the lower part of the breath, so that the permit follows the breathing.
        "[sim]", "width = 128", "height = 128", f"rate_bpm = {RATE_BPM}", "abdomen_amplitude_mm = 12.0",
        "[gate]", "required_regular_cycles = 1", "window_lower = -1.0", "window_upper = 0.8",
        f"arm_at_start = {'true' if arm_at_start else 'false'}",
    ]
    if unplug_file:
        lines.insert(lines.index("[gate]"), f'unplug_file = "{unplug_file}"')
    return "\n".join(lines) + "\n"


def mono_ns():
    return time.monotonic_ns()


class Net:
    def __init__(self):
        self.run = os.environ["NET_RUN"]
        self.work = os.environ["NET_WORK"]
        self.bin = os.environ["NET_BIN"]

    def ns(self, host):
        return f"{self.run}-{host}"

    def uri(self, host):
        with open(os.path.join(self.work, f"uri-{host}")) as f:
            return f.read().strip()

    def cmd(self, host, argv):
        return ["ip", "netns", "exec", self.ns(host), "env", f"CYCLONEDDS_URI={self.uri(host)}",
                "RESPGATE_DDS_DOMAIN=0"] + argv

    def sh(self, *argv):
        subprocess.run(list(argv), check=True, stdout=subprocess.DEVNULL)

    def nft(self, host, script):
        subprocess.run(["ip", "netns", "exec", self.ns(host), "nft", "-f", "-"], input=script.encode(), check=True)


class Linac:
    """Follows respgate-linac's log: the permit's transitions with their mono_ns."""

    def __init__(self, path):
        self.path = path
        self.offset = 0
        self.permit = False
        self.since_ns = 0
        self.partial = ""

    def poll(self):
        with open(self.path) as f:
            f.seek(self.offset)
            text = f.read()
            self.offset = f.tell()
        text = self.partial + text
        lines = text.split("\n")
        self.partial = lines.pop()
        for line in lines:
            if "mono_ns=" not in line or "permit=" not in line:
                continue
            fields = dict(tok.split("=", 1) for tok in line.split() if "=" in tok)
            self.permit = fields["permit"] == "ON"
            self.since_ns = int(fields["mono_ns"])

    def wait_on(self, timeout_s):
        """Waits until the permit has been ON for ON_SETTLE_S; returns False on timeout."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            self.poll()
            if self.permit and mono_ns() - self.since_ns >= ON_SETTLE_S * 1e9:
                return True
            time.sleep(0.005)
        return False


class Driver:
    def __init__(self):
        self.net = Net()
        self.work = self.net.work
        self.reps = int(os.environ.get("NET_REPS", "20"))
        wanted = os.environ.get("RESPGATE_NET_FAULTS", "")
        self.faults = [f for f in wanted.split(",") if f] or FAULTS
        self.events = open(os.path.join(self.work, "events.jsonl"), "a")
        self.linac = Linac(os.path.join(self.work, "linac.log"))
        self.unplug_file = os.path.join(self.work, "camera-unplugged")
        self.record_dir = os.path.join(self.work, "sessions-d1")
        os.makedirs(self.record_dir, exist_ok=True)
        printed = subprocess.run([os.path.join(self.net.bin, "daemon/respgated/respgated"), "--print-config"],
                                 capture_output=True, text=True).stdout
        self.unplug_supported = re.search(r"^unplug_file\s*=", printed, re.M) is not None  # [sim] unplug_file
        self.config = os.path.join(self.work, "room1.toml")
        with open(self.config, "w") as f:
            f.write(daemon_config("room1", self.record_dir, False, self.unplug_file if self.unplug_supported else None))
        self.daemon = None
        self.daemon_log = open(os.path.join(self.work, "daemon-room1.log"), "a")
        self.delay_proc = None

    def event(self, **kv):
        self.events.write(json.dumps(kv) + "\n")
        self.events.flush()

    # ---- room1's daemon and its console ----
    def start_daemon(self):
        argv = self.net.cmd("d1", [os.path.join(self.net.bin, "daemon/respgated/respgated"), "--config", self.config])
        self.daemon = subprocess.Popen(argv, stdout=self.daemon_log, stderr=subprocess.STDOUT)
        self.event(kind="daemon_start", t_ns=mono_ns(), pid=self.daemon.pid)

    def arm(self):
        """The console host arms room1 over the network; retried while the daemon starts."""
        ctl = os.path.join(self.net.bin, "daemon/respgatectl/respgatectl")
        for _ in range(10):
            r = subprocess.run(self.net.cmd("c1", [ctl, "--room", "room1", "arm", "--timeout", "3"]),
                               capture_output=True, text=True)
            if r.returncode == 0:
                self.event(kind="armed", t_ns=mono_ns())
                return True
            time.sleep(0.3)
        print(f"faults: the console could not arm room1: {r.stdout.strip()} {r.stderr.strip()}", file=sys.stderr)
        return False

    def recover(self):
        """The permit did not come back: a fresh daemon (a new writer, learning anew), so that
        the next faults are measured from a working system again."""
        print("faults: the permit did not come back within the timeout; restarting room1's daemon", flush=True)
        self.stop_daemon()
        self.start_daemon()
        self.arm()
        self.linac.wait_on(ENABLE_TIMEOUT_S)

    def stop_daemon(self):
        if self.daemon and self.daemon.poll() is None:
            os.kill(self.daemon.pid, signal.SIGCONT)
            self.daemon.terminate()
            try:
                self.daemon.wait(5)
            except subprocess.TimeoutExpired:
                self.daemon.kill()
                self.daemon.wait()

    # ---- faults: inject() returns when the fault is in effect for the LINAC host (signals: at
    # once; rules and links: when the command that installs them returned); heal() restores ----
    def inject(self, fault):
        n = self.net
        if fault == "kill":
            os.kill(self.daemon.pid, signal.SIGKILL)
        elif fault == "stop":
            os.kill(self.daemon.pid, signal.SIGSTOP)
        elif fault == "link":
            n.sh("ip", "-n", n.ns("br"), "link", "set", "p-l1", "down")
        elif fault == "loss":
            n.nft("l1", "table inet rgloss {\n"
                        " chain in { type filter hook input priority 0; numgen random mod 100 < 30 drop; }\n"
                        " chain out { type filter hook output priority 0; numgen random mod 100 < 30 drop; }\n}\n")
        elif fault == "delay":
            n.sh("ip", "netns", "exec", n.ns("l1"), "iptables", "-I", "INPUT", "-i", "eth0", "-j", "NFQUEUE",
                 "--queue-num", "7")
        elif fault == "partition":
            far = "{ " + ", ".join(ADDR[h] for h in ("d1", "c1", "d2")) + " }"
            for host in ("l1", "mon"):  # l1 first: the time taken is when l1 is cut off
                n.nft(host, f"table inet rgpart {{\n"
                            f" chain in {{ type filter hook input priority 0; ip saddr {far} drop; }}\n"
                            f" chain out {{ type filter hook output priority 0; ip daddr {far} drop; }}\n}}\n")
                if host == "l1":
                    t_effect = mono_ns()
            return t_effect
        elif fault == "unplug":
            open(self.unplug_file, "w").close()
        return mono_ns()

    def heal(self, fault):
        """Restores; returns the moment the LINAC's path may be whole again: the signal or the
        restart for the daemon, the start of the command that undoes the fault at the LINAC host
        otherwise (a rule is gone before its command returns)."""
        n = self.net
        if fault == "kill":
            self.daemon.wait()
            t = mono_ns()
            self.start_daemon()
            self.arm()
            return t
        if fault == "stop":
            t = mono_ns()
            os.kill(self.daemon.pid, signal.SIGCONT)
            return t
        if fault == "partition":
            n.sh("ip", "netns", "exec", n.ns("mon"), "nft", "delete", "table", "inet", "rgpart")
        t = mono_ns()
        if fault == "link":
            n.sh("ip", "-n", n.ns("br"), "link", "set", "p-l1", "up")
        elif fault == "loss":
            n.sh("ip", "netns", "exec", n.ns("l1"), "nft", "delete", "table", "inet", "rgloss")
        elif fault == "delay":
            n.sh("ip", "netns", "exec", n.ns("l1"), "iptables", "-D", "INPUT", "-i", "eth0", "-j", "NFQUEUE",
                 "--queue-num", "7")
        elif fault == "partition":
            n.sh("ip", "netns", "exec", n.ns("l1"), "nft", "delete", "table", "inet", "rgpart")
        elif fault == "unplug":
            os.unlink(self.unplug_file)
        return t

    def start_delay(self):
        here = os.path.dirname(os.path.abspath(__file__))
        log = open(os.path.join(self.work, "nfq-delay.log"), "a")
        self.delay_proc = subprocess.Popen(["ip", "netns", "exec", self.net.ns("l1"), sys.executable,
                                            os.path.join(here, "nfq_delay.py"), "--queue", "7", "--delay-ms", "200"],
                                           stdout=log, stderr=subprocess.STDOUT)
        # It is bound to its queue once it says so; only then may packets be queued to it.
        end = time.monotonic() + 15
        while time.monotonic() < end and self.delay_proc.poll() is None:
            with open(os.path.join(self.work, "nfq-delay.log")) as f:
                if "every packet held" in f.read():
                    return True
            time.sleep(0.1)
        print("faults: nfq_delay.py did not start (see nfq-delay.log)", file=sys.stderr)
        return False

    def run(self):
        self.start_daemon()
        if not self.arm():
            return 1
        if not self.linac.wait_on(60):
            print("faults: the permit never came on after the start", file=sys.stderr)
            return 1
        for fault in self.faults:
            if fault == "unplug" and not self.unplug_supported:
                self.event(kind="unsupported", fault=fault, why="respgated has no sim.unplug_file key")
                print("faults: unplug: skipped, respgated has no sim.unplug_file key")
                continue
            if fault == "delay" and not self.start_delay():
                self.event(kind="unsupported", fault=fault, why="the NFQUEUE delay program did not start")
                continue
            hold = {"loss": LOSSY_HOLD_S, "delay": DELAY_HOLD_S}.get(fault, HOLD_S)
            failures = 0
            start = time.monotonic()
            for rep in range(self.reps):
                if not self.linac.wait_on(ENABLE_TIMEOUT_S):
                    self.event(kind="no_enable", fault=fault, rep=rep, t_ns=mono_ns())
                    failures += 1
                    self.recover()
                    if failures >= 2:  # the permit does not come back: further repetitions measure nothing
                        print(f"faults: {fault}: the permit did not come back twice; stopping this fault")
                        break
                    continue
                t_start = mono_ns()
                t_inject = self.inject(fault)
                if fault in ("kill", "stop"):
                    t_inject = t_start
                self.event(kind="inject", fault=fault, rep=rep, t_ns=t_inject, t_command_ns=t_start)
                time.sleep(hold)
                t_heal = self.heal(fault)
                self.event(kind="heal", fault=fault, rep=rep, t_ns=t_heal, t_healed_ns=mono_ns())
            # the permit back once more, so that the last repetition's re-enable is measured too
            if not self.linac.wait_on(ENABLE_TIMEOUT_S):
                self.event(kind="no_enable", fault=fault, rep=self.reps, t_ns=mono_ns())
                self.recover()
            self.event(kind="fault_done", fault=fault, t_ns=mono_ns())
            print(f"faults: {fault}: done in {time.monotonic() - start:.0f} s", flush=True)
            if fault == "delay" and self.delay_proc:
                self.delay_proc.terminate()
                self.delay_proc.wait()
        self.stop_daemon()
        self.event(kind="end", t_ns=mono_ns())
        return 0


def main():
    if len(sys.argv) >= 2 and sys.argv[1] == "write-config":
        import argparse
        p = argparse.ArgumentParser()
        p.add_argument("cmd")
        p.add_argument("--room", required=True)
        p.add_argument("--out", required=True)
        p.add_argument("--record-dir", required=True)
        p.add_argument("--arm-at-start", action="store_true")
        a = p.parse_args()
        with open(a.out, "w") as f:
            f.write(daemon_config(a.room, a.record_dir, a.arm_at_start, None))
        return 0
    if len(sys.argv) == 2 and sys.argv[1] == "run":
        d = Driver()
        try:
            return d.run()
        finally:
            d.stop_daemon()
            if d.delay_proc and d.delay_proc.poll() is None:
                d.delay_proc.kill()
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
