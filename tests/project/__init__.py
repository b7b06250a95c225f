"""Tests of the repository as a whole: docs, scripts, README, hygiene, typing, the golden master (not a package module)."""
