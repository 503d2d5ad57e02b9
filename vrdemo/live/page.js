// The live view's page: one EventSource, one card a session, redrawn as events arrive (never polled).
// The element ids and data attributes are listed in vrdemo/live/view.py; a test reads them.
"use strict";

// The first load may carry ?token=...: the server has set its cookie by now, so the query leaves the address bar.
if (location.search) history.replaceState(null, "", location.pathname);

// One colour an activity, the same in every session; the recogniser's activities have fixed ones.
const KNOWN_COLOURS = {
  Idle: "#c3c8d0", Reach: "#4e79a7", Take: "#f28e2b", Release: "#59a14f",
  PutSomethingSomewhere: "#b07aa1", Approach: "#edc948", Revolve: "#e15759", PinInHole: "#76b7b2",
};
const MORE_COLOURS = ["#9c755f", "#ff9da7", "#8cd17d", "#d37295", "#a0cbe8", "#86bcb6", "#f1ce63", "#499894"];
const colours = new Map(Object.entries(KNOWN_COLOURS));

function colourOf(activity) {
  if (!colours.has(activity)) colours.set(activity, MORE_COLOURS[(colours.size - 8) % MORE_COLOURS.length]);
  return colours.get(activity);
}

function textOn(hex) {  // dark text on light bars, white on dark ones
  const n = parseInt(hex.slice(1), 16), r = n >> 16, g = (n >> 8) & 255, b = n & 255;
  return (0.299 * r + 0.587 * g + 0.114 * b) > 150 ? "#1d2330" : "#ffffff";
}

const sessions = new Map();  // name -> session state and its elements

// ---- elements ------------------------------------------------------------------------------------

function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "text") e.textContent = v; else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

function swatch(activity) {
  // the colour set through the style object: the page's policy refuses inline style attributes
  const e = el("span", {class: "swatch"});
  e.style.backgroundColor = colourOf(activity);
  return e;
}

function fmtT(t) { return (t === null || t === undefined) ? "–" : Number(t).toFixed(1) + " s"; }
function list(xs) { return (xs && xs.length) ? xs.join(", ") : "–"; }

function newSession(name) {
  document.getElementById("empty")?.remove();
  const id = (suffix) => `${name}-${suffix}`;
  const s = {
    name, hands: ["left", "right"], objects: [], lookahead: 0, live: true, frames: 0, tProgress: 0,
    runs: {}, labelCells: {}, segmentCells: {}, steps: new Map(), robotCount: 0, dirty: true,
  };
  s.state = el("span", {id: id("state"), class: "badge", "data-state": "live", text: "live"});
  s.reason = el("span", {id: id("reason"), class: "reason"});
  s.source = el("span", {id: id("source"), class: "meta"});
  s.progress = el("span", {id: id("progress"), class: "meta", "data-frames": "0", "data-t": "0"});
  s.nowBody = el("tbody");
  s.canvas = el("canvas", {id: id("timeline"), class: "timeline", "data-runs": "0", "data-t-end": "0",
                           role: "img", "aria-label": `timeline of ${name}`});
  s.legend = el("div", {id: id("legend"), class: "legend"});
  s.planBody = el("tbody");
  s.planNone = el("p", {class: "none", text: "No step is final yet."});
  s.robot = el("div", {id: id("robot"), class: "robot-text", text: "No robot event yet."});
  s.robotDetail = el("pre", {id: id("robot-detail"), class: "robot-detail"});
  s.robotDetail.hidden = true;
  s.snapshot = el("img", {id: id("snapshot"), class: "snapshot", alt: `the robot's view of ${name}`});
  s.snapshot.hidden = true;
  s.files = el("div", {id: id("files"), class: "files"});
  s.section = el("section", {id: `session-${name}`, class: "session", "data-session": name, "data-state": "live"},
    el("header", {}, el("h2", {text: name}), s.state, s.reason, s.progress, s.source),
    el("table", {class: "now"},
      el("thead", {}, el("tr", {}, el("th", {text: "Channel"}), el("th", {text: "Current label"}),
                          el("th", {text: "Last segment"}))),
      s.nowBody),
    s.canvas, s.legend,
    el("div", {class: "lower"},
      el("div", {class: "plan"}, el("h3", {text: "Plan so far"}),
        el("table", {id: id("plan"), class: "plan"},
          el("thead", {}, el("tr", {}, ...["Step", "Activity", "Hands", "Objects", "Needs", "Time", "Robot"]
                                        .map((h) => el("th", {text: h})))),
          s.planBody),
        s.planNone),
      el("div", {class: "robot"}, el("h3", {text: "Robot"}), s.robot, s.snapshot, s.robotDetail)),
    s.files);
  // the newest session on top: with the server running one demonstration after another, the one going on now
  document.getElementById("sessions").prepend(s.section);
  s.canvas.addEventListener("mousemove", (ev) => { s.canvas.title = runAt(s, ev.offsetX, ev.offsetY); });
  sessions.set(name, s);
  setChannels(s, s.hands);
  return s;
}

