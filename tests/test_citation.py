"""CITATION.cff is valid Citation File Format 1.2.0 and agrees with pyproject.toml.

Validated against the official CFF 1.2.0 JSON schema vendored in tests/data/ (where it came from
and its licence: tests/data/README.md), the way cffconvert validates: YAML timestamps are read as
strings, as the schema's note to implementers asks, and formats are checked. The `dev` extra
installs jsonschema and pyyaml.
"""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path

import pytest

yaml = pytest.importorskip("yaml", reason="pyyaml is not installed: pip install -e '.[dev]'")
jsonschema = pytest.importorskip("jsonschema", reason="jsonschema is not installed: pip install -e '.[dev]'")

ROOT = Path(__file__).resolve().parents[1]
CITATION = ROOT / "CITATION.cff"
SCHEMA = Path(__file__).resolve().parent / "data" / "cff-schema-1.2.0.json"


class _CffLoader(yaml.SafeLoader):
    """Safe YAML loading with timestamps kept as strings (the schema types dates as strings)."""


_CffLoader.add_constructor("tag:yaml.org,2002:timestamp", yaml.SafeLoader.construct_yaml_str)


def load_cff(text: str) -> dict:
    return yaml.load(text, Loader=_CffLoader)


def cff_errors(cff: dict) -> list[str]:
    """Every schema violation of ``cff``, one line each (empty when it is valid)."""
    schema = json.loads(SCHEMA.read_text(encoding="utf-8"))
    validator_class = jsonschema.validators.validator_for(schema)
    validator_class.check_schema(schema)
    validator = validator_class(schema, format_checker=validator_class.FORMAT_CHECKER)
    return [f"{'/'.join(map(str, error.absolute_path)) or '<root>'}: {error.message}"
            for error in sorted(validator.iter_errors(cff), key=lambda e: list(map(str, e.absolute_path)))]


@pytest.fixture(scope="module")
def cff() -> dict:
    return load_cff(CITATION.read_text(encoding="utf-8"))


def test_schema_is_the_official_cff_1_2_0():
    schema = json.loads(SCHEMA.read_text(encoding="utf-8"))
    assert schema["$id"] == "https://citation-file-format.github.io/1.2.0/schema.json"


def test_citation_cff_is_valid(cff):
    errors = cff_errors(cff)
    assert not errors, "CITATION.cff does not validate against CFF 1.2.0:\n" + "\n".join(errors)


def _project_field(name: str) -> str:
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    project = text.split("[project]", 1)[1].split("\n[", 1)[0]
    match = re.search(rf'^{name}\s*=\s*(?:\{{\s*text\s*=\s*)?"([^"]+)"', project, re.MULTILINE)
    assert match, f"pyproject.toml has no [project] {name}"
    return match.group(1)


def test_citation_cff_agrees_with_the_package(cff):
    assert cff["cff-version"] == "1.2.0"
    assert cff["title"] == "robo_arena"
    assert cff["type"] == "software"
    assert str(cff["version"]) == _project_field("version")
    assert cff["license"] == _project_field("license")
    assert cff["date-released"] == "2026-12-14"
    assert len(cff["references"]) == 5, "one reference per source paper (seeds 000-004)"
    for reference in cff["references"]:
        assert {"type", "title", "authors"} <= reference.keys()


def _drop(key):
    def mutate(cff):
        del cff[key]
    return mutate


def _set(key, value):
    def mutate(cff):
        cff[key] = value
    return mutate


def _drop_reference_type(cff):
    del cff["references"][0]["type"]


def _empty_reference_authors(cff):
    cff["references"][1]["authors"] = []


BROKEN = {
    "no authors": _drop("authors"),
    "no message": _drop("message"),
    "no title": _drop("title"),
    "unknown key": _set("homepage", "https://example.org"),
    "bad date": _set("date-released", "2026-13-40"),
    "date not a string": _set("date-released", 20261214),
    "not an SPDX licence": _set("license", "MIT-ish"),
    "unknown type": _set("type", "library"),
    "reference without type": _drop_reference_type,
    "reference without authors": _empty_reference_authors,
}


@pytest.mark.parametrize("breakage", sorted(BROKEN))
def test_broken_copy_fails_validation(cff, breakage):
    broken = copy.deepcopy(cff)
    BROKEN[breakage](broken)
    assert cff_errors(broken), f"a CITATION.cff with {breakage} passed validation"


def test_unquoted_date_is_read_as_the_schema_expects():
    text = CITATION.read_text(encoding="utf-8").replace('date-released: "2026-12-14"', "date-released: 2026-12-14")
    assert "date-released: 2026-12-14\n" in text
    assert not cff_errors(load_cff(text)), "a YAML date was not cast to a string before validation"


@pytest.mark.parametrize("old, new", [
    ("cff-version: 1.2.0", 'cff-version: "1.1.0"'),  # another CFF version
    ("cff-version: 1.2.0", "cff-version: 1.2"),  # a YAML float, not a string
    ("  - name: \"robo_arena developers\"", "  - nickname: \"robo_arena developers\""),  # not a person or entity
])
def test_broken_text_fails_validation(old, new):
    text = CITATION.read_text(encoding="utf-8")
    assert old in text
    assert cff_errors(load_cff(text.replace(old, new, 1))), f"CITATION.cff with {new!r} passed validation"
