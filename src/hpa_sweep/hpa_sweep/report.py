"""``hpa-sweep-report TABLE``: maps and plots of a sweep table, PNG plus a markdown summary.

For every block of the sweep:

- ``region_<block>.png``: the stability/passivity region over two axes as a heatmap, one
  panel per controller (a scatter for sampled axes). A cell is green when its runs are stable
  *and* passive (57), amber when stable only, red when not stable (the mean of 1, ½, 0 over
  its runs); with several runs its text says how many are both;
- ``lines_<block>.png``: metrics against each axis, one line per controller (median over
  the other axes and seeds, the band spans min to max).

And ``controllers.png``: per block, the share of points each controller keeps stable and
passive. ``summary.md`` lists the counts, the per-condition outcome of categorical axes, the
points that were not stable, not passive or did not finish, and links every figure.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from hpa_core.metrics import plot_label

from .store import read_table

DEFAULT_METRICS = ("port_supply_min_J", "speed_max", "pressure_peak_Pa")
"""Metrics every closed-loop row has (:func:`hpa_core.robustness.port_metrics`)."""



def _val(r: dict[str, Any], m: str) -> Any:
    """A metric for plotting: pressures in MPa."""
    v = r.get(m)
    return v / 1e6 if m.endswith("_Pa") and _is_num(v) else v


class ReportError(ValueError):
    """A table the report cannot use; the message is one line."""


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_").lower() or "block"


def _label(col: str) -> str:
    return f"{col[:-6]} (× base)" if col.endswith(":scale") else col


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _good(r: dict[str, Any]) -> bool:
    return r.get("status") == "ok" and bool(r.get("stable")) and bool(r.get("passive"))


def _rows(cols: dict[str, list[Any]]) -> list[dict[str, Any]]:
    n = len(next(iter(cols.values()))) if cols else 0
    return [{k: v[i] for k, v in cols.items()} for i in range(n)]


def _varying(rows: list[dict[str, Any]], axes: Sequence[str]) -> list[str]:
    """Axes with at least two distinct values in ``rows``."""
    out = []
    for a in axes:
        vals = {r.get(a) for r in rows if r.get(a) is not None}
        if len(vals) >= 2 or (len(vals) == 1 and isinstance(next(iter(vals)), str)):
            out.append(a)
    return out


def _ordered(values: list[Any]) -> list[Any]:
    uniq = list(dict.fromkeys(v for v in values if v is not None))
    return sorted(uniq) if all(_is_num(v) for v in uniq) else uniq


def region_figure(rows: list[dict[str, Any]], x: str, y: str | None, title: str, path: Path,
                  controllers: Sequence[str]) -> Path:
    """Heatmap (or scatter, for sampled axes) of the stable-and-passive share over x, y."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LinearSegmentedColormap

    cmap = LinearSegmentedColormap.from_list("region", ["#c0392b", "#f1c40f", "#27ae60"])
    if y is None:  # one axis: it goes up, the controllers across, in one panel
        rows = [{**r, "_ctrl": r["controller"], "controller": "all"} for r in rows]
        x, y, panels = "_ctrl", x, ["all"]
    else:
        panels = list(controllers)
    xs = _ordered([r.get(x) for r in rows])
    ys = _ordered([r.get(y) for r in rows])
    scatter = len(xs) > 12 or len(ys) > 12
    single = panels == ["all"]
    size = (2.5 + 1.6 * len(xs), 1.2 + 0.42 * len(ys)) if single else (0.2 + 4.4 * len(panels), 4.2)
    fig, axs = plt.subplots(1, len(panels), figsize=size, squeeze=False, constrained_layout=True)
    im = None
    for ax, ctrl in zip(axs[0], panels, strict=True):
        sub = [r for r in rows if r["controller"] == ctrl]
        if scatter:
            for r in sub:
                ok, st = _good(r), r.get("status") == "ok" and bool(r.get("stable"))
                style = (("o", "#27ae60") if ok else ("^", "#f39c12") if st else
                         ("x", "#c0392b") if r.get("status") == "ok" else ("s", "#7f8c8d"))
                ax.scatter(r[x], r[y], marker=style[0], color=style[1], s=36)
            ax.set_xlabel(_label(x))
            ax.set_ylabel(_label(y))
            ax.grid(alpha=0.3)
        else:
            grid = np.full((len(ys), len(xs)), np.nan)
            for j, yv in enumerate(ys):
                for i, xv in enumerate(xs):
                    cell = [r for r in sub if r.get(x) == xv and r.get(y) == yv]
                    if not cell:
                        continue
                    good = sum(_good(r) for r in cell)
                    stable = sum(r.get("status") == "ok" and bool(r.get("stable")) for r in cell)
                    bad = sum(r.get("status") != "ok" for r in cell)
                    grid[j, i] = (good + 0.5 * (stable - good)) / len(cell)  # amber: stable only
                    text = f"{good}/{len(cell)}" if len(cell) > 1 else (
                        "ok" if good else "not\npassive" if stable else "unstable" if not bad else "failed")
                    ax.text(i, j, text, ha="center", va="center", fontsize=7 if len(xs) > 6 else 8)
            im = ax.imshow(grid, cmap=cmap, vmin=0, vmax=1, origin="lower", aspect="auto")
            ax.set_xticks(range(len(xs)), [_fmt(v) for v in xs],
                          rotation=30 if any(isinstance(v, str) for v in xs) or len(xs) > 6 else 0,
                          ha="right" if any(isinstance(v, str) for v in xs) else "center")
            ax.set_yticks(range(len(ys)), [_fmt(v) for v in ys])
            if any(isinstance(v, str) for v in ys):
                ax.invert_yaxis()  # cases read top to bottom in file order
            ax.set_xlabel("controller" if single else _label(x))
            ax.set_ylabel(_label(y))
        if not single:
            ax.set_title(f"{ctrl}")
    if scatter:
        from matplotlib.lines import Line2D

        handles = [Line2D([], [], marker=m, color=c, linestyle="", label=lab) for m, c, lab in (
            ("o", "#27ae60", "stable, passive"), ("^", "#f39c12", "stable, not passive"),
            ("x", "#c0392b", "unstable"), ("s", "#7f8c8d", "diverged / failed"))]
        fig.legend(handles=handles, fontsize=7, loc="outside lower center", ncols=4)
    elif im is not None:
        cb = fig.colorbar(im, ax=axs[0].tolist(), shrink=0.9, ticks=[0, 0.5, 1])
        cb.ax.set_yticklabels(["unstable /\nfailed", "stable,\nnot passive", "stable and\npassive"],
                              fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _fmt(v: Any) -> str:
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def lines_figure(rows: list[dict[str, Any]], axes: Sequence[str], metrics: Sequence[str], title: str,
                 path: Path, controllers: Sequence[str]) -> Path | None:
    """Each metric against each numeric axis: median line and min–max band per controller."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    axes = [a for a in axes if all(_is_num(r.get(a)) for r in rows if r.get(a) is not None)]
    metrics = [m for m in metrics if any(_is_num(r.get(m)) for r in rows)]
    if not axes or not metrics:
        return None
    size = (0.5 + 3.6 * len(axes), 0.6 + 2.4 * len(metrics))
    fig, axs = plt.subplots(len(metrics), len(axes), figsize=size, squeeze=False,
                            constrained_layout=True)
    for j, a in enumerate(axes):
        for i, m in enumerate(metrics):
            ax = axs[i][j]
            for ctrl in controllers:
                sub = [r for r in rows if r["controller"] == ctrl and _is_num(r.get(a))]
                sampled = len({r[a] for r in sub}) > 12
                if sampled:
                    pts = [(r[a], _val(r, m)) for r in sub if _is_num(r.get(m)) and math.isfinite(r[m])]
                    if pts:
                        ax.scatter(*zip(*pts, strict=True), s=10, label=ctrl)
                    continue
                xs = _ordered([r[a] for r in sub])
                med, lo, hi = [], [], []
                for xv in xs:
                    v = [_val(r, m) for r in sub if r[a] == xv and _is_num(r.get(m)) and math.isfinite(r[m])]
                    med.append(float(np.median(v)) if v else np.nan)
                    lo.append(min(v) if v else np.nan)
                    hi.append(max(v) if v else np.nan)
                line, = ax.plot(xs, med, marker="o", ms=3, label=ctrl)
                ax.fill_between(xs, lo, hi, color=line.get_color(), alpha=0.15)
            if i == len(metrics) - 1:
                ax.set_xlabel(_label(a))
            if j == 0:
                ax.set_ylabel(plot_label(m), fontsize=8)
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=7)
    axs[0][0].legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def controllers_figure(rows: list[dict[str, Any]], blocks: Sequence[str], controllers: Sequence[str],
                       path: Path) -> Path:
    """Share of points stable and passive, per block and controller (grouped bars)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(max(5.0, 1.3 * len(blocks) + 2), 3.6), constrained_layout=True)
    w = 0.8 / max(1, len(controllers))
    for k, ctrl in enumerate(controllers):
        shares, stab = [], []
        for b in blocks:
            sub = [r for r in rows if r["block"] == b and r["controller"] == ctrl]
            shares.append(sum(_good(r) for r in sub) / len(sub) if sub else np.nan)
            stab.append(sum(r.get("status") == "ok" and bool(r.get("stable")) for r in sub) / len(sub)
                        if sub else np.nan)
        xs = np.arange(len(blocks)) + (k - (len(controllers) - 1) / 2) * w
        bars = ax.bar(xs, stab, w * 0.95, alpha=0.35, label=f"{ctrl}: stable")
        ax.bar(xs, shares, w * 0.95, color=bars.patches[0].get_facecolor()[:3],
               label=f"{ctrl}: stable and passive")
        for xv, s in zip(xs, shares, strict=True):
            if not math.isnan(s):
                ax.text(xv, s + 0.02, f"{100 * s:.0f}%", ha="center", fontsize=7)
    ax.set_xticks(range(len(blocks)), blocks, rotation=15, ha="right", fontsize=8)
    ax.set_ylim(0, 1.12)
    ax.set_ylabel("share of points")
    fig.legend(fontsize=7, ncols=4, loc="outside lower center")
    ax.set_title("controller comparison", fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _md_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(_fmt(v) for v in r) + " |" for r in rows]
    return out


