// nsil's page: matching snapshots, the graph and domain, episodes. No libraries: it ships
// with the wheel and works offline. Text from files is always set as text, never as HTML.
"use strict";

const $ = (id) => document.getElementById(id);

function el(tag, attrs, ...children) {
  const e = tag.startsWith("svg:")
    ? document.createElementNS("http://www.w3.org/2000/svg", tag.slice(4))
    : document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === "onclick") e.addEventListener("click", v);
    else if (k === "text") e.textContent = v;
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

async function api(path, body) {
  const opts = body === undefined ? {} : {
    method: "POST", headers: { "Content-Type": "application/json", "X-Nsil": "1" },
    body: JSON.stringify(body),
  };
  const r = await fetch(path, opts);
  if (!r.ok) {
    let reason = r.statusText;
    try { reason = (await r.json()).detail || reason; } catch (_) { /* not JSON */ }
    throw new Error(reason);
  }
  return r.json();
}

const q = (params) => new URLSearchParams(params).toString();

// ---- views -------------------------------------------------------------------------
function show(view, reload = true) {
  for (const v of ["matching", "graph", "episodes"]) {
    $("view-" + v).hidden = v !== view;
    $("tab-" + v).classList.toggle("on", v === view);
  }
  if (reload && view !== "matching") loadOutputs();
}
for (const b of document.querySelectorAll("nav button")) {
  b.addEventListener("click", () => show(b.dataset.view));
}

// ---- matching ----------------------------------------------------------------------
let current = null; // the open question's id
let showAll = false;

async function poll() {
  try {
    const s = await api("/api/matching");
    renderMatching(s);
  } catch (e) {
    $("match-progress").textContent = "the server does not answer (" + e.message + ")";
  }
  setTimeout(poll, 400);
}

function renderMatching(s) {
  $("match-none").hidden = s.active;
  if (!s.active) { $("match-question").hidden = $("match-wait").hidden = true; return; }
  const of = s.total ? ` of ${s.total}` : "";
  $("match-progress").textContent =
    `${s.answered} answers saved (${s.asked} given on this page) · snapshot ${s.seen}${of}` +
    ` · ${s.states} states found` + (s.restarts ? ` · rebuilt ${s.restarts}x after undo` : "");
  $("match-undo").disabled = !s.can_undo;
  if (s.done) {
    $("match-done").hidden = false;
    $("match-done").textContent = "Done: " + s.done;
    $("match-question").hidden = $("match-wait").hidden = true;
    return;
  }
  const question = s.question;
  $("match-question").hidden = !question;
  $("match-wait").hidden = !!question;
  if (!question || question.id === current) return;
  current = question.id;
  $("match-error").textContent = "";
  $("match-snapshot").src = "/api/matching/picture?" + q({ which: "question", question: question.id });
  drawCandidates(question);
}

function drawCandidates(question) {
  const box = $("match-candidates");
  box.replaceChildren();
  const ranked = showAll ? question.ranked : question.ranked.slice(0, 4);
  ranked.forEach((c, i) => {
    const key = i < 9 ? String(i + 1) : null;
    const pick = el("button", { onclick: () => answer(c.state), "data-state": c.state,
      class: "pick" }, `Same as state ${c.state}`, ...(key ? [" ", el("kbd", { text: key })] : []));
    box.append(el("div", { class: "candidate" },
      el("img", { src: "/api/matching/picture?" + q({ which: "state", index: c.state,
        question: question.id }), alt: `known state ${c.state}` }),
      pick, el("div", { class: "distance", text: `${(100 * c.distance).toFixed(2)} % pixels differ` })));
  });
  if (!question.ranked.length) box.append(el("p", { text: "No state is known yet: this is the first." }));
  $("match-all").hidden = question.ranked.length <= 4;
  $("match-all").textContent = showAll ? "Show the nearest four" : `Show all ${question.ranked.length} known states`;
}

