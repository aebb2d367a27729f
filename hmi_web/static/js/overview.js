// Overview: the animated mimic of the rig (a cart-pendulum here, an ECP rig's in ecp_mimic.js), its
// indicators, the PLC state and the active alarms. Drawn once in SVG; each frame only moves the parts.

import { get } from "./api.js";
import { renderActive } from "./alarms.js";
import { MIMIC } from "./bindings.js";
import * as catalog from "./catalog.js";
import { h, svg } from "./dom.js";
import { drawEcpMimic } from "./ecp_mimic.js";
import * as live from "./live.js";
import { createPanelMimic } from "./panel.js";

// The rig's geometry (GET /api/mimic: the HMI configuration's [mimic], docs/hmi.md) sets the scale:
// one scale (px per cm) for both axes, so rail, stops, limits and rod keep their proportions. It fills
// the width with the rail unless the rod would be taller than ROD_MAX_PX; then all is drawn smaller.
const W = 800;
const CENTER = W / 2;
const TOP = 44; // room for the limit captions above the rod (each outside its limit line)
const ROD_MAX_PX = 280;
const CART = { width: 76, height: 28 };
const BAR = { below: 84, half: 250, height: 16 };

const clamp = (v, lo, hi) => Math.min(hi, Math.max(lo, v));

function layout(geo) {
  const halfRail = geo.rail_cm / 2;
  const scale = Math.min((W / 2 - 40) / halfRail, ROD_MAX_PX / geo.rod_cm);
  const rodPx = geo.rod_cm * scale;
  const railY = TOP + rodPx + CART.height + 8;
  const barY = railY + BAR.below;
  return {
    ...geo,
    halfRail,
    rodPx,
    railY,
    pivotY: railY - CART.height - 8,
    barY,
    height: barY + 38,
    px: (cm) => CENTER + clamp(cm, -halfRail, halfRail) * scale,
  };
}

function drawRail(g) {
  const { px, railY } = g;
  const group = svg("g");
  const step = g.halfRail > 20 ? 10 : 5;
  const last = Math.floor(g.halfRail / step) * step;
  for (let cm = -last; cm <= last; cm += step) {
    group.append(
      svg("line", { class: "tick", x1: px(cm), x2: px(cm), y1: railY + 6, y2: railY + 14 }),
      svg("text", { class: "tick-label", x: px(cm), y: railY + 28 }, `${cm}`),
    );
  }
  for (const side of [-1, 1]) {
    group.append(
      svg("rect", {
        class: "stop",
        x: px(side * g.stop_cm) + (side < 0 ? -10 : 0),
        y: railY - 26,
        width: 10,
        height: 30,
      }),
    );
    if (g.limit_cm === null) continue;
    const x = px(side * g.limit_cm);
    group.append(
      svg("line", { class: "limit", x1: x, x2: x, y1: 20, y2: railY + 4 }),
      svg(
        "text",
        { class: "caption", x: x + side * 4, y: 34, "text-anchor": side < 0 ? "end" : "start" },
        `${side < 0 ? "−" : "+"}${g.limit_cm} cm limit`,
      ),
    );
  }
  group.append(
    svg("line", { class: "rail", x1: px(-g.halfRail), x2: px(g.halfRail), y1: railY + 2, y2: railY + 2 }),
    svg("text", { class: "tick-label", x: CENTER, y: railY + 42 }, "cart position, cm"),
  );
  return group;
}

function drawBar(g) {
  const y = g.barY;
  const group = svg("g");
  const bar = svg("rect", { class: "bar", x: CENTER, y, width: 0, height: BAR.height });
  const label = svg("text", { class: "caption", x: CENTER - BAR.half - 12, y: y + 12, "text-anchor": "end" }, "motor");
  const value = svg("text", { class: "caption num", x: CENTER + BAR.half + 12, y: y + 12 }, "");
  group.append(
    svg("rect", { class: "bar-bg", x: CENTER - BAR.half, y, width: 2 * BAR.half, height: BAR.height }),
    bar,
    svg("line", { class: "zero", x1: CENTER, x2: CENTER, y1: y - 3, y2: y + BAR.height + 3 }),
    svg("text", { class: "tick-label", x: CENTER - BAR.half, y: y + 30 }, `−${g.volts_max} V`),
    svg("text", { class: "tick-label", x: CENTER + BAR.half, y: y + 30 }, `+${g.volts_max} V`),
    label,
    value,
  );
  return { g: group, bar, value };
}