def _outcome(r: dict[str, Any]) -> str:
    if r.get("status") != "ok":
        return f"{r.get('status')}"
    stable = "stable" if r.get("stable") else "UNSTABLE"
    passive = ("passive" if r.get("passive_no_allowance") else "passive with c² only"
               ) if r.get("passive") else "NOT passive"
    return stable + ", " + passive


def make_report(table: str | Path, out: str | Path | None = None,
                metrics: Sequence[str] = DEFAULT_METRICS, x: str | None = None,
                y: str | None = None) -> list[Path]:
    """Write the figures and ``summary.md`` of a sweep table; returns the paths written."""
    table = Path(table)
    if not table.exists():
        raise FileNotFoundError(f"no table {table}")
    try:
        cols, meta = read_table(table)
    except Exception as exc:  # noqa: BLE001 - any unreadable file is one clear line
        raise ReportError(f"cannot read {table}: {type(exc).__name__}: {exc}") from None
    for need in ("block", "controller", "status"):
        if need not in cols:
            raise ReportError(f"{table} is not a sweep table (no column {need!r})")
    axes = list(meta.get("axes", []))
    for a in (x, y):
        if a is not None and a not in axes:
            raise ReportError(f"no axis {a!r} in {table} (axes: {', '.join(axes)})")
    out = Path(out) if out else table.parent / "report"
    out.mkdir(parents=True, exist_ok=True)
    rows = _rows(cols)
    if not rows:
        raise ReportError(f"{table} has no rows")
    blocks = list(dict.fromkeys(r["block"] for r in rows))
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    name = meta.get("name", table.stem)
    written: list[Path] = []
    md = [f"# Sweep `{name}`", ""]
    if meta.get("description"):
        md += [meta["description"], ""]
    n_ok = sum(r["status"] == "ok" for r in rows)
    md += [f"{len(rows)} points, {n_ok} finished ok, {len(rows) - n_ok} diverged or failed; "
           f"stable and passive (57): "
           + ", ".join(f"{c} {sum(_good(r) for r in rows if r['controller'] == c)}/"
                       f"{sum(r['controller'] == c for r in rows)}" for c in controllers) + ".", ""]
    summary = []
    for b in blocks:
        for c in controllers:
            sub = [r for r in rows if r["block"] == b and r["controller"] == c]
            summary.append([b, c, len(sub), sum(r["status"] == "ok" and bool(r.get("stable")) for r in sub),
                            sum(_good(r) for r in sub),
                            sum(_good(r) and bool(r.get("passive_no_allowance")) for r in sub),
                            sum(r["status"] != "ok" for r in sub)])
    md += _md_table(["block", "controller", "points", "stable", "stable and passive",
                     "... also with c² = 0", "diverged/failed"], summary) + [""]
    written.append(controllers_figure(rows, blocks, controllers, out / "controllers.png"))
    md += [f"![controller comparison]({written[-1].name})", ""]
    for b in blocks:
        sub = [r for r in rows if r["block"] == b]
        var = _varying(sub, axes)
        md += [f"## {b}", ""]
        if not var:
            md += ["(no axis varies in this block)", ""]
            continue
        bx = x if x in var else var[0]
        by = y if y in var else next((a for a in var if a != bx), None)
        title = f"{name} / {b}: stable and passive (57)"
        f = region_figure(sub, bx, by, title, out / f"region_{_slug(b)}.png", controllers)
        written.append(f)
        md += [f"![{b} region]({f.name})", ""]
        lf = lines_figure(sub, var, metrics, f"{name} / {b}", out / f"lines_{_slug(b)}.png", controllers)
        if lf is not None:
            written.append(lf)
            md += [f"![{b} metrics]({lf.name})", ""]
        cat = [a for a in var if any(isinstance(r.get(a), str) for r in sub)]
        if cat:  # per case: each controller's outcome and its supply minimum
            a = cat[0]
            body = []
            for v in _ordered([r.get(a) for r in sub]):
                line: list[Any] = [v]
                for c in controllers:
                    cell = [r for r in sub if r.get(a) == v and r["controller"] == c]
                    line.append("; ".join(f"{_outcome(r)} ({_fmt(r.get('port_supply_min_J'))} J)"
                                          for r in cell))
                body.append(line)
            md += _md_table([a, *controllers], body) + [""]
        bad = [r for r in sub if not _good(r)]
        if bad:
            md += [f"Not stable and passive ({len(bad)} of {len(sub)}):", ""]
            md += _md_table(["controller", *var, "outcome", "supply min [J]", "max speed", "reason"],
                            [[r["controller"], *[r.get(a) for a in var], _outcome(r),
                              r.get("port_supply_min_J"), r.get("speed_max"), r.get("reason") or ""]
                             for r in bad[:30]])
            if len(bad) > 30:
                md += [f"| … {len(bad) - 30} more | |"]
            md += [""]
    path = out / "summary.md"
    path.write_text("\n".join(md))
    written.append(path)
    return written


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``hpa-sweep-report``."""
    ap = argparse.ArgumentParser(prog="hpa-sweep-report", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("table", help="table.parquet (or table.csv) written by hpa-sweep")
    ap.add_argument("-o", "--out", help="output folder (default: report/ next to the table)")
    ap.add_argument("--x", help="axis across the region maps (default: the first that varies)")
    ap.add_argument("--y", help="axis up the region maps (default: the next that varies)")
    ap.add_argument("--metric", action="append", help=f"metric of the line plots (repeatable; "
                    f"default: {', '.join(DEFAULT_METRICS)})")
    a = ap.parse_args(argv)
    try:
        paths = make_report(a.table, a.out, a.metric or DEFAULT_METRICS, a.x, a.y)
    except (ReportError, FileNotFoundError) as exc:
        print(f"hpa-sweep-report: {exc}", file=sys.stderr)
        return 2
    print(f"hpa-sweep-report: wrote {len(paths)} files to {paths[-1].parent}: "
          + ", ".join(p.name for p in paths))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
