// The live ladder view: the running rungs of a .ld program with the power flow of the PLC's current
// values (GET /api/plc/programs/{path}/ladder, evaluated by the runtime at each request), redrawn
// about three times a second while it is on screen, never while the screen or the tab is hidden.

import { enc, get } from "./api.js";
import { h } from "./dom.js";
import { clock } from "./timefmt.js";

const REFRESH_MS = 300;

const isLadder = (path) => path.toLowerCase().endsWith(".ld");

// visible(): whether the view is on screen (its screen shown and the browser tab visible)
export function createLadderView({ visible }) {
  const tabs = h("div", { class: "file-tabs", id: "ladder-files" });
  const instancePick = h("select", { id: "ladder-instance", "aria-label": "program instance", hidden: true });
  const info = h("div", { class: "msg", id: "ladder-info" });
  const canvas = h("div", { class: "ladder-canvas", id: "ladder-view" });
  const legend = h(
    "div",
    { class: "ladder-legend dim" },
    h("span", { class: "swatch on" }),
    " energised: power flows, the contact is closed, the coil is reached, the box output is on",
    h("span", { class: "swatch unknown" }),
    " not known (e.g. a VAR_TEMP)",
  );
  const root = h(
    "div",
    { class: "panel wide", id: "ladder-panel", hidden: true },
    h(
      "div",
      { class: "row", style: "justify-content: space-between" },
      h("h2", { style: "margin: 0" }, "Ladder (live power flow)"),
      instancePick,
    ),
    h("div", { style: "margin-top: 8px" }, tabs),
    info,
    canvas,
    legend,
  );
  const parser = new DOMParser();
  let files = [];
  let current = null;
  let timer = 0;
  let running = false;

  const renderTabs = () => {
    tabs.replaceChildren(
      ...files.map((path) => {
        const b = h("button", { type: "button", class: path === current ? "on" : "", dataset: { file: path } }, path);
        b.addEventListener("click", () => {
          current = path;
          instancePick.replaceChildren();
          renderTabs();
          restart();
        });
        return b;
      }),
    );
  };

  // the same diagram again: only classes and read-outs change, so its elements (and a hover) stay
  const patch = (old, fresh) => {
    const was = old.querySelectorAll("*");
    const now = fresh.querySelectorAll("*");
    if (was.length !== now.length) return false;
    was.forEach((el, i) => {
      const cls = now[i].getAttribute("class");
      if (cls !== el.getAttribute("class")) el.setAttribute("class", cls ?? "");
      if (!now[i].childElementCount && el.textContent !== now[i].textContent) el.textContent = now[i].textContent;
    });
    return true;
  };

  // the runtime's SVG carries its own light style; the page's CSS (hmi.css, .ladder-canvas) colours it
  const draw = (text, id) => {
    const fresh = parser.parseFromString(text, "image/svg+xml").documentElement;
    if (fresh.nodeName !== "svg") throw new Error("the runtime sent a ladder diagram that is not SVG");
    fresh.querySelector(":scope > style")?.remove();
    const old = canvas.firstElementChild;
    if (old?.dataset.view === id && patch(old, fresh)) return;
    const svg = document.importNode(fresh, true);
    svg.dataset.view = id;
    canvas.replaceChildren(svg);
  };

  const showInstances = (view) => {
    const names = view.instances ?? [];
    instancePick.hidden = names.length < 2;
    if ([...instancePick.options].map((o) => o.value).join() !== names.join()) {
      instancePick.replaceChildren(...names.map((n) => h("option", { value: n }, n)));
    }
    if (view.instance) instancePick.value = view.instance;
  };

  const refresh = async () => {
    const query = instancePick.value ? `?instance=${enc(instancePick.value)}` : "";
    const view = await get(`/api/plc/programs/${current.split("/").map(enc).join("/")}/ladder${query}`);
    draw(view.svg, `${current} ${view.instance} ${view.generation}`);
    showInstances(view);
    canvas.classList.remove("stale");
    info.className = view.live ? "msg" : "msg error";
    info.textContent = view.live
      ? `${view.pou} instance ${view.instance}, generation ${view.generation}: values at ${clock(Date.now())}`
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
      canvas.classList.add("stale"); // never an old power flow shown as live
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

  instancePick.addEventListener("change", restart);
  document.addEventListener("visibilitychange", () => {
    if (!document.hidden && visible() && !running) restart();
  });

  return {
    root,
    // the program files of the PLC: the view offers the ladder ones
    setFiles(paths) {
      files = paths.filter(isLadder);
      root.hidden = !files.length;
      if (!files.includes(current)) current = files[0] ?? null;
      renderTabs();
    },
    // (re)start the refresh, e.g. when the screen is shown; it stops by itself once hidden
    start() {
      if (!running) restart();
    },
  };
}