function drawMimic(geo) {
  const g = layout(geo);
  const cart = svg("g", { class: "cart-group" });
  const rod = svg("g", { class: "rod-group" });
  rod.append(
    svg("line", { class: "rod", x1: 0, y1: 0, x2: 0, y2: -g.rodPx }),
    svg("circle", { class: "bob", cx: 0, cy: -g.rodPx, r: 7 }),
  );
  cart.append(
    svg("rect", {
      class: "cart",
      x: -CART.width / 2,
      y: g.pivotY,
      width: CART.width,
      height: CART.height,
      rx: 3,
    }),
    svg("circle", { class: "wheel", cx: -22, cy: g.railY - 5, r: 6 }),
    svg("circle", { class: "wheel", cx: 22, cy: g.railY - 5, r: 6 }),
    rod,
    svg("circle", { class: "pivot", cx: 0, cy: g.pivotY, r: 5 }),
  );
  rod.setAttribute("transform", `translate(0 ${g.pivotY})`);
  const setpoint = svg("path", { class: "setpoint", d: `M0 ${g.railY + 6} l-6 10 h12 z` });
  const noData = svg("text", { class: "caption", x: CENTER, y: 14, "text-anchor": "middle" }, "");
  const bar = drawBar(g);
  const root = svg("svg", {
    viewBox: `0 0 ${W} ${g.height}`,
    role: "img",
    "aria-label": `cart-pendulum mimic (${g.rig})`,
    "data-rig": g.rig,
  });
  const moving = svg("g", {}, cart);
  root.append(drawRail(g), setpoint, moving, bar.g, noData);
  return { g, root, moving, cart, rod, setpoint, bar, noData };
}

// A lamp or readout is shown only when the bench has its tag (the catalog: the program's variables,
// the rig's RIG.* with --plant): a cart-pendulum's, an ECP program's, each bench shows its own.
// A readout's label is the tag's description in the HMI configuration ([display]) when it has one.
const LAMPS = [
  ["endNeg", "End stop −", "alarm"],
  ["endPos", "End stop +", "alarm"],
  ["fell", "Rod fallen", "alarm"],
  ["lostMaster", "Drive: no master", "alarm"],
  ["atStop", "At a mechanical stop", "alarm"],
  ["running", "Loop running", "run"],
  ["saturated", "Command saturated", "alarm"],
  ["controllerFault", "Controller fault", "alarm"],
];

const READOUTS = [
  ["x", "Cart x"],
  ["theta", "Rod θ"],
  ["encoder1", "Encoder #1"],
  ["encoder2", "Encoder #2"],
  ["commanded", "Commanded"],
  ["effort", "Effort"],
  ["volts", "Motor u"],
  ["setpoint", "Set-point"],
];

