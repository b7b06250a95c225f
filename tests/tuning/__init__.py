"""Tests of the tuning (hasctl/tuning/)."""
