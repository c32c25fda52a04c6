"""The type stubs shipped in the package declare every public name of glvl._core and its classes,
and nothing that is not there, so the hand-written stubs cannot drift from the bindings."""

import ast
import pathlib
from typing import Dict

import glvl
from glvl import _core

STUB = pathlib.Path(_core.__file__).with_name("_core.pyi")


def declared_names(body) -> dict:
    """{name: ast node} of the functions, classes and annotated or assigned names in `body`."""
    names: Dict[str, ast.stmt] = {}
    for node in body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names[node.name] = node
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names[node.target.id] = node
        elif isinstance(node, ast.Assign):
            names.update({t.id: node for t in node.targets if isinstance(t, ast.Name)})
    return names


def public(names) -> set:
    return {name for name in names if not name.startswith("_")}


def test_the_stub_and_the_typed_marker_ship_beside_the_module():
    assert STUB.is_file()
    assert STUB.with_name("py.typed").is_file()


def test_every_public_name_of_the_module_is_in_the_stub_and_back():
    stub = declared_names(ast.parse(STUB.read_text()).body)
    assert public(dir(_core)) - public(stub) == set(), "bound but missing from _core.pyi"
    assert public(stub) - public(dir(_core)) == set(), "in _core.pyi but not bound"
    assert "__version__" in stub


def test_every_public_member_of_each_class_is_in_the_stub_and_back():
    stub = declared_names(ast.parse(STUB.read_text()).body)
    for name in public(dir(_core)):
        bound = getattr(_core, name)
        if not isinstance(bound, type):
            assert isinstance(stub[name], ast.FunctionDef), f"{name} is a function"
            continue
        assert isinstance(stub[name], ast.ClassDef), f"{name} is a class"
        members = public(declared_names(stub[name].body))
        assert public(vars(bound)) - members == set(), f"{name}: missing from _core.pyi"
        assert members - public(vars(bound)) == set(), f"{name}: in _core.pyi but not bound"


def test_the_package_re_exports_the_module():
    exported = set(glvl.__all__)
    # The registry functions are reached through glvl.registry.
    assert public(dir(_core)) - {"registered_names", "registered_description"} | {
        "registry"
    } == exported
    assert all(hasattr(glvl, name) for name in exported)
    assert glvl.__version__ == _core.__version__
