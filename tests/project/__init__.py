"""Tests of the repository as a whole (not one module): docs, scripts, README, hygiene,
typing, the import graph, the golden master."""
