// Engineering: PLC state and commands, per-task cycle statistics, the program source with its
// errors (file:line:col), validate and deploy through the runtime's online change, forcing, the
// live power flow of the ladder programs and the live steps of the SFC charts.

import { del, enc, get, post, put } from "./api.js";
import { action, h, toast } from "./dom.js";
import { createEditor } from "./editor.js";
import { createLadderView } from "./ladder.js";
import { createPanelMimic } from "./panel.js";
import { createSfcView } from "./sfc.js";
import * as live from "./live.js";
import { can } from "./session.js";

const POLL_MS = 1000;
const us = (v) =>
  v === null || v === undefined ? "—" : v < 1000 ? `${v.toFixed(1)} µs` : `${(v / 1000).toFixed(2)} ms`;

function statsTable(stats) {
  const cols = [
    ["interval", (s) => us(s.interval_us)],
    ["cycles", (s) => String(s.cycles)],
    ["overruns", (s) => String(s.overruns)],
    ["exec min", (s) => us(s.exec_us_min)],
    ["exec mean", (s) => us(s.exec_us_mean)],
    ["exec p99", (s) => us(s.exec_us_p99)],
    ["exec max", (s) => us(s.exec_us_max)],
    ["late mean", (s) => us(s.lateness_us_mean)],
    ["late p99", (s) => us(s.lateness_us_p99)],
    ["late max", (s) => us(s.lateness_us_max)],
  ];
  return h(
    "table",
    { id: "task-stats" },
    h(
      "thead",
      {},
      h(
        "tr",
        {},
        h("th", {}, "task"),
        cols.map(([c]) => h("th", { class: "num" }, c)),
      ),
    ),
    h(
      "tbody",
      {},
      Object.entries(stats).map(([task, s]) =>
        h(
          "tr",
          { dataset: { task } },
          h("td", { class: "mono" }, task),
          cols.map(([, f]) => h("td", { class: "num" }, f(s))),
        ),
      ),
    ),
  );
}

function statusList(status) {
  const devices = Object.entries(status.devices ?? {}).map(
    ([n, d]) => `${n}: ${d.state}${d.ok ? "" : ` (${d.last_error})`}, ${d.errors} errors`,
  );
  const items = [
    ["project", status.project],
    ["program", status.program],
    ["files", (status.files ?? []).join(", ")],
    ["mode", status.mode],
    ["scheduling", status.scheduling],
    ["generation", status.generation],
    ["uptime", `${Math.round(status.uptime_s)} s`],
    ["I/O task", status.io_task],
    ["devices", devices.join("; ") || "none"],
    ["forced", status.forced],
  ];
  return h(
    "dl",
    { class: "kv" },
    items.flatMap(([k, v]) => [h("dt", {}, k), h("dd", {}, String(v ?? "—"))]),
  );
}

