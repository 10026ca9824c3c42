"""The preview page (one HTML document, inline CSS and JS, no external resources).

The page subscribes to ``/events`` (server-sent events carrying the whole state as JSON) and,
for every scene whose frame ``version`` moved, loads ``/frame/<id>.png?v=N`` into a detached
``Image``, waits for ``decode()`` and only then swaps it in for the shown one, so there is no
reload and no flicker. Errors are drawn as an overlay over the last good image. For tests and
the latency benchmark, ``window.__ggl`` exposes the last state and a log of decoded frames
``{id, v, f, t}`` (``t`` is ``Date.now()`` when the frame was on screen, ``f`` the animation
frame), ``shown`` (id -> version on screen) and ``cur`` (id -> animation frame on screen).

An animated scene's card (the state gives it ``frames`` and ``fps``) has a play/pause button,
a frame scrubber (a range input 0..frames-1) and the frame number and time on screen. Its
images come from ``/frame/<id>.png?v=N&f=K`` (``fetch``, so the reply's ``X-Frame-Index``
says which frame it is; shown through a ``blob:`` URL). One request per card is in flight at
a time; the newest wish (a scrubber position, the next frame of playback) waits for it and
replaces any older one. Playing follows the clock at ``fps``: after each frame it asks for the
frame due now, skipping those it had no time for, or waits for the next one when ahead; it
loops. A save (a new ``version``) re-requests the frame on screen, clamped to the new clip.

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
.anim { display: flex; gap: 8px; align-items: center; margin-top: 4px; }
.anim button { min-width: 2.6em; background: #33373d; color: #fff; border: 1px solid #555;
               border-radius: 3px; padding: 2px 6px; font: inherit; cursor: pointer; }
.anim .scrub { flex: 1; min-width: 120px; }
.anim .pos { color: #9aa0a8; font-variant-numeric: tabular-nums; white-space: nowrap; }
.ferr { color: #ff9090; font: 12px/1.35 ui-monospace, monospace; white-space: pre-wrap; margin-top: 4px; }
[hidden] { display: none !important; }
"""

