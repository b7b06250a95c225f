"""Tests of the command line (hasctl/commands/)."""