export function mountEngineering(root) {
  const stateEl = h("div", { class: "plc-state", id: "eng-plc-state" }, "—");
  const faultEl = h("div", { class: "msg error", id: "eng-fault" });
  const statusBox = h("div");
  const statsBox = h("div", { class: "tags-table-wrap" });
  const commands = ["run", "stop", "restart"].map((cmd) => {
    const b = h(
      "button",
      { type: "button", id: `plc-${cmd}`, "data-needs": "engineer", class: cmd === "stop" ? "danger" : "" },
      cmd[0].toUpperCase() + cmd.slice(1),
    );
    b.addEventListener("click", () => action(b, () => post(`/api/plc/${cmd}`).then(refreshStatus), `PLC ${cmd} sent`));
    return b;
  });

  const ladder = createLadderView({ visible: () => !root.hidden && !document.hidden });
  const sfc = createSfcView({ visible: () => !root.hidden && !document.hidden });
  // on the panel bench the panel's mimic stands beside the live ladder: press Start, watch the rung
  const beside = h("div", { class: "wide ladder-beside" }, ladder.root);
  get("/api/mimic").then(
    (geo) => {
      if (geo.rig === "panel")
        beside.prepend(h("div", { class: "panel" }, h("h2", {}, "Control panel"), createPanelMimic().root));
    },
    () => {},
  );

  // ---- program editor ----
  const files = new Map(); // path -> { running, edited, diagnostics }
  let current = null;
  const fileTabs = h("div", { class: "file-tabs" });
  const diagList = h("ul", { class: "diagnostics", id: "diagnostics" });
  const deployMsg = h("div", { class: "msg", id: "deploy-msg" });
  const editor = createEditor({
    onInput: (text) => {
      if (current) files.get(current).edited = text;
      renderTabs();
    },
  });
  const edits = () =>
    Object.fromEntries([...files].filter(([, f]) => f.edited !== f.running).map(([p, f]) => [p, f.edited]));

  const renderTabs = () => {
    fileTabs.replaceChildren(
      ...[...files].map(([path, f]) => {
        const b = h(
          "button",
          { type: "button", class: path === current ? "on" : "", dataset: { file: path } },
          `${path}${f.edited !== f.running ? " •" : ""}${f.diagnostics.length ? ` (${f.diagnostics.length})` : ""}`,
        );
        b.addEventListener("click", () => openFile(path));
        return b;
      }),
    );
  };

  const renderDiagnostics = () => {
    const all = [...files.values()].flatMap((f) => f.diagnostics);
    diagList.replaceChildren(
      ...all.map((d) => {
        const li = h(
          "li",
          { dataset: { line: d.line } },
          d.text ?? `${d.path}:${d.line}:${d.col}: ${d.severity ?? "error"}: ${d.message}`,
        );
        li.addEventListener("click", () => {
          openFile(d.path);
          editor.goTo(d.line, d.col);
        });
        return li;
      }),
    );
    if (current) editor.markErrors(files.get(current).diagnostics.map((d) => d.line));
    renderTabs();
  };

  const setDiagnostics = (diagnostics) => {
    for (const [path, f] of files) f.diagnostics = diagnostics.filter((d) => d.path === path);
    const orphans = diagnostics.filter((d) => !files.has(d.path));
    if (orphans.length && current) files.get(current).diagnostics.push(...orphans);
    renderDiagnostics();
  };

  const openFile = (path) => {
    if (!files.has(path) || path === current) return;
    current = path;
    editor.text = files.get(path).edited;
    renderDiagnostics();
  };

  const loadPrograms = async () => {
    // the list may carry each file's text; a file listed without it is fetched on its own
    const list = await get("/api/plc/programs");
    const fetchOne = (path) => get(`/api/plc/programs/${path.split("/").map(enc).join("/")}`);
    const programs = await Promise.all(
      list.map((p) => (typeof p === "string" ? fetchOne(p) : p.text === undefined ? fetchOne(p.path) : p)),
    );
    const paths = programs.map((p) => p.path);
    files.clear();
    for (const p of programs) files.set(p.path, { running: p.text, edited: p.text, diagnostics: p.diagnostics ?? [] });
    const keep = current;
    current = null;
    openFile(paths.includes(keep) ? keep : paths[0]);
    renderDiagnostics();
    ladder.setFiles(paths);
    ladder.start();
    sfc.setFiles(paths);
  };

  // a refused validate/deploy answers 422 {detail, diagnostics}: shown in the list, not as a failure
  const compile = async (path) => {
    const changed = edits();
    const sources = Object.keys(changed).length ? changed : { [current]: editor.text };
    let res;
    try {
      res = await post(path, { sources });
    } catch (err) {
      if (!err.body?.diagnostics) throw err;
      res = { ok: false, detail: err.message, diagnostics: err.body.diagnostics };
    }
    setDiagnostics(res.diagnostics ?? []);
    deployMsg.className = res.ok === false ? "msg error" : "msg";
    const first = files.get(current)?.diagnostics[0];
    if (first) editor.goTo(first.line, first.col);
    return res;
  };
  const refusedText = (r) => r.detail ?? `${r.diagnostics.length} error(s); the running program is unchanged`;

  const validateBtn = h("button", { type: "button", id: "program-validate", "data-needs": "engineer" }, "Validate");
  const deployBtn = h(
    "button",
    { type: "button", id: "program-deploy", class: "primary", "data-needs": "engineer" },
    "Deploy (online change)",
  );
  const reloadBtn = h("button", { type: "button", id: "program-reload" }, "Reload from PLC");
  validateBtn.addEventListener("click", () =>
    action(validateBtn, async () => {
      const r = await compile("/api/plc/validate");
      deployMsg.textContent = r.ok === false ? refusedText(r) : "no errors";
    }),
  );
  deployBtn.addEventListener("click", () =>
    action(deployBtn, async () => {
      const r = await compile("/api/plc/deploy");
      if (r.ok === false) {
        deployMsg.textContent = refusedText(r);
        return;
      }
      for (const f of files.values()) f.running = f.edited;
      renderTabs();
      deployMsg.textContent = `deployed: generation ${r.generation}; kept ${r.kept.length} variables, reset ${r.reset.join(", ") || "none"}`;
    }),
  );
  reloadBtn.addEventListener("click", () => action(reloadBtn, loadPrograms));

  // ---- forcing ----
  const forcedBody = h("tbody", { id: "forced" });
  const forcePath = h("input", {
    placeholder: "variable path, e.g. pendulum.SetpointBase",
    style: "width: 280px; max-width: 100%",
    id: "force-path",
  });
  const forceValue = h("input", { placeholder: "value", style: "width: 120px", id: "force-value" });
  const forceBtn = h("button", { type: "submit", "data-needs": "engineer" }, "Force");
  const forceForm = h("form", { class: "row" }, forcePath, forceValue, forceBtn);
  const refreshForced = async () => {
    const forced = await get("/api/plc/forced");
    forcedBody.replaceChildren(
      ...forced.map((f) => {
        const release = h(
          "button",
          { type: "button", "data-needs": "engineer", disabled: !can("engineer") },
          "Release",
        );
        release.addEventListener("click", () =>
          action(release, () => del(`/api/plc/forced/${enc(f.path)}`).then(refreshForced), `${f.path} released`),
        );
        return h(
          "tr",
          {},
          h("td", { class: "mono" }, f.path),
          h(
            "td",
            { class: "mono" },
            typeof f.value === "number" ? String(Number(f.value.toPrecision(7))) : String(f.value),
          ),
          h("td", {}, release),
        );
      }),
    );
    if (!forced.length) forcedBody.append(h("tr", {}, h("td", { colspan: 3, class: "dim" }, "No variable is forced.")));
  };
  forceForm.addEventListener("submit", (ev) => {
    ev.preventDefault();
    action(
      forceBtn,
      async () => {
        const text = forceValue.value.trim();
        if (!forcePath.value.trim() || !text) throw new Error("forcing needs a variable path and a value");
        // the runtime converts the value as an ST assignment would (TIME as T#250ms, enumerations by name)
        const number = Number(text);
        const value = /^(true|false)$/i.test(text)
          ? text.toLowerCase() === "true"
          : Number.isFinite(number)
            ? number
            : text;
        await put(`/api/plc/forced/${enc(forcePath.value.trim())}`, { value });
        await refreshForced();
      },
      `${forcePath.value.trim()} forced`,
    );
  });

  root.append(
    h(
      "div",
      { class: "panel plc-panel" },
      h("h2", {}, "PLC"),
      stateEl,
      faultEl,
      h("div", { class: "row", style: "margin: 10px 0" }, commands),
      statusBox,
    ),
    h("div", { class: "panel" }, h("h2", {}, "Task cycle statistics"), statsBox),
    h(
      "div",
      { class: "panel" },
      h("h2", {}, "Forcing"),
      forceForm,
      h(
        "div",
        { class: "table-wrap" },
        h(
          "table",
          { style: "margin-top: 8px" },
          h("thead", {}, h("tr", {}, h("th", {}, "variable"), h("th", {}, "forced value"), h("th", {}, ""))),
          forcedBody,
        ),
      ),
    ),
    beside,
    sfc.root,
    h(
      "div",
      { class: "panel wide" },
      h(
        "div",
        { class: "row", style: "justify-content: space-between" },
        h("h2", { style: "margin: 0" }, "Program"),
        h("div", { class: "row" }, reloadBtn, validateBtn, deployBtn),
      ),
      h("div", { style: "margin-top: 8px" }, fileTabs),
      editor.root,
      deployMsg,
      diagList,
    ),
  );

  const showState = (state, fault) => {
    stateEl.textContent = state;
    stateEl.className = `plc-state ${state}`;
    faultEl.textContent = fault?.message ?? "";
  };
  const refreshStatus = async () => {
    const [status, stats] = await Promise.all([get("/api/plc/status"), get("/api/plc/stats")]);
    showState(status.state, status.fault);
    statusBox.replaceChildren(statusList(status));
    statsBox.replaceChildren(statsTable(stats));
  };

  let timer = 0;
  const poll = async () => {
    clearTimeout(timer);
    timer = 0;
    if (root.hidden) return;
    try {
      await refreshStatus();
    } catch (err) {
      showState("UNKNOWN", { message: err.message });
    }
    if (!root.hidden && !timer) timer = setTimeout(poll, POLL_MS);
  };
  live.on("plc", (plc) => showState(live.plcState(), plc.status?.fault));

  let loaded = false;
  return {
    show: async () => {
      editor.readOnly = !can("engineer");
      poll();
      ladder.start();
      sfc.start();
      if (!loaded) {
        loaded = true;
        await Promise.all([loadPrograms(), refreshForced()]).catch((err) => toast(err.message, { error: true }));
      }
    },
  };
}
