"""Scenarios: the paper's Cases I-III and TOML scenario files."""

from . import cases, files, model

__all__ = ["cases", "files", "model"]