export function mountOverview(root) {
  let mimic = null; // drawn once the rig's geometry has arrived
  const picture = h("div", { class: "dim" }, "loading the rig's geometry…");
  const title = h("h2", {}, "Cart-pendulum rig");
  const lamps = new Map(
    LAMPS.map(([key, text, kind]) => [key, h("div", { class: "lamp", dataset: { kind, lamp: key } }, text)]),
  );
  const readouts = new Map(
    READOUTS.map(([key, text]) => [
      key,
      {
        label: h("span", { class: "dim" }, text),
        text,
        v: h("span", { class: "v", dataset: { readout: key } }, "—"),
        u: h("span", { class: "u" }),
      },
    ]),
  );
  const plcState = h("div", { class: "plc-state", id: "ov-plc-state" }, "—");
  const plcInfo = h("div", { class: "dim" });
  const mode = h("div", { class: "mono" }, "—");
  const modeLabel = h("span", { class: "dim" }, "Set-point mode");
  const modeRow = h("div", { class: "row", style: "margin-top: 8px" }, modeLabel, mode);
  const alarms = h("div");
  let names = {};

  root.append(
    h("div", { class: "panel mimic ov-mimic" }, title, picture),
    h(
      "div",
      { class: "screen ov-side" },
      h("div", { class: "panel" }, h("h2", {}, "PLC"), plcState, plcInfo),
      h(
        "div",
        { class: "panel" },
        h("h2", {}, "Process values"),
        h(
          "div",
          { class: "readout" },
          [...readouts.values()].flatMap(({ label, v, u }) => [label, v, u]),
        ),
        modeRow,
      ),
    ),
    h("div", { class: "panel ov-lamps" }, h("div", { class: "lamps" }, [...lamps.values()])),
    h("div", { class: "panel ov-alarms" }, h("h2", {}, "Active alarms"), alarms),
  );

  const resolve = () => {
    names = Object.fromEntries(Object.entries(MIMIC).map(([key, candidates]) => [key, catalog.pick(candidates)]));
    for (const [key, row] of readouts) {
      const tag = catalog.find(names[key]);
      row.u.textContent = tag?.unit ?? "";
      row.label.textContent = tag?.description || row.text;
      for (const cell of [row.label, row.v, row.u]) cell.hidden = tag === null;
    }
    for (const [key, lamp] of lamps) lamp.hidden = names[key] === null;
    modeRow.hidden = names.mode === null;
  };

  const num = (key) => {
    const v = names[key] ? live.value(names[key]) : null;
    return typeof v === "number" ? v : null;
  };
  const ok = (key) => names[key] !== null && live.good(names[key]);

  const drawRig = (m) => {
    const x = num("x");
    const theta = num("theta");
    const volts = num("volts");
    const sp = num("setpoint");
    const fresh = ok("x") && ok("theta");
    const { g } = m;
    m.moving.setAttribute("transform", `translate(${g.px(x ?? 0)} 0)`);
    m.rod.setAttribute("transform", `translate(0 ${g.pivotY}) rotate(${(theta ?? 0) * g.theta_sign})`);
    m.setpoint.setAttribute("transform", `translate(${g.px(sp ?? 0)} 0)`);
    m.setpoint.style.display = sp === null ? "none" : "";
    m.moving.classList.toggle("bad", !fresh);
    m.noData.textContent = fresh ? "" : "NO LIVE DATA: position and angle are not being read";
    const fell = names.fell ? live.value(names.fell) === true : Math.abs(theta ?? 0) > g.fell_deg;
    m.cart.classList.toggle("fallen", Boolean(fell));
    const width = (clamp(volts ?? 0, -g.volts_max, g.volts_max) / g.volts_max) * BAR.half;
    m.bar.bar.setAttribute("x", CENTER + Math.min(0, width));
    m.bar.bar.setAttribute("width", Math.abs(width));
    m.bar.bar.classList.toggle("sat", Math.abs(volts ?? 0) >= g.volts_max - 1e-3);
    m.bar.value.textContent = volts === null ? "— V" : `${volts >= 0 ? "+" : ""}${volts.toFixed(2)} V`;
    m.bar.g.classList.toggle("bad", !ok("volts"));
  };

  let ecp = null; // an ECP rig's mimic, instead of the cart-pendulum's
  let frame = 0;
  const draw = () => {
    frame = 0;
    if (mimic) drawRig(mimic);
    if (ecp) ecp.update(num("q1"), num("q2"), num("volts"), ok("q1") && ok("q2"));

    for (const [key, lamp] of lamps) {
      const known = names[key] !== null;
      lamp.classList.toggle("on", known && live.value(names[key]) === true);
      lamp.classList.toggle("alarm", lamp.dataset.kind === "alarm");
      lamp.classList.toggle("run", lamp.dataset.kind === "run");
      lamp.classList.toggle("bad", known && !live.good(names[key]));
      lamp.title = known ? names[key] : "";
    }
    for (const [key, { v }] of readouts) {
      const value = num(key);
      v.textContent = value === null ? "—" : value.toFixed(key === "volts" ? 2 : 1);
      v.classList.toggle("bad", !ok(key));
    }
    const modeTag = catalog.find(names.mode);
    mode.textContent = modeTag ? (catalog.enumName(modeTag, live.value(modeTag.name)) ?? "—") : "—";
  };
  const schedule = () => {
    if (!frame) frame = requestAnimationFrame(draw);
  };

  const showPlc = (plc) => {
    const state = live.plcState();
    plcState.textContent = state;
    plcState.className = `plc-state ${state}`;
    const fault = plc.status?.fault?.message;
    plcInfo.textContent =
      fault ?? `comm ${plc.comm ?? "—"}${plc.status ? `, ${plc.status.project}: ${plc.status.program}` : ""}`;
  };

  catalog.onLoad(() => {
    resolve();
    schedule();
  });
  live.on("tags", schedule);
  live.on("plc", showPlc);
  live.on("link", () => showPlc(live.plc()));
  live.on("alarms", () => renderActive(alarms, { compact: true }));
  get("/api/mimic").then(
    (geo) => {
      if (geo.rig === "panel") {
        root.classList.add("panel-bench"); // the discrete panel: its own mimic (js/panel.js)
        title.textContent = "Control panel";
        picture.replaceWith(createPanelMimic().root);
        return;
      }
      ecp = drawEcpMimic(geo);
      if (ecp === null) mimic = drawMimic(geo);
      title.textContent = `${ecp ? "ECP rig" : "Cart-pendulum rig"}: ${geo.rig}`;
      picture.replaceWith((ecp ?? mimic).root);
      schedule();
    },
    (err) => (picture.textContent = `The rig cannot be drawn: ${err.message}`),
  );
  resolve();
  renderActive(alarms, { compact: true });
  draw();
}
