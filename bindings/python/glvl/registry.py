"""The plugin registries: the names a config's detector, matcher and retriever blocks can give.

    glvl.registry.detectors()              # ['orb', 'sift']
    glvl.registry.description("detector", "sift")

Plugins register by name in C++ (RegisterBuiltinPlugins() runs when glvl is imported).
"""

from typing import Dict, List

from glvl import _core

KINDS = ("detector", "matcher", "retriever")


def detectors() -> List[str]:
    """Registered local-feature detectors (a config's ``detector: {name: ...}``), sorted."""
    return _core.registered_names("detector")


def matchers() -> List[str]:
    """Registered descriptor matchers (``matcher: {name: ...}``), sorted."""
    return _core.registered_names("matcher")


def retrievers() -> List[str]:
    """Registered global-descriptor retrievers (``retriever: {name: ...}``), sorted."""
    return _core.registered_names("retriever")


def description(kind: str, name: str) -> str:
    """One-line description of plugin ``name`` of ``kind`` ('detector', 'matcher', 'retriever').

    Raises ValueError for an unknown kind or name (the message lists the registered names).
    """
    return _core.registered_description(kind, name)


def describe() -> Dict[str, Dict[str, str]]:
    """Every registered plugin: {kind: {name: description}}."""
    return {
        kind: {
            name: _core.registered_description(kind, name) for name in _core.registered_names(kind)
        }
        for kind in KINDS
    }
