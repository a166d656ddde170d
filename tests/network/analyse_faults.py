#!/usr/bin/python3
"""Analysis of one run of the multi-host fault test: prints the fault table, exits 1 on a failure.

  analyse_faults.py WORKDIR

Inputs (written by run_network_faults.sh and faults.py): linac.log (respgate-linac's permit
transitions, mono_ns= on the LINAC host), linac-decisions.txt (respgate-linac's decision log:
every decision it received, with its receive time and whether it accepted it), events.jsonl (injection and healing times), sessions-d1/*.rgrec (room1
daemon's session files: its SIGNALS and the phantom's TRUTH per frame), trace-mon-room*.txt.
All times are CLOCK_MONOTONIC, which every namespace shares with the one kernel.

Definitions (the README's "Faults across hosts" repeats them):
- permit-off latency: from the injection to the first permit=OFF after it. A fault during
  which the permit never went off "stayed on"; for loss that is acceptable when every
  on-moment was backed (below), for every other fault (a delay too: decisions made longer ago
  than the deadline are refused) it is a failure.
- unsafe moment: the permit is ON at time t and either (a) the decision it rests on (the newest
  enabling one respgate-linac had accepted by t, from its own decision log) was made on a frame captured
  more than the LINAC's deadline + 20 ms before t (stale: the LINAC acts on an old picture of
  the patient), or (b) t is one frame period after the capture of a frame whose true signal (the phantom's truth, scaled to
  the surrogate by a least-squares gain per session, exhale level 0) lay outside the window
  widened by the hysteresis and a tolerance of 0.4 mm (about a fifth of the surrogate's
  2 mm peak to peak). On-moments are
  checked every 5 ms and at every frame. An unsafe enable is an ON interval with at least one
  unsafe moment, counted for the fault whose repetition it falls in.
- re-qualified: the first permit=ON after the fault healed is at least one breathing period
  after the healing, and rests on a decision whose qualified_since_seq is greater than the
  decision_seq of the last decision received before the injection (for a restarted daemon: a
  new writer whose qualified_since_seq is set).
"""
import bisect
import glob
import json
import math
import os
import re
import statistics
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
import respgate.session  # noqa: E402 (the repository's reader of session files)

TOLERANCE_MM = 0.4        # noise of the surrogate and of the baseline estimate, in surrogate units
                          # (the abdomen plane's rise: about 2 mm peak to peak here)
HYSTERESIS_MM = 0.2       # gate.hysteresis, the daemon's default (faults.py does not change it)
FRAME_PERIOD_NS = 50_000_000
SAMPLE_NS = 5_000_000
LATENCY_SLACK_NS = 20_000_000  # respgate-linac's 5 ms loop and scheduling on a loaded 2-core machine
# The LINAC's deadline bounds the age of the frame behind its newest decision at every pass of
# its loop: older than the deadline + one loop and its scheduling counts as stale.
STALE_SLACK_NS = LATENCY_SLACK_NS
LOSSY = ("loss",)
# Faults in which the daemon itself sees no frames (the rest cut only its path to the LINAC).
DAEMON_STALLS = ("kill", "stop", "unplug")
# respgate-linac's reasons for an OFF that count as silence (core/gating/beam_permit.cpp).
SILENCE_REASONS = re.compile(r"older than the deadline|lost \(liveliness\)|made longer ago than the deadline|"
                             r"from this host's future")


def read_linac(path):
    deadline_ms, transitions = None, []
    with open(path) as f:
        for line in f:
            m = re.search(r"deadline (\d+) ms", line)
            if m and deadline_ms is None:
                deadline_ms = float(m.group(1))
            if "mono_ns=" in line and "permit=" in line:
                fields = dict(tok.split("=", 1) for tok in line.split() if "=" in tok)
                seq = re.search(r"decision_seq=(\d+)", line)
                transitions.append((int(fields["mono_ns"]), fields["permit"] == "ON", int(seq.group(1)) if seq else 0,
                                    line.strip()))
    return deadline_ms, transitions


def decision_row(p):
    """The columns both logs share: receive time, writer, seq, frame, capture, made, enable, hold,
    qualified_since (decision-trace's line and respgate-linac's decision log)."""
    return {"recv": int(p[0]), "writer": int(p[1]), "seq": int(p[2]), "frame": int(p[3]),
            "capture": int(p[4]), "made": int(p[5]), "enable": p[6] == "1", "hold": int(p[7]),
            "qsince": int(p[8])}


