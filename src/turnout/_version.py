"""The installed package's version, for the files turnout writes (a base module: importable from
every stage, where ``from turnout import __version__`` would import the façade on top)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("turnout")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"
