"""The runnable examples in the engine's docstrings (imported as installed, like users do)."""
import doctest
import importlib
import pkgutil

import pytest

import ernest

MODULES = sorted(m.name for m in pkgutil.iter_modules(ernest.__path__) if not m.name.startswith("_"))


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(f"ernest.{name}")
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0
