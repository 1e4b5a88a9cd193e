"""Load OWL-S and world ontologies into the intermediate model; compile it to unified-planning."""

__version__ = "0.1.0"
