"""NTRIP corrections: RTCM 3 framing (rtcm) and the NTRIP client protocol (client)."""
