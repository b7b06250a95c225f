"""Tests of the report writers and figures (hasctl/report/)."""