function session(name) { return sessions.get(name) || newSession(name); }

function channelsOf(s) { return [...s.hands, "both"]; }

function setChannels(s, hands) {
  // the rows of the "now" table: one a hand, then the two hands together
  s.hands = hands;
  s.nowBody.replaceChildren();
  for (const ch of channelsOf(s)) {
    if (!s.runs[ch]) s.runs[ch] = [];
    const label = s.labelCells[ch] || el("span", {id: `${s.name}-${ch}-label`, class: "label",
      "data-session": s.name, "data-channel": ch, "data-activity": "", text: "no label yet"});
    const segment = s.segmentCells[ch] || el("span", {id: `${s.name}-${ch}-segment`, class: "segment",
      "data-session": s.name, "data-channel": ch});
    s.labelCells[ch] = label; s.segmentCells[ch] = segment;
    s.nowBody.append(el("tr", {}, el("td", {class: "channel", text: ch === "both" ? "both hands" : ch}),
                        el("td", {}, label), el("td", {}, segment)));
  }
  s.dirty = true;
}

function activityText(node, activity, extra) {
  // a swatch and the name, or "none"
  node.replaceChildren();
  if (activity) node.append(swatch(activity), activity);
  else node.append("none");
  for (const [cls, text] of extra) if (text) node.append(el("span", {class: cls, text}));
}

// ---- events --------------------------------------------------------------------------------------

