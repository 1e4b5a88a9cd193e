"""The load stage: files -> graph -> world -> processes -> `ProcessModel`."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path

from compiler.model import ProcessModel
from compiler.owls import normalize, read_processes
from compiler.rdf import read_graph, vocabulary_graph
from compiler.world import build_world

log = logging.getLogger(__name__)


def load(paths: Sequence[str | Path]) -> ProcessModel:
    """Read OWL-S files and folders plus the extension vocabulary into one ProcessModel."""
    graph, files = read_graph(paths)
    graph += vocabulary_graph()
    graph, version = normalize(graph)
    world = build_world(graph)
    processes = read_processes(graph, world)
    processes = dict(sorted(processes.items()))  # independent of hash order
    model = ProcessModel(processes=processes, world=world, sources=files, owls_version=version)
    log.info("%d files, %d atomic + %d composite processes, %d robots, %d locations",
             len(files), len(model.atomic), len(model.composite), len(world.robots),
             len(world.locations))
    return model
