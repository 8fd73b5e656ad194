"""The generated blocks of the documents: found, replaced in place, appended when missing."""

from __future__ import annotations

from forcecontrol.docs import claims_block, generated_block, replace_block


def test_blocks_are_replaced_in_place_and_appended_when_missing() -> None:
    text = "intro\n<!-- generated: k -->\nold\n<!-- end generated: k -->\noutro\n"
    new = replace_block(text, "k", "new")
    assert generated_block(new, "k") == "new" and new.startswith("intro\n") and new.endswith("outro\n")
    assert generated_block("no markers", "k") is None
    added = replace_block("# page\n", "k", "block", heading="Claims as measured")
    assert "## Claims as measured" in added and generated_block(added, "k") == "block"
    # a block with regex or backslash characters is kept as written
    assert generated_block(replace_block(text, "k", r"a \1 $0 (b)"), "k") == r"a \1 $0 (b)"


def test_claims_block_lists_status_value_and_reason() -> None:
    sc = {"scenario": "x", "claims": [
        {"name": "a", "status": "reproduced", "value": 1.5, "expected": "at most 2", "source": "S"},
        {"name": "b", "status": "deviates", "value": {"r": 1}, "expected": "at least 2", "source": "S",
         "reason": "why", "evidence": "docs/x.md"}]}
    block = claims_block(sc)
    assert "1 reproduced, 1 deviate (documented), 0 fail" in block
    assert "**deviates**: b" in block and "deviation: why (evidence: docs/x.md)" in block and "`1.5`" in block
