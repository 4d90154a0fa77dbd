"""NTRIP client: RTCM 3 corrections from a caster to a receiver on serial or TCP."""
