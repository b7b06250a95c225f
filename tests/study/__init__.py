"""Tests of the paper's comparison and the fair protocol (hasctl/study/)."""
