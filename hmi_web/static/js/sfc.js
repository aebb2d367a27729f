// The live SFC view: the charts of the PLC's program files, laid out by the runtime (GET
// /api/plc/programs/{path}/sfc: boxes, bars, wires, and each step's X and T read now), drawn here as
// SVG and redrawn about three times a second while it is on screen, never while the screen or the
// tab is hidden. Active steps are lit; each step shows its T.

import { enc, get } from "./api.js";
import { h, svg } from "./dom.js";
import { clock } from "./timefmt.js";

const REFRESH_MS = 300;
const QUALIFIER_W = 34;

const route = (path) => `/api/plc/programs/${path.split("/").map(enc).join("/")}/sfc`;

const text = (x, y, content, cls = "", anchor = "start") =>
  svg("text", { x, y, class: cls, "text-anchor": anchor }, document.createTextNode(content));

function drawStep(step) {
  const g = svg("g", { class: "step", "data-step": step.name });
  g.append(svg("rect", { x: step.x, y: step.y, width: step.w, height: step.h, class: "box" }));
  if (step.initial) {
    const inner = { x: step.x + 4, y: step.y + 4, width: step.w - 8, height: step.h - 8, class: "box inner" };
    g.append(svg("rect", inner));
  }
  g.append(text(step.x + step.w / 2, step.y + step.h / 2 + 4, step.name, "name", "middle"));
  g.append(text(step.x + step.w / 2, step.y + step.h + 12, "", "elapsed", "middle"));
  g.append(svg("title", {}, document.createTextNode(step.name)));
  return g;
}

function drawTransition(t) {
  const g = svg("g", { class: "transition", "data-transition": t.index });
  g.append(svg("line", { x1: t.x - 12, y1: t.y + 1, x2: t.x + 12, y2: t.y + 1, class: "bar" }));
  const label = (t.name ? `${t.name}: ` : "") + t.condition + (t.priority === null ? "" : `  (priority ${t.priority})`);
  g.append(text(t.x + 18, t.y + 5, label, "condition"));
  return g;
}

function drawActions(block) {
  const g = svg("g", { class: "actions", "data-step": block.step });
  const rowH = block.h / Math.max(block.rows.length, 1); // the block's height, shared by its rows
  block.rows.forEach((row, k) => {
    const y = block.y + k * rowH;
    const base = y + rowH / 2 + 4;
    g.append(svg("rect", { x: block.x, y, width: QUALIFIER_W, height: rowH, class: "box" }));
    g.append(svg("rect", { x: block.x + QUALIFIER_W, y, width: block.w - QUALIFIER_W, height: rowH, class: "box" }));
    g.append(text(block.x + QUALIFIER_W / 2, base, row.qualifier, "qualifier", "middle"));
    const extra = [row.duration, row.indicator].filter(Boolean).join(", ");
    g.append(text(block.x + QUALIFIER_W + 6, base, extra ? `${row.action} (${extra})` : row.action, "action"));
  });
  return g;
}

function drawBar(bar) {
  const double = bar.kind.startsWith("simultaneous");
  const g = svg("g", { class: `branch ${bar.kind}` });
  const x2 = bar.x + Math.max(bar.w, 1);
  g.append(svg("line", { x1: bar.x, y1: bar.y, x2, y2: bar.y, class: "wire" }));
  if (double) g.append(svg("line", { x1: bar.x, y1: bar.y + 3, x2, y2: bar.y + 3, class: "wire" }));
  return g;
}

function drawJump(jump) {
  const g = svg("g", { class: "jump", "data-target": jump.target });
  const cx = jump.x + jump.w / 2;
  const tip = `${jump.x},${jump.y} ${jump.x + jump.w},${jump.y} ${cx},${jump.y + jump.h}`;
  g.append(svg("polygon", { points: tip, class: "arrow" }));
  g.append(text(cx + jump.w, jump.y + jump.h, jump.target, "target"));
  return g;
}

function drawChart(view) {
  const root = svg("svg", {
    width: view.width,
    height: view.height,
    viewBox: `0 0 ${view.width} ${view.height}`,
    class: "sfc",
  });
  root.append(svg("title", {}, document.createTextNode(view.pou)));
  for (const wire of view.wires) {
    root.append(svg("polyline", { points: wire.map(([x, y]) => `${x},${y}`).join(" "), class: "wire" }));
  }
  for (const bar of view.bars) root.append(drawBar(bar));
  for (const t of view.transitions) root.append(drawTransition(t));
  for (const jump of view.jumps) root.append(drawJump(jump));
  for (const block of view.actions) root.append(drawActions(block));
  for (const step of view.steps) root.append(drawStep(step));
  return root;
}