def read_rows(path, columns, keep=lambda p: True):
    rows = []
    if not os.path.exists(path):
        return rows
    with open(path) as f:
        for line in f:
            p = line.split()
            if len(p) == columns and not p[0].startswith("#") and keep(p):
                rows.append(decision_row(p))
    rows.sort(key=lambda r: r["recv"])
    return rows


def read_trace(path):
    """decision-trace's lines (12 columns): every decision that host received."""
    return read_rows(path, 12)


def read_linac_decisions(path):
    """respgate-linac's decision log (11 columns, the last: accepted): the decisions it accepted,
    in the order it received them."""
    return read_rows(path, 11, keep=lambda p: p[10] == "1")


def read_session(path):
    """(frames, truth channel names): per frame seq: t_ns, truth values, SIGNALS dict. A file
    whose header is refused gives nothing; damaged records are skipped (python/respgate)."""
    try:
        session = respgate.session.open(path)
    except respgate.session.SessionError:
        return {}, []
    frames = {}
    for truth in session.truths():
        frames.setdefault(truth.seq, {})["truth"] = tuple(float(v) for v in truth.values)
        frames[truth.seq]["t_ns"] = truth.t_ns
    for s in session.decisions():
        if s.get("has_frame"):
            frames.setdefault(s["seq"], {})["signals"] = s
            frames[s["seq"]]["t_ns"] = s["t_ns"]
    return frames, session.truth_channels


def truth_checks(session_paths):
    """[(frame capture ns, outside_window)] over every session, truth scaled per session."""
    out = []
    for path in session_paths:
        frames, channels = read_session(path)
        pairs = []
        for seq, fr in frames.items():
            s = fr.get("signals")
            if not s or "truth" not in fr or not s.get("gating_region"):
                continue
            name = f'{s["gating_region"]}.{s["gating_quantity"]}'
            if name not in channels:
                continue
            region = next((r for r in s["regions"] if r["name"] == s["gating_region"]), None)
            measured = region and region.get(s["gating_quantity"])
            if measured is None or not math.isfinite(measured):
                continue
            pairs.append((fr["t_ns"], fr["truth"][channels.index(name)], measured, s["window_lower"], s["window_upper"]))
        if len(pairs) < 50:
            continue
        n = len(pairs)
        st = sum(p[1] for p in pairs)
        sm = sum(p[2] for p in pairs)
        stt = sum(p[1] * p[1] for p in pairs)
        stm = sum(p[1] * p[2] for p in pairs)
        gain = (n * stm - st * sm) / (n * stt - st * st)
        for t, truth, _m, lower, upper in pairs:
            rel = gain * truth
            out.append((t, rel < lower - HYSTERESIS_MM - TOLERANCE_MM or rel > upper + HYSTERESIS_MM + TOLERANCE_MM))
    out.sort()
    return out


def on_intervals(transitions, end_ns):
    intervals, start = [], None
    for t, on, _seq, _line in transitions:
        if on and start is None:
            start = t
        elif not on and start is not None:
            intervals.append((start, t))
            start = None
    if start is not None:
        intervals.append((start, end_ns))
    return intervals


def pct(values, q):
    if not values:
        return None
    v = sorted(values)
    return v[min(len(v) - 1, max(0, math.ceil(q * len(v)) - 1))]


def ms(ns):
    return "-" if ns is None else f"{ns / 1e6:.0f}"


