"""A tiny document model of the report, rendered both as Markdown and as HTML."""
from __future__ import annotations

import html
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from .verdicts import Verdict

__all__ = ["Doc", "render_html", "render_markdown"]


@dataclass
class Doc:
    """A tiny document model rendered both as Markdown and as HTML."""

    blocks: list[tuple[Any, ...]] = field(default_factory=list)

    def h(self, level: int, text: str, anchor: str | None = None) -> None:
        self.blocks.append(("h", level, text, anchor))

    def p(self, text: str, cls: str | None = None) -> None:
        self.blocks.append(("p", text, cls))

    def ul(self, items: Sequence[str]) -> None:
        self.blocks.append(("ul", list(items)))

    def fig(self, rel: str, caption: str) -> None:
        self.blocks.append(("fig", rel, caption))

    def table(self, head: Sequence[str], rows: Sequence[Sequence[str]]) -> None:
        self.blocks.append(("table", list(head), [list(r) for r in rows]))

    def verdict(self, v: Verdict) -> None:
        self.blocks.append(("verdict", v))


def _md_inline(s: str) -> str:
    return s.replace("|", "\\|")


def render_markdown(doc: Doc) -> str:
    out: list[str] = []
    for b in doc.blocks:
        kind = b[0]
        if kind == "h":
            out.append(f"{'#' * b[1]} {b[2]}\n")
        elif kind == "p":
            out.append(f"{b[1]}\n")
        elif kind == "ul":
            out.append("\n".join(f"- {x}" for x in b[1]) + "\n")
        elif kind == "fig":
            alt = b[2].replace("[", "\\[").replace("]", "\\]")
            out.append(f"![{alt}]({b[1]})\n\n*{alt}*\n")
        elif kind == "table":
            head, rows = b[1], b[2]
            lines = ["| " + " | ".join(_md_inline(h) for h in head) + " |",
                     "|" + "|".join("---" for _ in head) + "|"]
            lines += ["| " + " | ".join(_md_inline(c) for c in r) + " |" for r in rows]
            out.append("\n".join(lines) + "\n")
        elif kind == "verdict":
            v: Verdict = b[1]
            out.append(f"**{v.label.upper()}** ({v.experiment}). {v.sentence}  \n"
                       f"<sub>Criterion: {v.criterion}.</sub>\n")
    return "\n".join(out)


_CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; max-width: 1150px;
       margin: 2em auto; padding: 0 1em; color: #222; line-height: 1.45; }
h1 { border-bottom: 2px solid #444; padding-bottom: .2em; }
h2 { border-bottom: 1px solid #bbb; padding-bottom: .15em; margin-top: 2em; }
table { border-collapse: collapse; margin: .8em 0; font-size: 0.88em; }
th, td { border: 1px solid #ccc; padding: .25em .55em; text-align: left; vertical-align: top; }
th { background: #f0f0f0; }
tr:nth-child(even) td { background: #fafafa; }
figure { margin: 1.2em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #444; margin-top: .3em; }
.verdict { padding: .5em .8em; margin: .6em 0; border-left: 5px solid #999; background: #f6f6f6; }
.verdict.agree { border-color: #2e8b57; background: #eef8f1; }
.verdict.disagree { border-color: #c0392b; background: #fbeeee; }
.verdict .tag { font-weight: bold; text-transform: uppercase; margin-right: .4em; }
.verdict .crit { display: block; font-size: 0.82em; color: #555; margin-top: .25em; }
.failed { color: #c0392b; font-weight: bold; }
.note { font-size: 0.9em; color: #555; }
"""


def render_html(doc: Doc, title: str) -> str:
    e = html.escape
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
           f"<title>{e(title)}</title>", f"<style>{_CSS}</style></head><body>"]
    for b in doc.blocks:
        kind = b[0]
        if kind == "h":
            aid = f' id="{e(b[3])}"' if b[3] else ""
            out.append(f"<h{b[1]}{aid}>{e(b[2])}</h{b[1]}>")
        elif kind == "p":
            cls = f' class="{e(b[2])}"' if b[2] else ""
            out.append(f"<p{cls}>{e(b[1])}</p>")
        elif kind == "ul":
            out.append("<ul>" + "".join(f"<li>{e(x)}</li>" for x in b[1]) + "</ul>")
        elif kind == "fig":
            out.append(f'<figure><img src="{e(b[1])}" alt="{e(b[2])}"><figcaption>{e(b[2])}</figcaption></figure>')
        elif kind == "table":
            head, rows = b[1], b[2]
            t = ["<table><thead><tr>" + "".join(f"<th>{e(h)}</th>" for h in head) + "</tr></thead><tbody>"]
            for r in rows:
                t.append("<tr>" + "".join(
                    f'<td class="failed">{e(c)}</td>' if c.startswith("FAILED") else f"<td>{e(c)}</td>" for c in r)
                    + "</tr>")
            t.append("</tbody></table>")
            out.append("".join(t))
        elif kind == "verdict":
            v: Verdict = b[1]
            cls = {True: "agree", False: "disagree", None: "unjudged"}[v.agree]
            out.append(f'<div class="verdict {cls}"><span class="tag">{e(v.label)}</span>'
                       f"<em>{e(v.experiment)}.</em> {e(v.sentence)}"
                       f'<span class="crit">Criterion: {e(v.criterion)}.</span></div>')
    out.append("</body></html>")
    return "\n".join(out) + "\n"
