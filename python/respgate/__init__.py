"""Readers of respgate's files for research: session files (.rgrec, docs/recording-format.md).

    import respgate.session
    s = respgate.session.open("room1_20261222T050000Z.rgrec")
    for frame in s.frames(): ...

Needs numpy only (Debian: python3-numpy).
"""
