"""The hold reasons of a decision: bit values and names (docs/signals.md, "Hold reasons";
core/gating/hold_reasons.hpp). Bit values never change."""

HOLD_NAMES = (
    "not_armed", "no_fresh_frame", "no_couch", "no_patient", "out_of_window", "learning", "low_quality",
    "camera_fault", "frame_gap", "watchdog", "shutting_down", "couch_moved", "irregular", "baseline_drift",
    "processing_overrun", "recording_failed", "duplicate_daemon", "requalifying",
    "no_baseline", "settling", "hold_time_exceeded", "taking_reference",
)


def hold_name(bit):
    """The name of hold bit number bit (0-based); an unknown bit as "bit<n>", as respgated writes it."""
    return HOLD_NAMES[bit] if 0 <= bit < len(HOLD_NAMES) else f"bit{bit}"


def hold_names(mask):
    """The names of the bits set in mask, lowest first; ["none"] for 0."""
    names = [hold_name(b) for b in range(int(mask).bit_length()) if mask >> b & 1]
    return names or ["none"]
