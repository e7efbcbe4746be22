"""Write an experiment's result as ``NAME.json`` and ``NAME.md``.

The result is a dict. Keys whose value is a dict of dicts (method → metric → number) become
Markdown tables; a list of dicts becomes a table with one row per entry; ``notes`` (a list of
strings) becomes a bullet list (where the simulation disagrees with the paper and why);
``figures`` (a list of PNG file names) is linked. Units live in the key names (``sync_rms_deg``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path


def _clean(x):
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if hasattr(x, "tolist"):
        return _clean(x.tolist())
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, (list, tuple)):
        return ", ".join(_fmt(x) for x in v)
    return str(v)


def _table_of_dicts(rows: dict) -> list[str]:
    cols = []
    for metrics in rows.values():
        for k in metrics:
            if k not in cols and not isinstance(metrics[k], dict):
                cols.append(k)
    out = ["| | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for name, metrics in rows.items():
        out.append(f"| {name} | " + " | ".join(_fmt(metrics.get(c, "")) for c in cols) + " |")
    return out


def _table_of_list(rows: list) -> list[str]:
    cols = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    out = ["| " + " | ".join(cols) + " |", "|---" * len(cols) + "|"]
    for r in rows:
        out.append("| " + " | ".join(_fmt(r.get(c, "")) for c in cols) + " |")
    return out


def markdown(name: str, result: dict) -> str:
    """Render an experiment result as Markdown (tables, notes, figure links; module doc).

    Parameters
    ----------
    name : str
        Experiment name.
    result : dict
        The result.

    Returns
    -------
    str
        The Markdown text.
    """
    lines = [f"# Experiment `{name}`", ""]
    if result.get("summary"):
        lines += [str(result["summary"]), ""]
    for key, value in result.items():
        if key in ("summary", "notes", "figures"):
            continue
        if isinstance(value, dict) and value and all(isinstance(v, dict) for v in value.values()):
            nested = all(all(isinstance(x, dict) for x in v.values()) and v for v in value.values())
            if nested:
                for sub, rows in value.items():
                    lines += [f"## {key}: {sub}", ""] + _table_of_dicts(rows) + [""]
            else:
                lines += [f"## {key}", ""] + _table_of_dicts(value) + [""]
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            lines += [f"## {key}", ""] + _table_of_list(value) + [""]
        elif isinstance(value, dict):
            lines += [f"## {key}", ""] + [f"- {k}: {_fmt(v)}" for k, v in value.items()] + [""]
        else:
            lines += [f"- {key}: {_fmt(value)}", ""]
    if result.get("notes"):
        lines += ["## Notes (simulation against the paper)", ""] + [f"- {n}" for n in result["notes"]] + [""]
    for fig in result.get("figures", []):
        lines += [f"![{fig}]({fig})", ""]
    return "\n".join(lines)


def write_report(name: str, result: dict, out: Path) -> None:
    """Write ``out/NAME.json`` and ``out/NAME.md`` from the result.

    Parameters
    ----------
    name : str
        Experiment name.
    result : dict
        The result (NaN and inf become null in the JSON).
    out : str or pathlib.Path
        Output folder.
    """
    out = Path(out)
    (out / f"{name}.json").write_text(json.dumps(_clean(result), indent=1) + "\n")
    (out / f"{name}.md").write_text(markdown(name, result))


def pyplot():
    """matplotlib.pyplot on the file-only Agg backend (experiments run headless).

    Returns
    -------
    module
        matplotlib.pyplot.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, out: Path, name: str, figs: list, dpi: int = 110) -> None:
    """Lay out ``fig``, write it as ``out/name`` (PNG), close it and append ``name`` to ``figs``.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    out : pathlib.Path
        Output folder.
    name : str
        File name.
    figs : list of str
        Figure names of the result (appended to).
    dpi : int
        Resolution.
    """
    fig.tight_layout()
    fig.savefig(out / name, dpi=dpi)
    pyplot().close(fig)
    figs.append(name)
