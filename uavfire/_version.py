"""The package version, in a module of its own: every module may read it without importing the package's API."""

__version__ = "0.1.0"