async function answer(state) {
  if (current === null) return;
  try {
    const s = await api("/api/matching/answer", { question: current, state });
    renderMatching(s);
  } catch (e) {
    $("match-error").textContent = e.message;
  }
}

async function undo() {
  try {
    current = null;
    renderMatching(await api("/api/matching/undo", {}));
  } catch (e) {
    $("match-error").textContent = e.message;
  }
}

$("match-new").addEventListener("click", () => answer(null));
$("match-undo").addEventListener("click", undo);
$("match-all").addEventListener("click", async () => {
  showAll = !showAll;
  const s = await api("/api/matching");
  if (s.question) drawCandidates(s.question);
});
document.addEventListener("keydown", (ev) => {
  if ($("view-matching").hidden || ev.ctrlKey || ev.metaKey || ev.altKey) return;
  if (ev.key === "n" || ev.key === "N") answer(null);
  else if (ev.key === "u" || ev.key === "U") undo();
  else if (/^[1-9]$/.test(ev.key)) {
    const picks = document.querySelectorAll("#match-candidates button.pick");
    const b = picks[Number(ev.key) - 1];
    if (b) answer(Number(b.dataset.state));
  }
});

// ---- outputs -----------------------------------------------------------------------
let outputs = [];

async function loadOutputs() {
  const r = await api("/api/outputs");
  $("project").textContent = "project: " + r.root;
  outputs = r.outputs;
  fill($("graph-pick"), "graph", false);
  fill($("domain-pick"), "domain", true);
  fill($("episodes-pick"), null, false, ["evaluation", "episodes"]);
  return r;
}

function fill(select, kind, optional, kinds) {
  const keep = select.value;
  const ids = outputs.filter((o) => (kinds ? kinds.includes(o.kind) : o.kind === kind)).map((o) => o.id);
  select.replaceChildren(...(optional ? [el("option", { value: "", text: "(none)" })] : []),
    ...ids.map((id) => el("option", { value: id, text: id })));
  if (ids.includes(keep)) select.value = keep;
  if (select.value !== keep || !select.dataset.loaded) { select.dataset.loaded = "1"; select.dispatchEvent(new Event("change")); }
}

// ---- graph and domain --------------------------------------------------------------
let graph = null;
let domain = null;
let chosen = null;

$("graph-pick").addEventListener("change", async () => {
  const id = $("graph-pick").value;
  graph = id ? await api("/api/graph?" + q({ id })) : null;
  chosen = null;
  drawGraph();
});
$("domain-pick").addEventListener("change", async () => {
  const id = $("domain-pick").value;
  domain = id ? await api("/api/domain?" + q({ id })) : null;
  $("domain-pddl").textContent = domain ? (domain.pddl || "(no domain.pddl beside it)") : "(choose a learned domain)";
  if (chosen) showNode(chosen);
});

function layers(g) {
  // Breadth-first from the initial state: each layer one column.
  const out = new Map(g.edges.map((e) => [e.source, []]));
  for (const e of g.edges) out.get(e.source).push(e.target);
  const start = (g.nodes.find((n) => n.init) || g.nodes[0] || {}).id;
  const depth = new Map([[start, 0]]);
  const queue = [start];
  while (queue.length) {
    const n = queue.shift();
    for (const m of out.get(n) || []) if (!depth.has(m)) { depth.set(m, depth.get(n) + 1); queue.push(m); }
  }
  let far = Math.max(0, ...depth.values());
  for (const n of g.nodes) if (!depth.has(n.id)) depth.set(n.id, ++far);
  return depth;
}

function ordered(columns, g) {
  // Each column after the first sorted by the mean place of its nodes' neighbours in the
  // column before (the barycentre heuristic): fewer crossings than the file's order.
  const near = new Map(g.nodes.map((n) => [n.id, []]));
  for (const e of g.edges) { near.get(e.source)?.push(e.target); near.get(e.target)?.push(e.source); }
  const keys = [...columns.keys()].sort((a, b) => a - b);
  for (let k = 1; k < keys.length; k++) {
    const before = new Map(columns.get(keys[k - 1]).map((id, i) => [id, i]));
    const centre = (id) => {
      const places = near.get(id).filter((m) => before.has(m)).map((m) => before.get(m));
      return places.length ? places.reduce((a, b) => a + b, 0) / places.length : Infinity;
    };
    const ids = columns.get(keys[k]);
    const score = new Map(ids.map((id) => [id, centre(id)]));
    ids.sort((a, b) => score.get(a) - score.get(b) || ids.indexOf(a) - ids.indexOf(b));
  }
}

