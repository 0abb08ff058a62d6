"""The first line of a table a benchmark prints for the docs (tests/test_doc_tables.py reads
it): ``<!-- measured: benchmarks/COMMAND, core sha256 D, presets sha256 P -->``, with the
digests of the compiled core's source and of the presets the numbers were measured with. A
table whose digests are not the current ones fails that test: it has to be measured again.
"""

from __future__ import annotations


def marker(command: str) -> str:
    """The marker of a table printed by ``python benchmarks/COMMAND`` (the script's file name
    and the arguments that reproduce it)."""
    from bimodal.core import source_digest
    from bimodal.model.params import presets_digest

    return (f"<!-- measured: benchmarks/{command}, core sha256 {source_digest()[:12]},"
            f" presets sha256 {presets_digest()[:12]} -->")
