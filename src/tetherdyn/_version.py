"""The package version, in a module of its own so that the lowest layer (files) can stamp it
into outputs without importing the package's public API."""

__version__ = "0.1.0"
