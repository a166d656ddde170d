"""Checks of the session header (docs/recording-format.md, "Session header"), as
core/recording/recording_format.cpp's header_from_json does. The header stays a plain dict:
keys a newer writer adds (the effective configuration, versions, ...) are kept and ignored
here."""
import math

from .records import MAX_SIDE_PX, MAX_TRUTH_VALUES, SessionError

_CAMERA_NUMBERS = ("fx", "fy", "cx", "cy", "k1", "k2", "k3", "p1", "p2", "depth_unit_mm")


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _check_camera(camera, fail):
    if not isinstance(camera, dict):
        fail("camera is missing" if camera is None else "camera must be an object")
    for key in ("width", "height"):
        value = camera.get(key)
        if not isinstance(value, int) or isinstance(value, bool) or not 1 <= value <= MAX_SIDE_PX:
            fail(f"camera.{key} = {value!r} must be an integer 1..{MAX_SIDE_PX}")
    for key in _CAMERA_NUMBERS:
        if not _is_number(camera.get(key)):
            fail(f"camera.{key} is missing or not a finite number" if key in camera else f"camera.{key} is missing")
    for key in ("fx", "fy", "depth_unit_mm"):
        if camera[key] <= 0:
            fail(f"camera.{key} = {camera[key]!r} must be > 0")
    if camera.get("depth_kind") not in ("radial", "z"):
        fail(f"camera.depth_kind {camera.get('depth_kind')!r} is not \"radial\" or \"z\"")
    modulation = camera.get("modulation_hz")
    if modulation is not None and not (_is_number(modulation) and modulation > 0):
        fail(f"camera.modulation_hz = {modulation!r} must be a number > 0 or null")


def check_header(header, path):
    """Raises SessionError naming the key when header is not a version-1 session header."""
    def fail(problem):
        raise SessionError(f"{path}: session header at offset 12: {problem}")

    version = header.get("format_version")
    if version is None:
        fail("format_version is missing")
    if not isinstance(version, int) or isinstance(version, bool) or version != 1:
        fail(f"format_version {version!r} is not supported (this reader reads version 1)")
    for key in ("created_utc", "room_id"):
        if key in header and not isinstance(header[key], str):
            fail(f"{key} must be a string")
    source = header.get("source", {})
    if not isinstance(source, dict) or any(not isinstance(source.get(k, ""), str)
                                           for k in ("kind", "model", "serial", "notes")):
        fail("source must be an object of strings kind, model, serial, notes")
    _check_camera(header.get("camera"), fail)
    rate = header.get("frame_rate_hz")
    if not (_is_number(rate) and rate > 0):
        fail(f"frame_rate_hz = {rate!r} must be a number > 0" if "frame_rate_hz" in header
             else "frame_rate_hz is missing")
    channels = header.get("truth_channels", [])
    if not isinstance(channels, list) or not all(isinstance(c, str) for c in channels):
        fail("truth_channels must be an array of strings")
    if len(channels) > MAX_TRUTH_VALUES:
        fail(f"truth_channels has {len(channels)} names, over the limit of {MAX_TRUTH_VALUES}")
