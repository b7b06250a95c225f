"""Tests of the controllers (hasctl/controllers/)."""
