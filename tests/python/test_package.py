"""The package: built-ins, the typing stubs (in step with the code), the examples."""

import ast
import inspect
import subprocess
import sys

import numpy as np
import pytest

import lumos
from lumos import _lumos
from conftest import ROOT

PACKAGE = ROOT / "python" / "lumos"


def test_the_builtins_are_the_clis(cli, tmp_path):
    assert lumos.builtins() == cli("scenes", cwd=tmp_path).stdout.split()
    for name in lumos.builtins():
        d = lumos.builtin(name)
        assert {"film", "camera"} <= set(d)
    # Each call is a new dict to modify.
    d = lumos.builtin("cornell-box")
    d["film"]["width"] = 1
    assert lumos.builtin("cornell-box")["film"]["width"] == 256


def test_json_numbers_are_the_ones_serde_json_reads():
    # -0 is a float in serde_json (the CLI's parser) and a plain 0 in Python's json.
    assert str(_lumos.parse_int("-0")) == "-0.0" and _lumos.parse_int("7") == 7
    assert _lumos.parse_int("18446744073709551616") == 18446744073709551616.0
    assert _lumos.parse_float("0.1") == 0.1
    with pytest.raises(ValueError, match="out of range"):
        _lumos.parse_float("1e999")


def stub_functions(stub):
    """{qualified name: (parameter names, docstring)} of the functions and methods in a stub."""
    out = {}

    def visit(body, prefix):
        for node in body:
            if isinstance(node, ast.ClassDef) and not (node.name.startswith("_") and not prefix):
                doc = ast.get_docstring(node)
                if doc:
                    out[prefix + node.name] = (None, doc)
                visit(node.body, prefix + node.name + ".")
            elif isinstance(node, ast.FunctionDef) and ast.get_docstring(node):
                a = node.args
                names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
                if a.vararg:
                    names.append("*" + a.vararg.arg)
                if a.kwarg:
                    names.append("**" + a.kwarg.arg)
                out.setdefault(prefix + node.name, ([n for n in names if n not in ("self", "cls")], ast.get_docstring(node)))

    visit(ast.parse(stub.read_text()).body, "")
    return out


def runtime(module, name):
    obj = module
    for part in name.split("."):
        obj = inspect.getattr_static(obj, part) if inspect.isclass(obj) else getattr(obj, part)
    if isinstance(obj, (staticmethod, classmethod)):
        return obj.__func__
    return obj.fget if isinstance(obj, property) else obj


@pytest.mark.parametrize("module, stub", [(lumos, PACKAGE / "__init__.pyi"), (_lumos, PACKAGE / "_lumos.pyi")], ids=["lumos", "_lumos"])
def test_the_stubs_document_every_function_as_the_code_does(module, stub):
    functions = stub_functions(stub)
    public = [n for n in dir(module) if callable(getattr(module, n)) and not n.startswith("_")]
    for name in public:
        assert name in functions, f"{stub.name} documents {name}"
    for name, (params, doc) in functions.items():
        obj = runtime(module, name)
        assert inspect.getdoc(obj) == doc, f"{stub.name}: the docstring of {name} is the code's"
        if params is not None and inspect.isfunction(obj):
            sig = inspect.signature(obj)
            names = [("*" if p.kind == p.VAR_POSITIONAL else "**" if p.kind == p.VAR_KEYWORD else "") + p.name for p in sig.parameters.values()]
            assert [n for n in names if n not in ("self", "cls")] == params, f"{stub.name}: the parameters of {name}"
        elif params is not None and getattr(obj, "__text_signature__", None):
            text = obj.__text_signature__.strip("()").replace("$self", "").replace("$module", "")
            names = [p.split("=")[0].strip() for p in text.split(",") if p.strip() and p.strip() != "/"]
            assert names == params, f"{stub.name}: the parameters of {name}"
    assert module.__doc__ and inspect.cleandoc(module.__doc__) == ast.get_docstring(ast.parse(stub.read_text()))


def test_the_python_tour_runs(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "examples" / "python_tour.py"), str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "rendered (128, 128, 3)" in r.stdout
    exr = lumos.read(tmp_path / "cornell.exr")
    assert exr.shape == (128, 128, 3) and 0.05 < float(np.mean(exr)) < 1
    assert (tmp_path / "cornell-edited.png").read_bytes().startswith(b"\x89PNG")
