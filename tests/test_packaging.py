"""Every data file inside a package ships with it: a pip install (not an editable one) copies
only the files ``[tool.setuptools.package-data]`` names, so a file it misses works here and
fails on a user's machine."""
import fnmatch
import os
import tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGES = ("ernest", "baufix_kb", "furniture_kb", "knowledge_bases")


def _package_data():
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as f:
        return tomllib.load(f)["tool"]["setuptools"]["package-data"]


def _covered(path: str, package_data) -> bool:
    """Whether ``path`` (relative to the repository, '/'-separated) matches a pattern of the
    package (``a.b`` is the directory ``a/b``) it lies in."""
    for package, patterns in package_data.items():
        top = package.replace(".", "/") + "/"
        if path.startswith(top):
            rel = path[len(top):]
            if any(fnmatch.fnmatch(rel, p) and rel.count("/") == p.count("/") for p in patterns):
                return True
    return False


def test_package_data_covers_every_data_file():
    data = _package_data()
    missing = []
    for package in PACKAGES:
        for dirpath, dirnames, files in os.walk(os.path.join(ROOT, package)):
            dirnames[:] = [d for d in dirnames if d != "__pycache__"]
            for name in files:
                if name.endswith((".py", ".pyc")):
                    continue
                path = os.path.relpath(os.path.join(dirpath, name), ROOT).replace(os.sep, "/")
                if not _covered(path, data):
                    missing.append(path)
    assert not missing, f"not in [tool.setuptools.package-data]: {missing}"


def test_the_check_sees_a_missing_pattern():
    assert _covered("baufix_kb/temporal/actions.yaml", {"baufix_kb.temporal": ["*.yaml"]})
    assert not _covered("baufix_kb/temporal/actions.yaml", {"baufix_kb": ["*.yaml"]})
