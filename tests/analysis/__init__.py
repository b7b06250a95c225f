"""Tests of the linear and frequency-domain analyses (hasctl/analysis/)."""
