"""hpa-sweep-report writes its maps, plots and a markdown summary from a table."""

from __future__ import annotations

from .conftest import run_tool


def test_report_writes_pngs_and_summary(small_serial, tmp_path):
    r = run_tool("hpa-sweep-report", str(small_serial / "table.parquet"), "-o", str(tmp_path))
    assert r.returncode == 0, r.stderr
    for name in ("region_main.png", "lines_main.png", "controllers.png"):
        png = tmp_path / name
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000, name
    md = (tmp_path / "summary.md").read_text()
    assert "8 points, 8 finished ok" in md
    assert "| main | passive | 4 |" in md and "| main | baseline | 4 |" in md
    for name in ("region_main.png", "lines_main.png", "controllers.png"):
        assert f"]({name})" in md


def test_report_from_csv(small_serial, tmp_path):
    r = run_tool("hpa-sweep-report", str(small_serial / "table.csv"), "-o", str(tmp_path),
                 "--x", "transformer.tau:scale", "--y", "controller.rho")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "region_main.png").exists()


def test_report_errors_are_one_line(small_serial, tmp_path):
    r = run_tool("hpa-sweep-report", str(tmp_path / "none.parquet"))
    assert r.returncode == 2 and r.stderr.strip() == f"hpa-sweep-report: no table {tmp_path / 'none.parquet'}"
    r = run_tool("hpa-sweep-report", str(small_serial / "table.parquet"), "--x", "arm.I_0",
                 "-o", str(tmp_path))
    assert r.returncode == 2 and "no axis 'arm.I_0'" in r.stderr and "Traceback" not in r.stderr
    junk = tmp_path / "junk.parquet"
    junk.write_text("not parquet")
    r = run_tool("hpa-sweep-report", str(junk))
    assert r.returncode == 2 and r.stderr.startswith("hpa-sweep-report: cannot read")
    assert "Traceback" not in r.stderr