const handlers = {
  session(s, e) {
    if (Array.isArray(e.hands) && e.hands.length) setChannels(s, e.hands);
    s.objects = e.objects || [];
    s.lookahead = Number(e.lookahead_s) || 0;
    const bits = [e.source && `from ${e.source}`, e.rate_hz && `${e.rate_hz} Hz`,
                  s.objects.length && `objects: ${s.objects.join(", ")}`,
                  e.lookahead_s !== undefined && `labels ${Number(e.lookahead_s).toFixed(2)} s behind`];
    s.source.textContent = bits.filter(Boolean).join(" · ");
  },
  label(s, e) {
    const ch = e.channel;
    if (!s.runs[ch]) { s.runs[ch] = []; if (ch !== "both" && !s.hands.includes(ch)) setChannels(s, [...s.hands, ch]); }
    s.runs[ch].push({activity: e.activity, t: Number(e.t), frame: e.frame});
    const cell = s.labelCells[ch];
    cell.dataset.activity = e.activity || "";
    cell.dataset.t = e.t; cell.dataset.frame = e.frame; cell.dataset.refinedBy = e.refined_by || "";
    activityText(cell, e.activity, [["since", `since ${fmtT(e.t)}`],
                                    ["refined", e.refined_by ? `(${e.refined_by})` : ""]]);
    s.tLabel = Math.max(s.tLabel || 0, Number(e.t));
  },
  progress(s, e) {
    s.frames = e.frames; s.tProgress = Number(e.t) || s.tProgress;
    showProgress(s);
  },
  segment(s, e) {
    const cell = s.segmentCells[e.channel];
    if (!cell) return;
    Object.assign(cell.dataset, {activity: e.activity || "", start: e.start, end: e.end,
                                 objectInHand: e.object_in_hand || "", objectActedOn: e.object_acted_on || ""});
    const objects = [e.object_in_hand && `holding ${e.object_in_hand}`, e.object_acted_on && `on ${e.object_acted_on}`];
    activityText(cell, e.activity, [["since", `${fmtT(e.t_start)} – ${fmtT(e.t_end)}`],
                                    ["since", objects.filter(Boolean).join(", ")]]);
    s.tSegment = Math.max(s.tSegment || 0, Number(e.t_end) || 0);
  },
  step(s, e) {
    s.planNone.remove();
    let row = s.steps.get(e.id);
    if (!row) {
      row = el("tr", {id: `${s.name}-step-${e.id}`, "data-step": e.id, "data-robot": ""});
      s.steps.set(e.id, row);
      s.planBody.append(row);
    }
    row.dataset.activity = e.activity || "";
    row.dataset.needs = (e.needs || []).join(" ");
    const robot = row.querySelector("td.robot")?.textContent || "–";
    const activity = el("td", {class: "activity"});
    activityText(activity, e.activity, []);
    row.replaceChildren(el("td", {class: "id", text: e.id}), activity, el("td", {text: list(e.hands)}),
      el("td", {class: "objects", text: list(e.objects)}), el("td", {class: "needs", text: list(e.needs)}),
      el("td", {text: `${fmtT(e.t_start)} – ${fmtT(e.t_end)}`}), el("td", {class: "robot", text: robot}));
  },
  robot(s, e) {
    const row = s.steps.get(e.step);
    const delay = (e.delay_s !== null && e.delay_s !== undefined) ? ` (+${Number(e.delay_s).toFixed(2)} s)` : "";
    if (row) {
      row.dataset.robot = e.status;
      row.querySelector("td.robot").textContent = e.status + delay;
    }
    s.robot.dataset.step = e.step ?? ""; s.robot.dataset.status = e.status;
    if (e.status === "finished") {          // the end: the verdict in a line, the report below it
      s.robot.textContent = e.ok ? "finished: the robot's assembly matches the demonstration"
                                 : "finished: the robot did NOT build what was demonstrated";
    } else {
      s.robot.textContent = `${e.step}: ${e.status}${delay}`;
    }
    s.robotDetail.textContent = e.detail || "";
    s.robotDetail.hidden = !e.detail;
    // a new picture may come with every robot event; the counter defeats the cache
    s.robotCount += 1;
    s.snapshot.hidden = false;
    s.snapshot.src = `/snapshot/${encodeURIComponent(s.name)}.png?n=${s.robotCount}`;
  },
  revised(s, e) {
    // steps published live that the plan written at the end does not have
    for (const id of e.steps || []) {
      const row = s.steps.get(id);
      if (row) { row.dataset.revised = "1"; row.title = "not in the final plan"; }
    }
  },
  end(s, e) {
    s.live = false;
    if (e.frames !== undefined) s.frames = e.frames;
    s.section.dataset.state = "ended"; s.state.dataset.state = "ended"; s.state.textContent = "ended";
    s.reason.textContent = e.reason || "";
    s.files.textContent = (e.files && e.files.length) ? `files: ${e.files.join(", ")}` : "";
    showProgress(s);
  },
};

function showProgress(s) {
  s.progress.dataset.frames = s.frames; s.progress.dataset.t = s.tProgress;
  s.progress.textContent = `${s.frames} frames · ${fmtT(s.tProgress)}`;
}