$("graph-fit").addEventListener("change", () => drawGraph());

function drawGraph() {
  const svg = $("graph-svg");
  svg.replaceChildren();
  svg.classList.remove("focused");
  if (!graph) return;
  const depth = layers(graph);
  const columns = new Map();
  for (const n of graph.nodes) {
    const d = depth.get(n.id);
    if (!columns.has(d)) columns.set(d, []);
    columns.get(d).push(n.id);
  }
  ordered(columns, graph);
  const cols = Math.max(...columns.keys()) + 1;
  const rows = Math.max(...[...columns.values()].map((c) => c.length));
  const W = 90, H = 70;
  const width = Math.max(900, cols * (W + 40)), height = Math.max(560, rows * (H + 24));
  svg.setAttribute("viewBox", `0 0 ${width} ${height}`);
  // Fitted, a big graph shrinks to the box; else it keeps its size and the box scrolls.
  const fit = $("graph-fit").checked;
  svg.setAttribute("width", fit ? 898 : width);
  svg.setAttribute("height", fit ? 558 : height);
  const at = new Map();
  for (const [d, ids] of columns) {
    ids.forEach((id, i) => at.set(id, [20 + d * (width - 40 - W) / Math.max(1, cols - 1),
      (i + 0.5) * height / ids.length - H / 2]));
  }
  const arrow = el("svg:marker", { id: "arrow", viewBox: "0 0 10 10", refX: 5, refY: 5,
    markerWidth: 7, markerHeight: 7, orient: "auto" }, el("svg:path", { d: "M 0 0 L 10 5 L 0 10 z", fill: "#78909c" }));
  svg.append(el("svg:defs", {}, arrow));
  for (const e of graph.edges) {
    const [x1, y1] = at.get(e.source) || [0, 0], [x2, y2] = at.get(e.target) || [0, 0];
    const bend = e.source < e.target ? 18 : -18;
    const a = [x1 + W / 2, y1 + H / 2], b = [x2 + W / 2, y2 + H / 2];
    const c = [(x1 + x2) / 2 + W / 2 + bend, (y1 + y2) / 2 + H / 2 + bend];
    // The curve split at its middle, where the arrowhead shows the direction.
    const m = [(a[0] + 2 * c[0] + b[0]) / 4, (a[1] + 2 * c[1] + b[1]) / 4];
    const c1 = [(a[0] + c[0]) / 2, (a[1] + c[1]) / 2], c2 = [(c[0] + b[0]) / 2, (c[1] + b[1]) / 2];
    const path = el("svg:path", { class: "edge", "marker-mid": "url(#arrow)",
      d: `M ${a} Q ${c1} ${m} Q ${c2} ${b}`, "data-source": e.source, "data-target": e.target });
    path.append(el("svg:title", { text: `${e.source} → ${e.target}: ${e.label}(${(e.entities || []).join(", ")})` }));
    svg.append(path);
  }
  for (const n of graph.nodes) {
    const [x, y] = at.get(n.id);
    const g = el("svg:g", { class: "node" + (n.init ? " init" : ""), transform: `translate(${x},${y})`,
      "data-node": n.id });
    g.append(el("svg:rect", { width: W, height: H, rx: 4 }));
    if (n.picture) {
      g.append(el("svg:image", { href: "/api/graph/picture?" + q({ id: graph.id, node: n.id }),
        x: 2, y: 2, width: W - 4, height: H - 16 }));
    }
    g.append(el("svg:text", { x: 4, y: H - 4, text: n.id + (n.init ? " (initial)" : "") }));
    g.addEventListener("click", () => showNode(n.id));
    svg.append(g);
  }
}

