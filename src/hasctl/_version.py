"""The package's version, in the foundation layer so that any module may read it."""

__version__ = "0.1.0.dev0"