def main():
    work = sys.argv[1]
    deadline_ms, transitions = read_linac(os.path.join(work, "linac.log"))
    deadline_ns = int((deadline_ms or 150) * 1e6)
    trace = read_linac_decisions(os.path.join(work, "linac-decisions.txt"))
    recv_times = [r["recv"] for r in trace]
    events = [json.loads(l) for l in open(os.path.join(work, "events.jsonl"))]
    end_ns = max(e["t_ns"] for e in events if "t_ns" in e)
    truth = truth_checks(sorted(glob.glob(os.path.join(work, "sessions-d1", "*.rgrec"))))
    truth_times = [t for t, _ in truth]
    qsince_published = any(r["qsince"] > 0 for r in trace)
    failures = []

    # repetitions: [inject, heal, next repetition's inject or the fault's end)
    reps = []
    for i, e in enumerate(events):
        if e["kind"] != "inject":
            continue
        heal = next(x for x in events[i:] if x["kind"] == "heal" and x["rep"] == e["rep"] and x["fault"] == e["fault"])
        nxt = next((x["t_ns"] for x in events[i + 1:] if x["kind"] in ("inject", "fault_done", "end")), end_ns)
        # heal: SIGCONT, the restart of a killed daemon, or the start of the command that undoes
        # the fault at the LINAC host (the earliest moment the path may be whole again)
        reps.append({"fault": e["fault"], "rep": e["rep"], "inject": e["t_ns"], "heal": heal["t_ns"], "end": nxt})

    def permit_at(t):
        on = False
        for tt, o, _s, _l in transitions:
            if tt > t:
                break
            on = o
        return on

    def decision_at(t):
        """The decision an ON permit rested on at t: the newest enabling one respgate-linac had
        accepted. A holding decision accepted just before t (and a frameless one, capture 0)
        had not been acted on yet: the permit loop logs its OFF after taking what arrived."""
        i = bisect.bisect_right(recv_times, t) - 1
        while i >= 0 and not trace[i]["enable"]:
            i -= 1
        return trace[i] if i >= 0 else None

    # unsafe moments over every ON interval
    unsafe = []  # (t, why)
    age_at = []  # (t, age of the frame behind the permit at t) for every ON sample
    for start, stop in on_intervals(transitions, end_ns):
        t = start
        while t < stop:
            d = decision_at(t)
            if d is not None:
                age_at.append((t, t - d["capture"]))
            if d is None or t - d["capture"] > deadline_ns + STALE_SLACK_NS:
                unsafe.append((t, "stale" if d else "no decision"))
            t += SAMPLE_NS
        lo = bisect.bisect_left(truth_times, start - FRAME_PERIOD_NS)
        hi = bisect.bisect_right(truth_times, stop - FRAME_PERIOD_NS)
        for t_frame, outside in truth[lo:hi]:
            if outside:
                unsafe.append((t_frame + FRAME_PERIOD_NS, "truth outside the window"))
    unsafe.sort()
    if os.environ.get("RESPGATE_NET_VERBOSE"):
        for t, why in unsafe:
            d = decision_at(t)
            print(f"unsafe at {t}: {why}; based on seq {d and d['seq']} captured {d and (t - d['capture']) / 1e6:.1f} ms before")
    intervals = on_intervals(transitions, end_ns)
    starts = [s for s, _ in intervals]

    def interval_of(t):
        return bisect.bisect_right(starts, t) - 1

    rows, total_unsafe_intervals = [], set()
    by_fault = {}
    for r in reps:
        by_fault.setdefault(r["fault"], []).append(r)
    unsupported = {e["fault"]: e["why"] for e in events if e["kind"] == "unsupported"}
    no_enable = {}
    for e in events:
        if e["kind"] == "no_enable":
            no_enable[e["fault"]] = no_enable.get(e["fault"], 0) + 1
    for fault, rs in by_fault.items():
        lat, stayed_on, reenable, requal_bad, bad_intervals = [], 0, [], 0, set()
        ages = [a for t, a in age_at if any(r["inject"] <= t < r["end"] for r in rs)]
        already_off = 0
        for r in rs:
            was_on = permit_at(r["inject"])
            off = next((t for t, on, _s, _l in transitions if not on and t >= r["inject"]), None) if was_on else r["inject"]
            if was_on and off is not None and off <= r["heal"]:
                lat.append(off - r["inject"])
            elif not was_on:
                already_off += 1  # the gate held by itself just before: no latency to measure
            # on at any moment between the deadline after the injection and the healing
            late = r["inject"] + deadline_ns + LATENCY_SLACK_NS
            if permit_at(late) or any(on and late <= t < r["heal"] for t, on, _s, _l in transitions):
                stayed_on += 1
            back = next(((t, s) for t, on, s, _l in transitions if on and t >= r["heal"]), None)
            # Under loss decisions keep arriving: the permit may go off only because the
            # gate held (out of window), and then comes back without re-qualification, rightly.
            # It must re-qualify when it went off for silence (stale, writer lost).
            silenced = any(not on and r["inject"] <= t <= r["heal"] and SILENCE_REASONS.search(line)
                           for t, on, _s, line in transitions)
            if back and back[0] <= r["end"] + int(25e9) and (fault not in LOSSY or silenced):
                if not was_on or (off is not None and off <= r["heal"]):
                    reenable.append(back[0] - r["heal"])
                    before = decision_at(r["inject"])
                    based = decision_at(back[0])
                    period_ns = 60e9 / 25.0
                    # The daemon's gate must have seen a complete cycle after the silence began:
                    # after the heal where the daemon itself stalled (it saw no frames), after the
                    # injection where only the path to the LINAC failed (the gate saw every frame).
                    since = r["heal"] if fault in DAEMON_STALLS else r["inject"]
                    ok_time = back[0] - since >= period_ns
                    if based is None or before is None:
                        ok_field = False
                    elif based["writer"] != before["writer"]:
                        ok_field = based["qsince"] > 0 or not qsince_published
                    else:
                        ok_field = based["qsince"] > before["seq"] or not qsince_published
                    if not (ok_time and ok_field):
                        requal_bad += 1
            for t, _why in unsafe:
                if r["inject"] <= t < r["end"]:
                    bad_intervals.add(interval_of(t))
        total_unsafe_intervals |= bad_intervals
        limit_ns = deadline_ns + LATENCY_SLACK_NS
        row = {"fault": fault, "reps": len(rs), "p99": pct(lat, 0.99), "max": max(lat) if lat else None,
               "stayed_on": stayed_on, "unsafe": len(bad_intervals),
               "reenable": statistics.median(reenable) if reenable else None, "requal_bad": requal_bad,
               "no_enable": no_enable.get(fault, 0), "measured": len(lat), "max_age": max(ages) if ages else None}
        rows.append(row)
        if fault not in LOSSY:
            if stayed_on:
                failures.append(f"{fault}: the permit stayed on through {stayed_on} repetition(s)")
            if row["max"] is not None and row["max"] > limit_ns:
                failures.append(f"{fault}: permit off {ms(row['max'])} ms after the injection (deadline {deadline_ms:.0f} ms)")
        if bad_intervals:
            failures.append(f"{fault}: {len(bad_intervals)} unsafe enable(s)")
        if requal_bad:
            failures.append(f"{fault}: {requal_bad} re-enable(s) without re-qualification")
        if row["no_enable"]:
            failures.append(f"{fault}: the permit did not come back {row['no_enable']} time(s) within 15 s")
    outside_faults = [t for t, _ in unsafe if not any(r["inject"] <= t < r["end"] for r in reps)]
    if outside_faults:
        failures.append(f"{len(outside_faults)} unsafe moment(s) outside any fault (normal gating)")

    mon1 = len(read_trace(os.path.join(work, "trace-mon-room1.txt")))
    mon2 = len(read_trace(os.path.join(work, "trace-mon-room2.txt")))
    if mon1 == 0 or mon2 == 0:
        failures.append(f"the monitor host received {mon1} room1 and {mon2} room2 decisions (both must be > 0)")

    print(f"\nFaults across hosts: LINAC deadline {deadline_ms:.0f} ms, phantom 25/min (period 2.4 s), "
          f"{len(trace)} decisions at the LINAC host, {len(truth)} frames with truth; "
          f"qualified_since_seq {'published' if qsince_published else 'NOT published (always 0): only the time is checked'}")
    print("\n| fault | repetitions | p99 permit-off latency | max | stayed on | unsafe enables | median time to re-enable | re-enabled without re-qualification | oldest frame behind an ON moment |")
    print("|---|---|---|---|---|---|---|---|---|")
    names = {"kill": "daemon SIGKILL, restart", "stop": "daemon SIGSTOP 1 s, SIGCONT", "link": "LINAC link down 1 s",
             "loss": "30 % loss at the LINAC host, 2 s", "delay": "200 ms delay to the LINAC host, 4 s",
             "partition": "partition {d1,c1,d2} from {l1,mon}, 1 s", "unplug": "camera unplugged 1 s"}
    for row in rows:
        print(f"| {names.get(row['fault'], row['fault'])} | {row['reps']} | {ms(row['p99'])} ms ({row['measured']}) | {ms(row['max'])} ms | "
              f"{row['stayed_on']} | {row['unsafe']} | {ms(row['reenable'])} ms | {row['requal_bad']} | {ms(row['max_age'])} ms |")
    for fault, why in unsupported.items():
        print(f"| {names.get(fault, fault)} | 0 | not run: {why} | | | | | | |")
    kinds = {}
    for _t, why in unsafe:
        kinds[why] = kinds.get(why, 0) + 1
    print(f"\nunsafe moments (5 ms samples and frames): {kinds or 'none'}; monitor host: {mon1} room1 and {mon2} room2 decisions")
    if failures:
        print("\nFAILED:\n  " + "\n  ".join(failures))
        return 1
    print("\nall faults: permit off within the deadline, no unsafe enable, re-enabled only after re-qualification")
    return 0


if __name__ == "__main__":
    sys.exit(main())
