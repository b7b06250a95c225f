"""Tests of the simulation engine (hasctl/simulation/)."""
