"""schemas/ is generated from the code; this fails when the two drift."""

from pathlib import Path

from cutpipe.core.schemas import generate_schema_files

SCHEMAS = Path(__file__).resolve().parents[2] / "schemas"


def test_published_schemas_match_the_code():
    expected = generate_schema_files()
    found = {p.name: p.read_text() for p in SCHEMAS.glob("*.json")}
    assert sorted(found) == sorted(expected), "run `make schemas` and commit schemas/"
    for name, text in expected.items():
        assert found[name] == text, f"schemas/{name} drifted from the code: run `make schemas`"
