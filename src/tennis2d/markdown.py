"""Markdown tables of evaluations: what ``tennis2d evaluate`` / ``demo`` print and write."""

from __future__ import annotations

from typing import Any

from tennis2d.metrics import SR_TOLERANCES

__all__ = ["metrics_table"]


def metrics_table(rows: list[tuple[str, str, dict[str, Any]]]) -> str:
    """Markdown tables of evaluations ``(task, policy, metrics)``: single-agent, then rally."""

    def outcomes(m: dict[str, Any]) -> str:
        return ", ".join(f"{k} {v}" for k, v in m["outcomes"].items())

    def landing(m: dict[str, Any]) -> str:
        e = m.get("landing_error") or {}
        if e.get("median") is None:
            return "–"
        return f"{e['median']:.1f} [{e['q25']:.1f}, {e['q75']:.1f}]"

    def within(m: dict[str, Any]) -> str:
        if "SR_10" not in m:
            return "–"
        return " / ".join(f"{m[f'SR_{tol}']:.1f}" for tol in SR_TOLERANCES)

    def interval(m: dict[str, Any], metric: str, digits: int) -> str:
        ci = m.get(f"{metric}_interval")
        return "" if ci is None else f" [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"

    single = [r for r in rows if "average_hits" not in r[2]]
    rally = [r for r in rows if "average_hits" in r[2]]
    parts = []
    if single:
        lines = [
            "| task | policy | episodes | HR (%) | NPR (%) | SR (%) [95 % interval] | AR | "
            "landing error (px): median [q25, q75] | within 10 / 20 / 40 / 80 px (%) | outcomes |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        lines += [
            f"| {t} | {p} | {m['episodes']} | {m['HR']:.1f} | {m['NPR']:.1f} | "
            f"{m['SR']:.1f}{interval(m, 'SR', 1)} | "
            f"{m['AR']:.3f} | {landing(m)} | {within(m)} | {outcomes(m)} |"
            for t, p, m in single
        ]
        parts.append("\n".join(lines))
    if rally:
        lines = [
            "| task | policy | rallies | Average Hits [95 % interval] | Max Hits | Min Hits | "
            "outcomes |",
            "|---|---|---|---|---|---|---|",
        ]
        lines += [
            f"| {t} | {p} | {m['episodes']} | "
            f"{m['average_hits']:.2f}{interval(m, 'average_hits', 2)} | {m['max_hits']} | "
            f"{m['min_hits']} | {outcomes(m)} |"
            for t, p, m in rally
        ]
        parts.append("\n".join(lines))
    return "\n\n".join(parts)
