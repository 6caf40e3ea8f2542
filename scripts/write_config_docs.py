"""Write docs/config.md, the reference of every config key, from the schema
(taichi_sph/config/reference.py); tests/unit/test_config_reference.py fails when it is stale.

    python scripts/write_config_docs.py
"""
from pathlib import Path

from taichi_sph.config import reference

OUT = Path(__file__).resolve().parents[1] / "docs" / "config.md"

if __name__ == "__main__":
    OUT.write_text(reference.markdown(), encoding="utf-8")
    print(f"wrote {OUT} ({len(reference.keys())} keys)")