function onEvent(e) {
  if (!e || typeof e !== "object" || e.session === undefined) return;
  const s = session(String(e.session));
  const handle = handlers[e.event];
  if (handle) { handle(s, e); s.dirty = true; scheduleDraw(); }
}

// ---- the timeline --------------------------------------------------------------------------------

const ROW_H = 30, ROW_GAP = 6, LEFT = 92, RIGHT = 16, TOP = 6, AXIS_H = 34;

function niceStep(span, width) {
  // seconds between ticks, for about one tick every 80 pixels
  const wanted = span / Math.max(2, width / 80);
  for (const step of [0.5, 1, 2, 5, 10, 15, 30, 60, 120, 300, 600, 1200, 1800, 3600]) if (step >= wanted) return step;
  return 7200;
}

function labelledUntil(s) {
  // how far the labels reach: all of it once ended; while live, the frames in less the recogniser's lookahead
  const t = Math.max(s.tLabel || 0, s.tSegment || 0);
  return s.live ? Math.max(t, s.tProgress - s.lookahead) : Math.max(t, s.tProgress);
}

function draw(s) {
  const channels = channelsOf(s);
  const cssW = s.canvas.clientWidth || 800;
  const cssH = TOP + channels.length * (ROW_H + ROW_GAP) + AXIS_H;
  const ratio = window.devicePixelRatio || 1;
  s.canvas.style.height = cssH + "px";
  s.canvas.width = Math.round(cssW * ratio); s.canvas.height = Math.round(cssH * ratio);
  const g = s.canvas.getContext("2d");
  g.setTransform(ratio, 0, 0, ratio, 0, 0);
  g.clearRect(0, 0, cssW, cssH);
  const until = labelledUntil(s);
  const tEnd = Math.max(5, until);
  const plotW = cssW - LEFT - RIGHT;
  const x = (t) => LEFT + (Math.min(Math.max(t, 0), tEnd) / tEnd) * plotW;
  const seen = new Set();
  let runs = 0;
  g.font = "13px system-ui, sans-serif"; g.textBaseline = "middle";
  channels.forEach((ch, i) => {
    const y = TOP + i * (ROW_H + ROW_GAP);
    g.fillStyle = "#1d2330"; g.textAlign = "right";
    g.fillText(ch === "both" ? "both hands" : ch, LEFT - 10, y + ROW_H / 2);
    g.fillStyle = "#f2f4f8"; g.fillRect(LEFT, y, plotW, ROW_H);
    const rs = s.runs[ch] || [];
    rs.forEach((r, k) => {
      const t1 = k + 1 < rs.length ? rs[k + 1].t : until;
      runs += 1;
      if (!r.activity || t1 <= r.t) return;
      seen.add(r.activity);
      const x0 = x(r.t), x1 = x(t1), c = colourOf(r.activity);
      g.fillStyle = c; g.fillRect(x0, y, Math.max(1, x1 - x0), ROW_H);
      g.strokeStyle = "#ffffff"; g.lineWidth = 1; g.beginPath(); g.moveTo(x0 + 0.5, y); g.lineTo(x0 + 0.5, y + ROW_H); g.stroke();
      const w = g.measureText(r.activity).width;
      if (x1 - x0 > w + 8) { g.fillStyle = textOn(c); g.textAlign = "left"; g.fillText(r.activity, x0 + 4, y + ROW_H / 2); }
    });
  });
  s.geometry = {tEnd, plotW, until};
  drawAxis(g, s, tEnd, plotW, TOP + channels.length * (ROW_H + ROW_GAP), x, until);
  s.canvas.dataset.runs = runs; s.canvas.dataset.tEnd = tEnd.toFixed(2);
  showLegend(s, seen);
}