SCRIPT = r"""
"use strict";
(function () {
  const G = window.__ggl = { state: null, frames: [], shown: {}, cur: {}, events: 0, errors: 0 };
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
    c = { id: s.id, root, title, box, ph, img: null, overlay, meta, warns, shown: 0, loading: 0,
          anim: null, url: null };
    cards.set(s.id, c);
    return c;
  }

  function show(c, im, v) {
    im.className = "frame";
    im.dataset.version = String(v);
    if (c.img) c.box.replaceChild(im, c.img); else c.box.insertBefore(im, c.overlay);
    c.img = im;
    c.ph.hidden = true;
  }

  // -- animated scenes ---------------------------------------------------------------
  function controls(c) {
    if (c.anim) return c.anim;
    const bar = el("div", "anim");
    c.root.insertBefore(bar, c.meta);
    const play = el("button", "play", bar);
    play.type = "button";
    const scrub = el("input", "scrub", bar);
    scrub.type = "range";
    scrub.min = "0";
    scrub.step = "1";
    scrub.setAttribute("aria-label", "frame");
    const pos = el("span", "pos", bar);
    const ferr = el("div", "ferr");
    c.root.insertBefore(ferr, c.meta);
    ferr.hidden = true;
    const a = c.anim = { bar, play, scrub, pos, ferr, frames: 1, fps: 24, cur: -1, want: null,
                         busy: false, playing: false, t0: 0, tick: 0, timer: 0, version: 0, ms: null };
    play.addEventListener("click", function () { setPlaying(c, !a.playing); });
    scrub.addEventListener("input", function () {
      if (a.playing) setPlaying(c, false);
      ask(c, Number(scrub.value));
    });
    label(c);
    return a;
  }

  function dropControls(c) {
    const a = c.anim;
    if (!a) return;
    setPlaying(c, false);
    a.bar.remove();
    a.ferr.remove();
    c.anim = null;
    c.shown = 0;                          // a still again: load its image the usual way
    c.loading = 0;
  }

  function label(c) {
    const a = c.anim;
    a.play.textContent = a.playing ? "\u275a\u275a" : "\u25b6";
    a.play.title = a.playing ? "pause" : "play";
    a.play.setAttribute("aria-label", a.play.title);
    const f = Math.max(0, a.cur);
    a.pos.textContent = "frame " + f + " / " + (a.frames - 1) + " \u00b7 " + (f / a.fps).toFixed(3) + " s";
  }

  function setPlaying(c, on) {
    const a = c.anim;
    if (a.timer) { clearTimeout(a.timer); a.timer = 0; }
    a.playing = on && a.frames > 1;
    if (a.playing) {
      const from = Math.max(0, a.want !== null ? a.want : a.cur);
      a.t0 = performance.now() - from * 1000 / a.fps;
      a.tick = from;
    }
    label(c);
    if (a.playing) advance(c);
  }

  // playback: the frame due now by the clock (frames it had no time for are skipped)
  function advance(c) {
    const a = c.anim;
    if (!a || !a.playing || a.busy || a.timer) return;
    const due = Math.floor((performance.now() - a.t0) * a.fps / 1000);
    if (due <= a.tick) {                  // ahead of the clock: wait for the next frame's time
      const at = a.t0 + (a.tick + 1) * 1000 / a.fps;
      a.timer = setTimeout(function () { a.timer = 0; advance(c); }, Math.max(1, at - performance.now()));
      return;
    }
    a.tick = due;
    ask(c, due % a.frames);
  }

  function ask(c, k) {
    const a = c.anim;
    a.want = Math.min(Math.max(0, k | 0), a.frames - 1);
    pump(c);
  }

  async function pump(c) {
    const a = c.anim;
    if (!a || a.busy || a.want === null) return;
    const k = a.want;
    a.want = null;
    a.busy = true;
    let retry = 0;
    try {
      const r = await fetch("/frame/" + c.id + ".png?v=" + a.version + "&f=" + k, { cache: "no-store" });
      if (r.ok) {
        const v = Number(r.headers.get("X-Frame-Version"));
        const f = Number(r.headers.get("X-Frame-Index"));
        const ms = r.headers.get("X-Render-Ms");
        const url = URL.createObjectURL(await r.blob());
        const im = new Image();
        im.alt = c.title.textContent;
        im.src = url;
        try { await im.decode(); } catch (e) { URL.revokeObjectURL(url); throw e; }
        if (c.anim !== a) { URL.revokeObjectURL(url); return; }
        im.dataset.frame = String(f);
        show(c, im, v);
        if (c.url) URL.revokeObjectURL(c.url);
        c.url = url;
        c.shown = Math.max(c.shown, v);
        a.cur = f;
        a.ms = ms === null ? a.ms : Number(ms);
        a.ferr.hidden = true;
        G.shown[c.id] = c.shown;
        G.cur[c.id] = f;
        G.frames.push({ id: c.id, v: v, f: f, t: Date.now() });
        if (G.frames.length > 1000) G.frames.splice(0, 500);
        if (a.want === null && !a.playing) a.scrub.value = String(f);
        if (a.playing) a.scrub.value = String(f);
        label(c);
      } else if (r.status === 503) {     // replaced by another page's request, or busy: try again
        retry = 100;
      } else {                            // this frame does not render, or is not in the clip (any more)
        a.ferr.textContent = (await r.text()).trim();
        a.ferr.hidden = false;
        if (a.playing) setPlaying(c, false);
      }
    } catch (e) {
      retry = 500;                        // the connection dropped: the server may be back soon
    } finally {
      a.busy = false;
    }
    if (c.anim !== a) return;
    if (retry && a.want === null && !a.playing) a.want = k;
    if (a.want === null && a.version > c.shown) a.want = Math.max(0, a.cur);   // a save came meanwhile
    if (retry) { setTimeout(function () { pump(c); if (a.playing) advance(c); }, retry); return; }
    if (a.want !== null) pump(c); else advance(c);
  }

  function updateAnim(c, s) {
    const a = controls(c);
    a.frames = s.frames;
    a.fps = s.fps;
    a.version = s.version;
    a.scrub.max = String(s.frames - 1);
    if (a.cur < 0) a.cur = s.frame;       // a new page starts where the server's image is
    if (a.cur > s.frames - 1) a.cur = s.frames - 1;
    if (a.frames < 2 && a.playing) setPlaying(c, false);
    if (!a.playing && a.want === null) a.scrub.value = String(a.cur);
    label(c);
    if (s.has_frame && s.version > c.shown && a.want === null && !a.busy) ask(c, a.cur);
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
    if (v <= c.shown || c.anim) return;     // an older frame finished after a newer one
    show(c, im, v);
    if (c.url) { URL.revokeObjectURL(c.url); c.url = null; }
    c.shown = v;
    G.shown[s.id] = v;
    G.cur[s.id] = 0;
    G.frames.push({ id: s.id, v: v, f: 0, t: Date.now() });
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
    const animated = s.frames !== null && s.frames !== undefined;
    let m = s.has_frame ? (s.width + "\u00d7" + s.height + " \u00b7 " + s.ms.toFixed(1) + " ms render"
                           + (animated ? " \u00b7 " + s.frames + " frames at " + s.fps + " fps \u00b7 version "
                              : " \u00b7 frame ") + s.version) : "no image yet";
    if (s.status === "rendering") m += " \u00b7 rendering\u2026";
    if (bad) m += " \u00b7 error";
    c.meta.textContent = m;
    c.warns.hidden = s.warnings.length === 0;
    c.warns.textContent = s.warnings.map(function (w) { return "warning: " + w; }).join("\n");
    if (animated) { updateAnim(c, s); return; }
    if (c.anim) dropControls(c);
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
    "img-src 'self' data: blob:; connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'"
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
