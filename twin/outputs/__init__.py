"""Outputs: CSV, JSON, plots and rerun recordings, each written whole or not at all."""

from twin.outputs.files import NonFiniteError, atomic_path, write_bytes, write_csv, write_json

__all__ = ["NonFiniteError", "atomic_path", "write_bytes", "write_csv", "write_json"]
