"""Every data file inside a package ships with it: a pip install (not an editable one) copies
only the files ``[tool.setuptools.package-data]`` names, so a file it misses works here and
fails on a user's machine."""
import fnmatch
import os
import tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_package_data_covers_every_data_file():
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as f:
        data = tomllib.load(f)["tool"]["setuptools"]["package-data"]
    missing = []
    for package, patterns in data.items():
        top = os.path.join(ROOT, package)
        for dirpath, dirnames, files in os.walk(top):
            dirnames[:] = [d for d in dirnames if d != "__pycache__"]
            for name in files:
                if name.endswith((".py", ".pyc")):
                    continue
                rel = os.path.relpath(os.path.join(dirpath, name), top).replace(os.sep, "/")
                if not any(fnmatch.fnmatch(rel, p) and rel.count("/") == p.count("/")
                           for p in patterns):
                    missing.append(f"{package}/{rel}")
    assert not missing, f"not in package-data: {missing}"


def test_every_package_with_data_is_listed():
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as f:
        data = tomllib.load(f)["tool"]["setuptools"]["package-data"]
    for package in ("ernest", "baufix_kb", "furniture_kb", "knowledge_bases"):
        top = os.path.join(ROOT, package)
        has_data = any(not n.endswith((".py", ".pyc")) for d, _, ns in os.walk(top)
                       if "__pycache__" not in d for n in ns)
        assert not has_data or package in data, package
