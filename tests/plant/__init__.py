"""Tests of the plant model (hasctl/plant/)."""
