"""Tests of the Monte Carlo and Sobol' studies (hasctl/montecarlo/)."""
