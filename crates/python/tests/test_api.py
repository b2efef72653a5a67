"""Docstrings on every public name, and stubs that match the compiled module."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import tomp
import tomp._tomp as ext

STUB = Path(tomp.__file__).with_name("_tomp.pyi")


def public(obj):
    return [n for n in dir(obj) if not n.startswith("_")]


def is_typed_dict(node: ast.ClassDef) -> bool:
    return any(isinstance(b, ast.Name) and b.id == "TypedDict" for b in node.bases)


def typed_dicts() -> dict[str, dict[str, str]]:
    """The stub-only TypedDicts: name -> {key: annotation}."""
    tree = ast.parse(STUB.read_text())
    return {
        node.name: {
            n.target.id: ast.unparse(n.annotation)
            for n in node.body
            if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)
        }
        for node in tree.body
        if isinstance(node, ast.ClassDef) and is_typed_dict(node)
    }


def stub_names():
    tree = ast.parse(STUB.read_text())
    top: dict[str, set[str] | None] = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef) and is_typed_dict(node):
            continue  # types of the stubs only (settings dicts), not in the module
        if isinstance(node, ast.ClassDef):
            top[node.name] = {
                n.name
                for n in node.body
                if isinstance(n, ast.FunctionDef) and not n.name.startswith("__")
            } | {
                n.target.id
                for n in node.body
                if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)
            }
        elif isinstance(node, ast.FunctionDef):
            top[node.name] = None
    return top


def test_every_public_name_has_a_docstring():
    missing = []
    for name in public(ext):
        obj = getattr(ext, name)
        if isinstance(obj, str):
            continue
        if not (obj.__doc__ or "").strip():
            missing.append(name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for attr in public(obj):
                if not (getattr(obj, attr).__doc__ or "").strip():
                    missing.append(f"{name}.{attr}")
    assert missing == []
    for mod in (tomp, tomp.dmp3):
        assert (mod.__doc__ or "").strip()


def test_stubs_match_the_module():
    stubs = stub_names()
    compiled = {n for n in public(ext) if n != "__version__"}
    assert compiled == set(stubs), compiled ^ set(stubs)
    for name, members in stubs.items():
        obj = getattr(ext, name)
        if members is None:
            assert callable(obj)
            continue
        if issubclass(obj, BaseException):
            continue
        have = set(public(obj)) | ({"_rust_timings"} if name == "Planner" else set())
        assert members == have, (name, members ^ have)


def test_a_rust_panic_is_a_runtime_error():
    import pytest

    with pytest.raises(RuntimeError, match=r"internal error in tomp \(Rust panic\): boom"):
        ext._raise_rust_panic("boom")


def test_settings_typed_dicts_have_the_rust_keys(planner, model_path, urdf):
    """The TypedDicts of the stubs name exactly the keys the Rust settings structs serialise
    (what `overlay` accepts), nested dicts included."""
    import numpy as np

    td = typed_dicts()
    dmp = tomp.dmp3.Dmp().settings
    assert set(td["DmpSettings"]) == set(dmp)
    assert set(td["DmpFitSettings"]) == set(dmp["fit"])
    assert set(planner.dmp_settings) == set(dmp)
    plan = planner.settings
    assert set(td["PlanSettings"]) == set(plan)
    assert set(td["OptimalSettings"]) == set(plan["fallback_settings"])
    robot = tomp.Robot.from_urdf(urdf)
    res = tomp.optimal(robot, np.zeros(6), np.full(6, 0.1))
    assert set(td["OptimalSettings"]) == set(res.settings)
    info = planner.info
    assert set(td["ModelInfo"]) - {"components"} <= set(info) <= set(td["ModelInfo"])
    for i in info["inputs"]:
        assert set(td["InputInfo"]) - {"length_scale"} <= set(i) <= set(td["InputInfo"])
    # Every key is accepted back (the defaults round-trip).
    assert tomp.Planner.load(model_path, settings=plan).settings == plan
    assert tomp.dmp3.Dmp(dmp).settings == dmp
