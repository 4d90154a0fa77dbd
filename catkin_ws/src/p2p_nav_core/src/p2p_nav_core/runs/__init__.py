"""Runs: field logs and bags read as runs, and their cross-track evaluation against a track."""
