"""The preview page (one HTML document, inline CSS and JS, no external resources).

The page subscribes to ``/events`` (server-sent events carrying the whole state as JSON) and,
for every scene whose frame ``version`` moved, loads ``/frame/<id>.png?v=N`` into a detached
``Image``, waits for ``decode()`` and only then swaps it in for the shown one, so there is no
reload and no flicker. Errors are drawn as an overlay over the last good image. For tests and
the latency benchmark, ``window.__ggl`` exposes the last state and a log of decoded frames
``{id, v, t}`` (``t`` is ``Date.now()`` when the frame was on screen).

The server sends a Content-Security-Policy that allows exactly this script and style (by hash).
"""

from __future__ import annotations

import base64
import hashlib
import html

STYLE = """
:root { color-scheme: dark; }
body { margin: 0; background: #1b1d21; color: #d8dade; font: 13px/1.4 system-ui, sans-serif; }
header { display: flex; gap: 1em; align-items: baseline; padding: 6px 12px; background: #25282d;
         border-bottom: 1px solid #333; position: sticky; top: 0; z-index: 2; }
header b { color: #fff; }
#conn { margin-left: auto; }
#conn.down { color: #ff8080; }
main { padding: 12px; display: flex; flex-wrap: wrap; gap: 12px; align-items: flex-start; }
.card { background: #23262b; border: 1px solid #333; border-radius: 4px; padding: 6px; max-width: 100%; }
.card.error { border-color: #c33; }
.title { font-weight: 600; margin-bottom: 4px; word-break: break-all; }
.box { position: relative; min-width: 96px; min-height: 64px; background: #111;
       display: flex; align-items: center; justify-content: center; }
.box img { display: block; max-width: 100%; height: auto; }
.gallery .box img { max-width: 480px; }
.placeholder { color: #777; padding: 20px; }
.overlay { position: absolute; inset: 0; background: rgba(40, 0, 0, 0.82); color: #ffd0d0;
           overflow: auto; padding: 8px; font: 12px/1.35 ui-monospace, monospace;
           white-space: pre-wrap; word-break: break-word; }
.overlay .head { color: #fff; font-weight: 600; margin-bottom: 4px; }
.meta { color: #9aa0a8; margin-top: 4px; font-variant-numeric: tabular-nums; }
.warnings { color: #e8c860; font: 12px/1.35 ui-monospace, monospace; white-space: pre-wrap;
            margin-top: 4px; }
[hidden] { display: none !important; }
"""

SCRIPT = r"""
"use strict";
(function () {
  const G = window.__ggl = { state: null, frames: [], shown: {}, events: 0, errors: 0 };
  const main = document.getElementById("scenes");
  const conn = document.getElementById("conn");
  const cards = new Map();

  function el(tag, cls, parent) {
    const e = document.createElement(tag);
    if (cls) e.className = cls;
    if (parent) parent.appendChild(e);
    return e;
  }

  function card(s) {
    let c = cards.get(s.id);
    if (c) return c;
    const root = el("section", "card", main);
    root.dataset.scene = String(s.id);
    const title = el("div", "title", root);
    const box = el("div", "box", root);
    const ph = el("div", "placeholder", box);
    ph.textContent = "rendering\u2026";
    const overlay = el("div", "overlay", box);
    overlay.hidden = true;
    const meta = el("div", "meta", root);
    const warns = el("div", "warnings", root);
    warns.hidden = true;
    c = { root, title, box, ph, img: null, overlay, meta, warns, shown: 0, loading: 0 };
    cards.set(s.id, c);
    return c;
  }

  async function load(s, c) {
    const v = s.version;
    c.loading = v;
    const im = new Image();
    im.alt = s.name;
    im.src = "/frame/" + s.id + ".png?v=" + v;
    try {
      await im.decode();
    } catch (e) {
      if (c.loading === v) c.loading = 0;   // retry on the next event
      return;
    }
    if (v <= c.shown) return;               // an older frame finished after a newer one
    im.className = "frame";
    im.dataset.version = String(v);
    if (c.img) c.box.replaceChild(im, c.img); else c.box.insertBefore(im, c.overlay);
    c.img = im;
    c.shown = v;
    c.ph.hidden = true;
    G.shown[s.id] = v;
    G.frames.push({ id: s.id, v: v, t: Date.now() });
    if (G.frames.length > 1000) G.frames.splice(0, 500);
  }

  function update(s) {
    const c = card(s);
    c.title.textContent = s.name;
    const bad = s.errors !== null;
    c.root.classList.toggle("error", bad);
    c.overlay.hidden = !bad;
    if (bad) {
      c.overlay.textContent = "";
      const head = el("div", "head", c.overlay);
      head.textContent = s.has_frame ? "error \u2014 showing the last good image" : "error";
      const body = el("div", "lines", c.overlay);
      body.textContent = s.errors.join("\n");
    }
    if (!s.has_frame && !bad) c.ph.textContent = "rendering\u2026";
    if (!s.has_frame && bad) c.ph.textContent = "";
    let m = s.has_frame ? (s.width + "\u00d7" + s.height + " \u00b7 " + s.ms.toFixed(1) + " ms render"
                           + " \u00b7 frame " + s.version) : "no image yet";
    if (s.status === "rendering") m += " \u00b7 rendering\u2026";
    if (bad) m += " \u00b7 error";
    c.meta.textContent = m;
    c.warns.hidden = s.warnings.length === 0;
    c.warns.textContent = s.warnings.map(function (w) { return "warning: " + w; }).join("\n");
    if (s.has_frame && s.version > c.shown && s.version > c.loading) load(s, c);
  }

  function apply(state) {
    G.state = state;
    G.events += 1;
    document.body.classList.toggle("gallery", state.mode === "dir");
    document.getElementById("root").textContent = state.root;
    if (state.mode === "dir" && state.scenes.length === 0) {
      main.textContent = "no *.yaml scenes in this folder yet";
      return;
    }
    if (main.firstChild && main.firstChild.nodeType === 3) main.textContent = "";
    state.scenes.forEach(update);
    G.errors = state.scenes.filter(function (s) { return s.errors !== null; }).length;
    document.title = (G.errors ? "\u2716 " : "") + "ggl watch \u2014 " + state.root;
  }

  const es = new EventSource("/events");
  es.onopen = function () { conn.textContent = "live"; conn.className = ""; };
  es.onerror = function () { conn.textContent = "disconnected \u2014 retrying\u2026"; conn.className = "down"; };
  es.onmessage = function (e) { apply(JSON.parse(e.data)); };
})();
"""


def _csp_hash(text: str) -> str:
    return "'sha256-" + base64.b64encode(hashlib.sha256(text.encode("utf-8")).digest()).decode("ascii") + "'"


CONTENT_SECURITY_POLICY = (
    "default-src 'none'; "
    f"script-src {_csp_hash(SCRIPT)}; style-src {_csp_hash(STYLE)}; "
    "img-src 'self' data:; connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'"
)


def page_html(title: str) -> bytes:
    t = html.escape(title)
    doc = (
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
        "<link rel=\"icon\" href=\"data:,\">"
        f"<title>ggl watch \u2014 {t}</title><style>{STYLE}</style></head>\n"
        f"<body><header><b>ggl watch</b><span id=\"root\">{t}</span>"
        "<span id=\"conn\">connecting\u2026</span></header>\n"
        "<main id=\"scenes\"></main>\n"
        f"<script>{SCRIPT}</script></body></html>\n"
    )
    return doc.encode("utf-8")