function showNode(id) {
  chosen = id;
  for (const g of document.querySelectorAll("#graph-svg .node")) g.classList.toggle("chosen", g.dataset.node === id);
  // The chosen state's transitions stand out; the others fade (a big graph is a thicket).
  $("graph-svg").classList.add("focused");
  for (const p of document.querySelectorAll("#graph-svg .edge")) {
    p.classList.toggle("near", p.dataset.source === id || p.dataset.target === id);
  }
  const n = graph.nodes.find((m) => m.id === id);
  const box = $("graph-node");
  box.replaceChildren(el("h3", { text: `State ${id}` + (n.init ? " (initial)" : "") }));
  if (n.picture) box.append(el("img", { src: "/api/graph/picture?" + q({ id: graph.id, node: id }), alt: `state ${id}` }));
  if (n.detected) box.append(el("p", { text: "Detector: " + n.detected.map((a) => "(" + a.join(" ") + ")").join(" ") }));
  const out = graph.edges.filter((e) => e.source === id);
  box.append(el("p", { text: `${out.length} transitions out: ` +
    out.map((e) => `${e.label}(${(e.entities || []).join(",")}) → ${e.target}`).join("; ") }));
  if (domain) {
    const inst = domain.instances.find((i) => id in i.valuations);
    box.append(el("h4", { text: "Learned predicates that hold" }));
    box.append(el("pre", { class: "valuation", text: inst ? (inst.valuations[id].join("\n") || "(none)") :
      "(this domain has no valuation of this state: learned from another graph?)" }));
  }
}

// ---- episodes ----------------------------------------------------------------------
$("episodes-pick").addEventListener("change", async () => {
  const id = $("episodes-pick").value;
  const table = $("episodes-summary"), tasks = $("episodes-tasks"), plot = $("episodes-plot");
  table.replaceChildren(); tasks.replaceChildren(); plot.hidden = true;
  if (!id) return;
  const r = await api("/api/episodes?" + q({ id }));
  if (r.summary.length) {
    const cols = Object.keys(r.summary[0]).filter((k) => typeof r.summary[0][k] !== "object");
    table.append(el("tr", {}, ...cols.map((c) => el("th", { text: c }))));
    for (const row of r.summary) table.append(el("tr", {}, ...cols.map((c) => el("td", { text: String(row[c]) }))));
  }
  if (r.plot) { plot.src = "/api/episodes/plot?" + q({ id }); plot.hidden = false; }
  r.tasks.forEach((t, i) => {
    const ops = t.operators.map((o, j) => {
      const li = el("li", { class: o.success ? "ok" : "miss",
        text: `${o.label}(${(o.args || []).join(", ")}) ${o.success ? "reached its effect" : "missed"}` +
          (o.expected ? ` (expected ${o.expected}, reached ${o.reached})` : "") });
      if (o.pictures) {
        for (const which of ["start", "end"]) {
          li.append(" ", el("img", { class: "op-picture", alt: `${which} of operator ${j + 1}`,
            src: "/api/episodes/picture?" + q({ id, task: i, op: j, which }) }));
        }
      }
      return li;
    });
    if (t.misses.length) ops.push(el("li", { class: "miss", text: "missed: " + t.misses.join("; ") }));
    tasks.append(el("div", { class: "task" },
      el("strong", { class: t.success ? "ok" : "miss", text: `Task ${i + 1} ${t.kind || ""}: ${t.success ? "solved" : "FAILED"}` }),
      ` ${t.start} → ${t.goal}` + (t.reason ? ` — ${t.reason}` : "") + (t.plans ? ` · ${t.plans} plan(s)` : ""),
      el("ul", {}, ...ops)));
  });
});

// ---- start ---------------------------------------------------------------------------
(async () => {
  const r = await loadOutputs();
  show(r.matching ? "matching" : "graph", false);
  poll();
})();
