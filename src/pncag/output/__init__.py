"""What the experiments write: files written whole (:mod:`~pncag.output.files`), summary records and
tables (:mod:`~pncag.output.tables`), figures (:mod:`~pncag.output.figures`) and the traffic engine's
plan views and animations (:mod:`~pncag.output.traffic`)."""

from .files import write_atomic, write_figure_atomic, write_folder_atomic, write_text_atomic
from .tables import (JSON_KEYS, finite_or_none, format_markdown, json_record, machine_description, summary_record,
                     write_tables)

__all__ = ["JSON_KEYS", "finite_or_none", "format_markdown", "json_record", "machine_description", "summary_record",
           "write_atomic", "write_figure_atomic", "write_folder_atomic", "write_tables", "write_text_atomic"]
