"""Datasets in the LeRobot v3.0 layout: `DatasetWriter` records episode by episode (atomically), `DatasetReader`
is what training and evaluation read. See docs/TEAM_NOTES.md for the feature names."""

from factr_api.data.reader import DatasetReader
from factr_api.data.writer import DatasetWriter

__all__ = ["DatasetReader", "DatasetWriter"]
