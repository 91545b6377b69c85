"""The published schemas of the commands' ``--json`` output (docs/schemas/cli-NAME.json),
for the tests that check output against them."""
import json
from pathlib import Path

import jsonschema

SCHEMAS = Path(__file__).resolve().parents[1] / "docs" / "schemas"


def schema(name):
    """The schema ``cli-NAME.json``, itself checked to be a valid 2020-12 schema."""
    s = json.loads((SCHEMAS / f"cli-{name}.json").read_text())
    jsonschema.Draft202012Validator.check_schema(s)
    return s


def check_schema(name, data):
    """``data`` (a parsed ``--json`` document) against its schema, ``version`` first."""
    assert next(iter(data)) == "version"
    jsonschema.validate(data, schema(name))
    return data
