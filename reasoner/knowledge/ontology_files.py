"""Where the packaged ontology's files are: the ``ontology/`` folder and the names of its files.

Every module that reads or writes them takes these names from here (the
generator, the OWL adapter, the naming of activity classes), so none of them
needs another's code to find a file.

>>> (ontology_dir() / CORE_TTL).name
'vrdemo.ttl'
"""
from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["ontology_dir", "CORE_TTL", "CORE_OWL", "ACTIVITIES_OWL"]

#: The core ontology in Turtle (the source), in RDF/XML (for owlready2), and the generated activities.
CORE_TTL = "vrdemo.ttl"
CORE_OWL = "vrdemo.owl"
ACTIVITIES_OWL = "activities.owl"


def ontology_dir() -> Path:
    """The packaged ``ontology/`` folder (``vrdemo.ontology``)."""
    return Path(str(resources.files("vrdemo.ontology")))
