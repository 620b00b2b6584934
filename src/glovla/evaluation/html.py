"""A self-contained HTML report: tables, plots and episode videos (FullVLA | GloVLA) in one file.

Images, GIFs and MP4s are embedded as data URIs, so the file can be mailed or archived alone. Once
the page and its videos have loaded (polled every 100 ms), a few lines of script write what the
browser decoded into ``<body data-loaded="...">`` (tables, images, videos, those that failed to
decode), which the report's browser tests read.
"""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path

from glovla.constants import CLEAN_SCENE, FULLVLA, GLOVLA
from glovla.evaluation.tables import METHOD_LABEL
from glovla.io import atomic_path

_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1200px; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 3px 8px; text-align: center; }
th { background: #f3f3f3; } td:first-child, th:first-child { text-align: left; }
figure { display: inline-block; margin: 0.4em; text-align: center; font-size: 0.8em; }
.pair { display: inline-flex; gap: 4px; border: 1px solid #ddd; padding: 4px; margin: 4px; }
.pair img, .pair video { width: 192px; image-rendering: pixelated; }
.ok { color: #2e7d32; } .fail { color: #c62828; } img.plot { max-width: 100%; }
"""

_SCRIPT = """
(function () {
  // Polled rather than event-driven: a video that decoded before a listener was attached, or an
  // event lost on a busy machine, must not leave the mark unset.
  function settled(v) { return v.readyState >= 2 || v.error !== null; }
  var timer = setInterval(function () {
    if (document.readyState !== 'complete') return;
    var imgs = Array.from(document.images);
    var vids = Array.from(document.querySelectorAll('video'));
    if (!vids.every(settled)) return;
    clearInterval(timer);
    var broken = imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); }).length +
        vids.filter(function (v) { return v.error !== null; }).length;
    document.body.dataset.loaded = 'tables=' + document.querySelectorAll('table').length +
        ' images=' + imgs.length + ' videos=' + vids.length + ' broken=' + broken;
  }, 100);
})();
"""


def _data_uri(path: Path, mime: str) -> str:
    return f"data:{mime};base64," + base64.b64encode(Path(path).read_bytes()).decode("ascii")


def _media(path: Path, alt: str) -> str:
    """An episode video as an ``<img>`` (GIF) or a looping, muted ``<video>`` (MP4)."""
    if Path(path).suffix.lower() == ".mp4":
        return (f"<video autoplay loop muted playsinline title='{html.escape(alt)}' "
                f"src='{_data_uri(path, 'video/mp4')}'></video>")
    return f"<img alt='{html.escape(alt)}' src='{_data_uri(path, 'image/gif')}'>"


def _cell(text: str) -> str:
    s = html.escape(str(text))
    return re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", s)


def table_html(t: dict) -> str:
    head = "".join(f"<th>{_cell(h)}</th>" for h in t["header"])
    body = "".join("<tr>" + "".join(f"<td>{_cell(c)}</td>" for c in r) + "</tr>" for r in t["rows"])
    return f"<h3>{_cell(t['title'])}</h3>\n<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def video_pairs(records: list[dict], roots: dict[int, Path], limit: int = 12) -> list[dict]:
    """Episodes with a video for both methods, matched by (scene, task, init state)."""
    by: dict[tuple, dict] = {}
    for r in records:
        if r.get("video") and not r.get("error"):
            root = roots.get(id(r))
            if root is not None and (root / r["video"]).is_file():
                key = (r.get("scene") or CLEAN_SCENE, r["task"], int(r["init_index"]))
                by.setdefault(key, {})[r["method"]] = {"path": root / r["video"], "success": bool(r["success"])}
    pairs = [{"key": k, **v} for k, v in sorted(by.items()) if FULLVLA in v and GLOVLA in v]
    return pairs[:limit]


def write_html(out, tables: dict, plots: list[Path], pairs: list[dict], sources: list[str],
               counts: dict) -> Path:
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>glovla report</title>",
        f"<style>{_CSS}</style><script>{_SCRIPT}</script></head><body>",
        "<h1>glovla evaluation report</h1>",
        f"<p>From {len(sources)} record director{'y' if len(sources) == 1 else 'ies'}: "
        + ", ".join(f"<code>{html.escape(s)}</code>" for s in sources)
        + f". {counts['episodes']} episodes, {counts['errors']} ended in an error (not counted).</p>",
    ]
    parts.append("<h2>Tables</h2>")
    for t in tables.values():
        parts.append(table_html(t))
    if plots:
        parts.append("<h2>Figures</h2>")
        for p in plots:
            parts.append(f"<figure><img class='plot' alt='{html.escape(p.stem)}' "
                         f"src='{_data_uri(p, 'image/png')}'><figcaption>{html.escape(p.name)}</figcaption></figure>")
    parts.append("<h2>Episodes side by side</h2>")
    if not pairs:
        parts.append("<p>No episode has a video for both methods (run <code>glovla eval --videos K</code>).</p>")
    for pr in pairs:
        scene, task, init = pr["key"]
        figs = []
        for m in (FULLVLA, GLOVLA):
            ok = pr[m]["success"]
            figs.append(f"<figure>{_media(pr[m]['path'], f'{m} {scene} {task} {init}')}"
                        f"<figcaption>{METHOD_LABEL[m]}: <span class='{'ok' if ok else 'fail'}'>"
                        f"{'success' if ok else 'failure'}</span></figcaption></figure>")
        parts.append(f"<div class='pair'><div><b>{html.escape(scene)}</b> / {html.escape(task)} / init {init}"
                     f"<br>{''.join(figs)}</div></div>")
    parts.append("</body></html>")
    out = Path(out)
    with atomic_path(out, suffix=".html") as tmp:
        tmp.write_text("\n".join(parts), encoding="utf-8")
    return out