// the flags on an already drawn chart: only classes and read-outs change, so a hover stays
function showFlags(chart, view) {
  const active = new Set();
  for (const step of view.steps) {
    const g = chart.querySelector(`g.step[data-step="${CSS.escape(step.name)}"]`);
    if (!g) continue;
    g.classList.toggle("active", step.active === true);
    g.classList.toggle("unknown", view.live && step.active === null);
    g.querySelector(".elapsed").textContent = step.elapsed ?? "";
    g.querySelector("title").textContent =
      `${step.name}.X = ${step.active ?? "?"}, ${step.name}.T = ${step.elapsed ?? "?"}${step.detail ? ` (${step.detail})` : ""}`;
    if (step.active) active.add(step.name);
  }
  for (const g of chart.querySelectorAll("g.actions")) g.classList.toggle("active", active.has(g.dataset.step));
}

// visible(): whether the view is on screen (its screen shown and the browser tab visible)
export function createSfcView({ visible }) {
  const tabs = h("div", { class: "file-tabs", id: "sfc-files" });
  const pouPick = h("select", { id: "sfc-pou", "aria-label": "chart", hidden: true });
  const instancePick = h("select", { id: "sfc-instance", "aria-label": "program instance", hidden: true });
  const info = h("div", { class: "msg", id: "sfc-info" });
  const canvas = h("div", { class: "ladder-canvas sfc-canvas", id: "sfc-view" });
  const legend = h(
    "div",
    { class: "ladder-legend dim" },
    h("span", { class: "swatch on" }),
    " active step (its X), with the time it has been active (its T) under it; double border: the initial step",
    h("span", { class: "swatch unknown" }),
    " not known",
  );
  const root = h(
    "div",
    { class: "panel wide", id: "sfc-panel", hidden: true },
    h(
      "div",
      { class: "row", style: "justify-content: space-between" },
      h("h2", { style: "margin: 0" }, "SFC (live steps)"),
      h("div", { class: "row" }, pouPick, instancePick),
    ),
    h("div", { style: "margin-top: 8px" }, tabs),
    info,
    canvas,
    legend,
  );
  let files = [];
  let current = null;
  let timer = 0;
  let running = false;
  let probe = 0; // the latest setFiles: an older one's answers are dropped

  const renderTabs = () => {
    tabs.replaceChildren(
      ...files.map((path) => {
        const b = h("button", { type: "button", class: path === current ? "on" : "", dataset: { file: path } }, path);
        b.addEventListener("click", () => {
          current = path;
          pouPick.replaceChildren();
          instancePick.replaceChildren();
          renderTabs();
          restart();
        });
        return b;
      }),
    );
  };

  const pick = (select, names, chosen) => {
    select.hidden = names.length < 2;
    if ([...select.options].map((o) => o.value).join() !== names.join()) {
      select.replaceChildren(...names.map((n) => h("option", { value: n }, n)));
    }
    if (chosen) select.value = chosen;
  };

  const refresh = async () => {
    const query = new URLSearchParams();
    if (pouPick.value) query.set("pou", pouPick.value);
    if (instancePick.value) query.set("instance", instancePick.value);
    const view = await get(route(current) + (query.size ? `?${query}` : ""));
    const id = `${current} ${view.pou} ${view.instance} ${view.generation}`;
    let chart = canvas.firstElementChild;
    if (chart?.dataset.view !== id) {
      chart = drawChart(view);
      chart.dataset.view = id;
      canvas.replaceChildren(chart);
    }
    showFlags(chart, view);
    pick(pouPick, view.pous, view.pou);
    pick(instancePick, view.instances, view.instance);
    canvas.classList.remove("stale");
    info.className = view.live && !view.detail ? "msg" : "msg error";
    info.textContent = view.live
      ? `${view.pou} instance ${view.instance}, generation ${view.generation}: steps at ${clock(Date.now())}` +
        (view.detail ? `; ${view.detail}` : "")
      : view.detail;
  };

  const tick = async () => {
    timer = 0;
    if (!running || !current || !visible()) {
      running = false;
      return;
    }
    try {
      await refresh();
    } catch (err) {
      canvas.classList.add("stale"); // never old steps shown as live
      info.className = "msg error";
      info.textContent = `not live: ${err.message}`;
    }
    if (running && !timer) timer = setTimeout(tick, REFRESH_MS);
  };

  const restart = () => {
    clearTimeout(timer);
    running = true;
    tick();
  };

  pouPick.addEventListener("change", () => {
    instancePick.replaceChildren();
    restart();
  });
  instancePick.addEventListener("change", restart);
  document.addEventListener("visibilitychange", () => {
    if (!document.hidden && visible() && !running) restart();
  });

  return {
    root,
    // the program files of the PLC: the view offers those that hold a chart (asked once each)
    async setFiles(paths) {
      const mine = ++probe;
      const candidates = paths.filter((p) => !p.toLowerCase().endsWith(".ld"));
      const answers = await Promise.all(
        candidates.map((p) =>
          get(route(p)).then(
            () => p,
            () => null,
          ),
        ),
      );
      if (mine !== probe) return;
      files = answers.filter(Boolean);
      root.hidden = !files.length;
      if (!files.includes(current)) current = files[0] ?? null;
      renderTabs();
      if (files.length) restart();
    },
    // (re)start the refresh, e.g. when the screen is shown; it stops by itself once hidden
    start() {
      if (!running && current) restart();
    },
  };
}
