"""The package's version, in a module of its own: read by the package, the batch store's
records and ``keyposes --version`` without importing the package's namespace."""

__version__ = "0.1.0"
