"""hpa-bench --suite (hpa_analysis.bench): a run that does not finish is one line, not a traceback."""

from __future__ import annotations

import sys


def test_bench_suite_that_does_not_finish_is_one_line(capsys, monkeypatch):
    """A floor or suite run past its timeout: one line naming it, exit 1, no traceback."""
    import subprocess

    import hpa_analysis.bench as bench

    def stuck(*_a, **_k):
        raise subprocess.TimeoutExpired([sys.executable, "-m", "hpa_procs.bench_floor",
                                         "controller", "--mode", "lockstep"], 125.0)

    monkeypatch.setattr(bench, "run_suite", stuck)
    assert bench.main(["--suite", "--repeat", "1"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "did not finish within 125 s" in err, err
    assert "bench_floor controller --mode lockstep" in err and "Traceback" not in err


def test_write_doc_keeps_the_sections_written_by_hand(tmp_path):
    """--write replaces the measured tables; an analysis and the sweep section stay."""
    from hpa_analysis.bench import write_doc

    doc = tmp_path / "b.md"
    doc.write_text("# Benchmarks\n\nold intro\n\n## Core (`hpa-bench`)\n\n| old |\n\n"
                   "## Targets: met, missed\n\nhand analysis\n\n## Sweeps (x)\n\nsweep table\n")
    write_doc(doc, "# Benchmarks\n\nnew intro\n\n## Core (`hpa-bench`)\n\n| new |\n")
    text = doc.read_text()
    assert "new intro" in text and "| new |" in text
    assert "old intro" not in text and "| old |" not in text
    assert text.index("| new |") < text.index("hand analysis") < text.index("sweep table")
