"""Every public callable is documented (python-control's docstrings_test, in small)."""

import importlib
import inspect
import pkgutil

import buoyland


def public_objects():
    for mod in pkgutil.walk_packages(buoyland.__path__, "buoyland."):
        module = importlib.import_module(mod.name)
        for name in getattr(module, "__all__", []):
            obj = getattr(module, name)
            if callable(obj) and not isinstance(obj, int):
                yield f"{mod.name}.{name}", obj


def test_public_callables_have_docstrings():
    missing = [name for name, obj in public_objects() if not (inspect.getdoc(obj) or "").strip()]
    assert not missing, f"undocumented: {missing}"


def test_documented_parameters_exist():
    """Where a docstring has a numpydoc Parameters section, it names every argument."""
    bad = []
    for name, obj in public_objects():
        doc = inspect.getdoc(obj) or ""
        if "Parameters\n----------" not in doc:
            continue
        target = getattr(obj, "py_func", obj)
        if inspect.isclass(target):
            target = target.__init__
        try:
            params = inspect.signature(target).parameters
        except (TypeError, ValueError):
            continue
        section = doc.split("Parameters\n----------", 1)[1].split("\nReturns\n", 1)[0]
        names = {
            part.strip()
            for line in section.splitlines()
            if line and not line[0].isspace()
            for part in line.split(" : ")[0].split(",")
        }
        for p in params:
            if p in ("self", "cls") or p.startswith("_"):
                continue
            if p not in names:
                bad.append(f"{name}({p})")
    assert not bad, f"arguments missing from Parameters sections: {bad}"
