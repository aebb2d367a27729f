// Trends: uPlot with several pens, one y-axis per unit; live (appended from the WebSocket and
// decimated to the window) or historical (GET /api/history); pause, drag to zoom (double-click or
// "Live" to go back), a cursor read-out in the legend, and CSV export of exactly what is shown.

import uPlot from "../vendor/uplot/uPlot.esm.js";
import { enc, get } from "./api.js";
import { DEFAULT_PENS, PEN_GROUPS } from "./bindings.js";
import * as catalog from "./catalog.js";
import { csv, download, h, toast } from "./dom.js";
import * as live from "./live.js";
import { clock, duration, stamp } from "./timefmt.js";

const WINDOWS_S = [10, 30, 60, 300, 900, 3600, 8 * 3600, 24 * 3600];
const MAX_POINTS = 2000; // per window: live samples closer than window/MAX_POINTS are skipped
const REDRAW_MS = 100;
const GAP_MIN_MS = 2000; // history samples further apart than this (or 4 buckets) are drawn as a break
const MIN_WIDTH = 240; // the chart follows its box down to a 320 px phone
// 420 px tall, less on a short or narrow screen so the controls and the legend stay in view
const chartHeight = () => Math.round(Math.min(420, Math.max(220, innerHeight * 0.45)));
const PEN_COLOURS = [1, 2, 3, 4, 5, 6].map((i) =>
  getComputedStyle(document.documentElement).getPropertyValue(`--pen-${i}`).trim(),
);
const AXIS = { stroke: "#8d949c", grid: { stroke: "#33383d", width: 1 }, ticks: { stroke: "#3b4046", width: 1 } };

// Aligned samples: t (epoch ms) and one column per pen, trimmed to the window.
class Samples {
  constructor(pens) {
    this.pens = pens;
    this.t = [];
    this.cols = pens.map(() => []);
  }

  // History as returned by the server, with a break (a row of nulls) wherever samples are missing
  // for longer than `gapMs`, so a line never bridges a time when nothing was recorded.
  static fromHistory(pens, body, gapMs) {
    const s = new Samples(pens);
    const series = pens.map((p) => body.series[p] ?? []);
    body.t.forEach((t, i) => {
      if (i > 0 && t - body.t[i - 1] > gapMs)
        s.push(
          body.t[i - 1] + 1,
          pens.map(() => null),
        );
      s.push(
        t,
        series.map((col) => col[i] ?? null),
      );
    });
    return s;
  }

  push(t, values) {
    this.t.push(t);
    values.forEach((v, i) => this.cols[i].push(v));
  }

  lastT() {
    return this.t.length ? this.t[this.t.length - 1] : -Infinity;
  }

  // drops samples older than `from`, in batches so the arrays are not shifted on every sample
  trim(from) {
    let n = 0;
    while (n < this.t.length && this.t[n] < from) n++;
    if (n > 64 || (n > 0 && n === this.t.length)) {
      this.t.splice(0, n);
      this.cols.forEach((c) => c.splice(0, n));
    }
  }

  data() {
    return [this.t, ...this.cols];
  }
}

// y range with a margin, and at least ±0.5 around a flat line (uPlot would show 0..100 for all zeros)
function padRange(u, lo, hi) {
  if (lo === null || hi === null) return [-1, 1];
  const pad = Math.max((hi - lo) * 0.08, 0.5);
  return [lo - pad, hi + pad];
}

function buildChart(target, pens, width, onZoom) {
  const scales = { x: { time: true } };
  const axes = [
    {
      ...AXIS,
      space: 80,
      values: (u, splits, _ax, _space, incr) => splits.map((v) => clock(v, { seconds: incr < 60000 })),
    },
  ];
  const units = [...new Set(pens.map((p) => catalog.find(p)?.unit ?? ""))];
  units.forEach((unit, i) => {
    const key = `y:${unit}`;
    scales[key] = { auto: true, range: padRange };
    const only = pens.filter((p) => (catalog.find(p)?.unit ?? "") === unit);
    axes.push({
      ...AXIS,
      scale: key,
      side: i % 2 ? 1 : 3,
      label: unit || "(no unit)",
      labelSize: 18,
      size: 56,
      grid: { show: i === 0, ...AXIS.grid },
      stroke: only.length === 1 ? PEN_COLOURS[pens.indexOf(only[0]) % PEN_COLOURS.length] : AXIS.stroke,
    });
  });
  const series = [
    { value: (u, v) => (v === null ? "—" : stamp(v)) },
    ...pens.map((p, i) => {
      const tag = catalog.find(p);
      return {
        label: `${p}${tag?.unit ? ` [${tag.unit}]` : ""}`,
        scale: `y:${tag?.unit ?? ""}`,
        stroke: PEN_COLOURS[i % PEN_COLOURS.length],
        width: 1.5,
        points: { show: false },
        spanGaps: false,
        value: (u, v) => (v === null || v === undefined ? "—" : v.toFixed(3)),
      };
    }),
  ];
  return new uPlot(
    {
      width,
      height: chartHeight(),
      ms: 1,
      scales,
      axes,
      series,
      cursor: { drag: { x: true, y: false, setScale: false } },
      legend: { live: true },
      hooks: {
        setSelect: [
          (u) => {
            if (u.select.width < 4) return;
            const min = u.posToVal(u.select.left, "x");
            const max = u.posToVal(u.select.left + u.select.width, "x");
            u.setSelect({ left: 0, top: 0, width: 0, height: 0 }, false);
            onZoom(min, max);
          },
        ],
      },
    },
    [[], ...pens.map(() => [])],
    target,
  );
}