function runAt(s, px, py) {
  // the tooltip: which channel's run is under the pointer, and its times
  const gm = s.geometry, channels = channelsOf(s);
  const row = Math.floor((py - TOP) / (ROW_H + ROW_GAP));
  if (!gm || row < 0 || row >= channels.length || px < LEFT) return "";
  const t = ((px - LEFT) / gm.plotW) * gm.tEnd, rs = s.runs[channels[row]] || [];
  for (let k = rs.length - 1; k >= 0; k--) {
    if (rs[k].t <= t) {
      const t1 = k + 1 < rs.length ? rs[k + 1].t : gm.until;
      return t > t1 ? "" : `${channels[row]}: ${rs[k].activity || "no activity"}, ${fmtT(rs[k].t)} – ${fmtT(t1)}`;
    }
  }
  return "";
}

function drawAxis(g, s, tEnd, plotW, y, x, until) {
  const step = niceStep(tEnd, plotW);
  g.strokeStyle = "#5c6577"; g.fillStyle = "#5c6577"; g.lineWidth = 1; g.textAlign = "center"; g.textBaseline = "top";
  g.beginPath(); g.moveTo(LEFT, y + 0.5); g.lineTo(LEFT + plotW, y + 0.5); g.stroke();
  for (let t = 0; t <= tEnd + 1e-9; t += step) {
    const xt = Math.round(x(t)) + 0.5;
    g.beginPath(); g.moveTo(xt, y); g.lineTo(xt, y + 5); g.stroke();
    g.fillText(step < 1 ? t.toFixed(1) : String(Math.round(t)), xt, y + 7);
  }
  g.textAlign = "right"; g.fillText("time (s)", LEFT - 10, y + 7);
  if (s.live && until > 0) {  // where the labels reach now
    const xn = Math.round(x(until)) + 0.5;
    g.strokeStyle = "#c62828"; g.beginPath(); g.moveTo(xn, TOP - 4); g.lineTo(xn, y); g.stroke();
  }
}

function showLegend(s, seen) {
  const names = [...seen].sort((a, b) => (a in KNOWN_COLOURS ? 0 : 1) - (b in KNOWN_COLOURS ? 0 : 1) || a.localeCompare(b));
  const current = [...s.legend.children].map((c) => c.dataset.activity).join("\n");
  if (current === names.join("\n")) return;
  s.legend.replaceChildren(...names.map((a) => el("span", {class: "legend-item", "data-activity": a},
    swatch(a), a)));
}

let drawPending = false;
function scheduleDraw() {
  if (drawPending) return;
  drawPending = true;
  const run = () => { drawPending = false; for (const s of sessions.values()) if (s.dirty) { s.dirty = false; draw(s); } };
  // a hidden tab gets no animation frames: a timer then, so the page is right when it is looked at
  if (document.hidden) setTimeout(run, 100); else requestAnimationFrame(run);
}

window.addEventListener("resize", () => { for (const s of sessions.values()) s.dirty = true; scheduleDraw(); });
document.addEventListener("visibilitychange", () => { for (const s of sessions.values()) s.dirty = true; scheduleDraw(); });

// ---- the stream ----------------------------------------------------------------------------------

function reset() {
  // a (re)connection replays every session's history: start from nothing
  sessions.clear();
  document.getElementById("sessions").replaceChildren(
    el("p", {id: "empty", text: "Waiting for a session: start a demonstration and it appears here as its frames arrive."}));
}

function connect() {
  const status = document.getElementById("connection");
  const show = (state, text) => { status.dataset.state = state; status.textContent = text; };
  const source = new EventSource("/events");
  source.addEventListener("open", () => show("open", "connected"));
  source.addEventListener("reset", reset);
  source.addEventListener("message", (m) => { try { onEvent(JSON.parse(m.data)); } catch (err) { console.error(err); } });
  source.addEventListener("error", () => {
    if (source.readyState === EventSource.CLOSED) show("closed", "disconnected (reload the page)");
    else show("connecting", "reconnecting…");
  });
}

connect();
