"""The type stubs (keypose/__init__.pyi, shipped in the package) describe the module: every public
name, every class's members, and the keyword options with the defaults the module uses."""

import ast
import inspect
import pathlib

import keypose

STUB = pathlib.Path(keypose.__file__).with_name("__init__.pyi")


def stub_tree():
    return ast.parse(STUB.read_text(encoding="utf-8"))


def literal(node):
    return None if node is None else ast.literal_eval(node)


def keyword_defaults(fn):
    args = fn.args
    return {a.arg: literal(d) for a, d in zip(args.kwonlyargs, args.kw_defaults)}


def test_stub_is_shipped_with_the_package():
    assert STUB.is_file()
    assert STUB.with_name("py.typed").is_file()


def test_every_public_name_has_a_stub_and_the_reverse():
    tree = stub_tree()
    stubbed = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    stubbed |= {n.target.id for n in tree.body if isinstance(n, ast.AnnAssign)}
    helpers = {"AudioFacts", "RetimeKnots", "PathLike", "FloatArray", "Names", "PoseSpace", "__all__"}
    assert set(keypose.__all__) == stubbed - helpers


def test_class_members_match():
    for node in stub_tree().body:
        if not isinstance(node, ast.ClassDef) or not hasattr(keypose, node.name) or node.name.endswith("Error"):
            continue
        cls = getattr(keypose, node.name)
        stubbed = {n.name for n in node.body if isinstance(n, ast.FunctionDef)} - {"__init__", "__len__"}
        public = {name for name, _ in inspect.getmembers(cls) if not name.startswith("_")}
        assert stubbed == public, node.name


def test_keyword_defaults_are_the_module_defaults():
    defaults = keypose.analyze_defaults()
    functions = {n.name: n for n in stub_tree().body if isinstance(n, ast.FunctionDef)}
    for name in ("analyze", "analysis"):
        assert keyword_defaults(functions[name]) == defaults, name
    for name in ("read_motion", "prepare", "find_pauses", "track_beats", "select_keyposes", "reduce"):
        stubbed = keyword_defaults(functions[name])
        assert stubbed, name
        assert stubbed == {k: defaults[k] for k in stubbed}, name
        # ... and each function accepts exactly those keywords.
        for option in defaults:
            doc = getattr(keypose, name).__doc__
            assert (f"    {option} = " in doc) == (option in stubbed), (name, option)


def test_docstrings_carry_units():
    assert "metres" in keypose.Motion.positions.__doc__
    assert "Hz" in keypose.Motion.rate_hz.__doc__
    assert "m/s" in keypose.Pauses.energy_global_m_s.__doc__
    assert "window_s = 0.1" in keypose.analyze.__doc__ and ", s" in keypose.analyze.__doc__
    assert "metres" in keypose.BasisResult.error_total_m.__doc__