export function mountTrends(root) {
  const windowSel = h(
    "select",
    { id: "trend-window", "aria-label": "time window" },
    WINDOWS_S.map((s) => h("option", { value: s }, duration(s))),
  );
  windowSel.value = "60";
  const endInput = h("input", {
    type: "datetime-local",
    step: 1,
    id: "trend-end",
    title: "end of a historical window; empty = live",
  });
  const pauseBtn = h("button", { type: "button", id: "trend-pause" }, "Pause");
  const liveBtn = h("button", { type: "button", id: "trend-live" }, "Live");
  const csvBtn = h("button", { type: "button", id: "trend-csv" }, "Export CSV");
  const stateLabel = h("span", { class: "trend-state", id: "trend-state" }, "");
  // optional pen groups (bindings.js): one button adds or removes the whole group, shown when the
  // bench has the group's tags as trend pens
  const groupBtns = Object.entries(PEN_GROUPS).map(([group, names]) => {
    const b = h("button", { type: "button", id: `trend-group-${group}`, hidden: true }, `Pens: ${group}`);
    b.addEventListener("click", () => {
      const trended = names.filter((n) => catalog.find(n)?.trend);
      const all = trended.every((n) => pens.includes(n));
      pens = all ? pens.filter((p) => !trended.includes(p)) : [...pens, ...trended.filter((n) => !pens.includes(n))];
      renderPens();
      rebuild();
    });
    return [b, names];
  });
  const penBox = h("div", { class: "pens", id: "trend-pens" });
  const chartBox = h("div", { class: "chart", id: "trend-chart" });
  root.append(
    h(
      "div",
      { class: "panel" },
      h(
        "div",
        { class: "trend-tools" },
        h("h2", { style: "margin: 0" }, "Trend"),
        h("label", {}, "Window ", windowSel),
        h("label", {}, "End ", endInput),
        pauseBtn,
        liveBtn,
        csvBtn,
        ...groupBtns.map(([b]) => b),
        stateLabel,
      ),
      h("div", { style: "margin: 10px 0" }, penBox),
      chartBox,
      h("div", { class: "dim" }, "Drag across the chart to zoom; double-click or Live to return to the live window."),
    ),
  );

  let pens = [];
  let chart = null;
  let samples = new Samples([]);
  let mode = "live"; // live | paused | zoom | history
  let shown = null; // the Samples on screen in zoom/history modes
  let lastDraw = 0;
  let drawTimer = 0;
  let loadSeq = 0;

  const windowMs = () => Number(windowSel.value) * 1000;
  const width = () => Math.max(MIN_WIDTH, chartBox.clientWidth || root.clientWidth - 40);

  const setMode = (m) => {
    mode = m;
    pauseBtn.textContent = m === "paused" ? "Resume" : "Pause";
    pauseBtn.disabled = m === "zoom" || m === "history";
    stateLabel.textContent = { live: "LIVE", paused: "PAUSED", zoom: "ZOOMED", history: "HISTORY" }[m];
    stateLabel.classList.toggle("paused", m !== "live");
  };

  // the chart box says what was fetched last (data-span ms, data-points), for tools and tests
  const fetchSamples = async (from, to) => {
    if (!pens.length) return new Samples([]);
    const max = Math.min(MAX_POINTS, width() * 2);
    const body = await get(
      `/api/history?tags=${pens.map(enc).join(",")}&from=${Math.floor(from)}&to=${Math.ceil(to)}&max_points=${max}`,
    );
    const fetched = Samples.fromHistory(pens, body, Math.max(GAP_MIN_MS, (4 * (to - from)) / max));
    Object.assign(chartBox.dataset, { span: String(Math.round(to - from)), points: String(body.t.length) });
    return fetched;
  };

  const draw = () => {
    drawTimer = 0;
    lastDraw = performance.now();
    if (!chart) return;
    if (mode === "live") {
      const now = Date.now();
      chart.setData(samples.data(), false);
      chart.setScale("x", { min: now - windowMs(), max: now });
    } else if (mode !== "paused" && shown) {
      chart.setData(shown.data(), false);
      chart.setScale("x", shown.range);
    }
  };

  const scheduleDraw = () => {
    if (drawTimer || root.hidden) return;
    drawTimer = setTimeout(draw, Math.max(0, REDRAW_MS - (performance.now() - lastDraw)));
  };

  // the live buffer: the window's history, then every sample from the WebSocket
  const reload = async () => {
    const seq = ++loadSeq;
    const to = Date.now();
    try {
      const fetched = await fetchSamples(to - windowMs(), to);
      if (seq !== loadSeq) return;
      const start = fetched.lastT();
      samples.t.forEach((t, i) => {
        if (t > start)
          fetched.push(
            t,
            samples.cols.map((c) => c[i]),
          );
      });
      samples = fetched;
    } catch (err) {
      toast(`trend history: ${err.message}`, { error: true });
    }
    draw();
  };

  const showRange = async (min, max, m) => {
    setMode(m);
    try {
      shown = await fetchSamples(min, max);
      shown.range = { min, max };
      draw();
    } catch (err) {
      toast(`trend history: ${err.message}`, { error: true });
    }
  };

  const rebuild = () => {
    chart?.destroy();
    chartBox.replaceChildren();
    samples = new Samples(pens);
    chart = pens.length ? buildChart(chartBox, pens, width(), (min, max) => showRange(min, max, "zoom")) : null;
    if (!chart) chartBox.append(h("div", { class: "dim" }, "Choose at least one pen."));
    chart?.over.addEventListener("dblclick", backToLive);
    if (mode === "live" || mode === "paused") reload();
    else if (shown) showRange(shown.range.min, shown.range.max, mode);
  };

  const backToLive = () => {
    endInput.value = "";
    shown = null;
    setMode("live");
    reload();
  };

  const renderPens = () => {
    const trended = catalog.all().filter((t) => t.trend);
    if (!pens.length) pens = DEFAULT_PENS.map((c) => catalog.pick(c, { trend: true })).filter(Boolean);
    pens = pens.filter((p) => catalog.find(p)?.trend);
    for (const [b, names] of groupBtns) b.hidden = !names.some((n) => catalog.find(n)?.trend);
    penBox.replaceChildren(
      ...trended.map((tag) => {
        const box = h("input", { type: "checkbox", value: tag.name, checked: pens.includes(tag.name) });
        box.addEventListener("change", () => {
          pens = trended.map((t) => t.name).filter((n) => (n === tag.name ? box.checked : pens.includes(n)));
          renderPens();
          rebuild();
        });
        const i = pens.indexOf(tag.name);
        return h(
          "label",
          { title: tag.description },
          box,
          h("span", {
            class: "swatch",
            style: `background: ${i >= 0 ? PEN_COLOURS[i % PEN_COLOURS.length] : "transparent"}`,
          }),
          `${tag.name}${tag.unit ? ` [${tag.unit}]` : ""}`,
        );
      }),
    );
  };

  const onTags = (names) => {
    const recorded = samples.pens;
    if (!recorded.some((p) => names.has(p))) return;
    const t = Math.max(...recorded.map((p) => live.sample(p).t ?? 0));
    if (t - samples.lastT() < windowMs() / MAX_POINTS) return;
    samples.push(
      t,
      recorded.map((p) => {
        const s = live.sample(p);
        return s.q === "good" && typeof s.v === "number" ? s.v : null;
      }),
    );
    samples.trim(t - windowMs());
    if (mode === "live") scheduleDraw();
  };

  const exportCsv = () => {
    if (!chart) return;
    const { min, max } = chart.scales.x;
    const [t, ...cols] = chart.data;
    const rows = [
      ["time", "epoch_ms", ...pens.map((p) => `${p}${catalog.find(p)?.unit ? ` [${catalog.find(p).unit}]` : ""}`)],
    ];
    t.forEach((ms, i) => {
      if (ms >= min && ms <= max) rows.push([new Date(ms).toISOString(), ms, ...cols.map((c) => c[i] ?? "")]);
    });
    download(`trend-${new Date(min).toISOString()}-${new Date(max).toISOString()}.csv`, csv(rows));
  };

  windowSel.addEventListener("change", () => {
    if (mode === "history") showRange(shown.range.max - windowMs(), shown.range.max, "history");
    else backToLive();
  });
  endInput.addEventListener("change", () => {
    const end = endInput.value ? new Date(endInput.value).getTime() : NaN;
    if (Number.isFinite(end)) showRange(end - windowMs(), end, "history");
    else backToLive();
  });
  pauseBtn.addEventListener("click", () => {
    setMode(mode === "paused" ? "live" : "paused");
    draw();
  });
  liveBtn.addEventListener("click", backToLive);
  csvBtn.addEventListener("click", exportCsv);
  window.addEventListener("resize", () => chart?.setSize({ width: width(), height: chartHeight() }));
  catalog.onLoad(() => {
    renderPens();
    if (!root.hidden) rebuild();
  });
  live.on("tags", onTags);
  // a lost link breaks the line; once back, the window is fetched again (the historian kept recording)
  live.on("link", (up) => {
    if (!samples.t.length) return;
    if (!up)
      samples.push(
        Math.max(Date.now(), samples.lastT() + 1),
        samples.pens.map(() => null),
      );
    else if (mode === "live") reload();
  });
  setMode("live");

  return {
    show: () => {
      if (!chart || chart.width !== width()) rebuild();
      else draw();
    },
  };
}
