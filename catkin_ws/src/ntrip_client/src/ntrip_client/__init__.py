"""NTRIP client: RTCM 3 corrections from a caster to a GNSS receiver that does not fetch its own (serial or TCP)."""
