// Tags: every tag with value, unit, quality and time; writable ones (for this role) get an editor
// whose value is type-checked before it is sent.
//
// The table is virtualised: a plant's 5,000 tags are filtered and sorted as data, and only the
// rows around the scrolled-to place are in the DOM (spacer rows keep the scroll height; a list of
// up to WHOLE rows is there whole), so scrolling, filtering and 10 Hz updates cost the rows on
// screen, not the whole list. A row made once is kept while the catalog stays, so a value typed
// into an editor survives scrolling away.

import * as catalog from "./catalog.js";
import { h, toast } from "./dom.js";
import * as live from "./live.js";
import { clock } from "./timefmt.js";
import { formatValue } from "./types.js";

const OVERSCAN = 40; // rows kept in the DOM above and below the visible ones
const WHOLE = 250; // a list this short is in the DOM whole (a bench's own tags)
const ROW_PX = 37; // until a row is measured
const collator = new Intl.Collator(undefined, { numeric: true });

function editor(tag) {
  if (!tag.writable) return h("span", { class: "dim" }, tag.access === "ro" ? "read only" : "not for this role");
  const error = h("div", { class: "err" });
  const input = tag.enum?.length
    ? h(
        "select",
        { class: "edit" },
        tag.enum.map((name) => h("option", { value: name }, name)),
      )
    : h("input", {
        class: "edit",
        placeholder: tag.type === "BOOL" ? "TRUE / FALSE" : tag.type,
        "aria-label": `new value of ${tag.name}`,
      });
  const button = h("button", { type: "submit" }, "Set");
  const form = h("form", { class: "row", dataset: { tag: tag.name } }, input, button, error);
  input.addEventListener("input", () => {
    const checked = catalog.check(tag, input.value);
    input.classList.toggle("invalid", input.value !== "" && !checked.ok);
    error.textContent = input.value === "" || checked.ok ? "" : checked.error;
  });
  form.addEventListener("submit", async (ev) => {
    ev.preventDefault();
    button.disabled = true;
    try {
      const res = await catalog.write(tag.name, input.value);
      error.textContent = "";
      input.classList.remove("invalid");
      toast(`${res.name}: ${formatValue(tag.type, res.old)} → ${formatValue(tag.type, res.new)}`);
    } catch (err) {
      error.textContent = err.message;
      input.classList.add("invalid");
    } finally {
      button.disabled = false;
    }
  });
  return form;
}

const shownValue = (tag, s) => catalog.enumName(tag, s.v) ?? formatValue(tag.type, s.v);

// The columns, in order, one entry each: `cell(tag)` fills a static cell; `live(td, tag, sample)`
// refreshes a cell from the tag's live sample instead; `sort(tag, sample)` is what a click on the
// header sorts by (none: not sortable); `num` right-aligns it. Each cell has the class col-KEY.
const COLUMNS = [
  { key: "name", title: "Name", cls: "mono", cell: (t) => t.name, sort: (t) => t.name },
  { key: "desc", title: "Description", cls: "desc", cell: (t) => t.description, sort: (t) => t.description ?? "" },
  { key: "value", title: "Value", num: true, cls: "value", live: (td, t, s) => (td.textContent = shownValue(t, s)), sort: (t, s) => s.v },
  { key: "unit", title: "Unit", cls: "dim", cell: (t) => t.unit, sort: (t) => t.unit ?? "" },
  {
    key: "quality",
    title: "Quality",
    live: (td, t, s) => {
      td.textContent = s.q.replace("_", " ");
      td.className = `col-quality q-${s.q}`;
    },
    sort: (t, s) => s.q,
  },
  { key: "time", title: "Time", num: true, cls: "num", live: (td, t, s) => (td.textContent = clock(s.t, { millis: true })), sort: (t, s) => s.t ?? 0 },
  { key: "type", title: "Type", cls: "dim", cell: (t) => `${t.type} ${t.access}`, sort: (t) => `${t.type} ${t.access}` },
  { key: "modbus", title: "Modbus", cls: "mono dim", cell: (t) => t.modbus, sort: (t) => t.modbus ?? "" },
  { key: "node", title: "OPC UA node", cls: "mono dim", cell: (t) => t.node_id, sort: (t) => t.node_id ?? "" },
  { key: "metric", title: "Sparkplug metric", cls: "mono dim", cell: (t) => t.metric, sort: (t) => t.metric ?? "" },
  { key: "write", title: "Write", cell: (t) => editor(t) },
];
const LIVE = COLUMNS.filter((c) => c.live);

function compare(a, b) {
  if (a === b) return 0;
  if (a === null || a === undefined) return 1;
  if (b === null || b === undefined) return -1;
  if (typeof a === "string" || typeof b === "string") return collator.compare(String(a), String(b));
  return a < b ? -1 : 1;
}

export function mountTags(root) {
  const filter = h("input", {
    type: "search",
    placeholder: "Filter by name or description",
    style: "width: 320px",
    id: "tag-filter",
  });
  const count = h("span", { class: "dim", id: "tag-count" });
  const body = h("tbody");
  const wrap = h("div", { class: "tags-table-wrap" });
  const spacer = () => h("tr", { class: "spacer", "aria-hidden": "true" }, h("td", { colspan: COLUMNS.length }));
  const [above, below] = [spacer(), spacer()];
  const made = new Map(); // name -> { row, tag, live: [td per LIVE column] }, made when first shown
  let order = []; // the tags that pass the filter, sorted
  let sortBy = null; // { column, dir: 1 | -1 }
  let rowPx = ROW_PX;
  let measured = 0; // the first row's height once shown
  let span = { from: 0, to: 0 }; // order[from..to) are in the DOM
  let shown = new Set(); // their names

  const rowOf = (tag) => {
    let r = made.get(tag.name);
    if (!r) {
      const cells = COLUMNS.map((c) => {
        const td = h("td", { class: `col-${c.key}${c.cls ? ` ${c.cls}` : ""}` });
        if (c.cell) td.append(c.cell(tag) ?? "");
        return td;
      });
      r = { row: h("tr", { dataset: { tag: tag.name } }, cells), tag, live: LIVE.map((c) => cells[COLUMNS.indexOf(c)]) };
      made.set(tag.name, r);
    }
    return r;
  };

  const refresh = (r) => {
    const s = live.sample(r.tag.name);
    LIVE.forEach((c, i) => c.live(r.live[i], r.tag, s));
    r.row.classList.toggle("bad", s.q !== "good");
  };

  // the rows around the scroll position; `force` after the order changed
  const render = (force = false) => {
    const top = wrap.scrollTop;
    const visible = Math.ceil((wrap.clientHeight || innerHeight) / rowPx);
    const first = Math.floor(top / rowPx);
    const overscan = order.length <= WHOLE ? order.length : OVERSCAN;
    const from = Math.max(0, first - overscan);
    const to = Math.min(order.length, first + visible + overscan);
    // re-rendered only once the view comes within half the overscan of what is in the DOM
    const margin = overscan / 2;
    const short = first < span.from + (span.from > 0 ? margin : 0);
    const long = first + visible > span.to - (span.to < order.length ? margin : 0);
    if (!force && !short && !long) return;
    span = { from, to };
    const rows = order.slice(from, to).map(rowOf);
    shown = new Set(rows.map((r) => r.tag.name));
    rows.forEach(refresh);
    above.firstChild.style.height = `${from * rowPx}px`;
    below.firstChild.style.height = `${(order.length - to) * rowPx}px`;
    body.replaceChildren(above, ...rows.map((r) => r.row), below);
    if (!measured && rows.length) {
      // once: reading a row's height makes the browser lay the table out there and then
      measured = rows[0].row.offsetHeight;
      if (measured && Math.abs(measured - rowPx) > 1) {
        rowPx = measured;
        render(true);
      }
    }
  };

  const arrange = () => {
    const words = filter.value.trim().toLowerCase();
    const all = catalog.all();
    order = words ? all.filter((t) => `${t.name} ${t.description ?? ""}`.toLowerCase().includes(words)) : [...all];
    if (sortBy) {
      const key = sortBy.column.sort;
      const keyed = order.map((t) => [key(t, live.sample(t.name)), t]);
      keyed.sort((a, b) => sortBy.dir * compare(a[0], b[0]));
      order = keyed.map(([, t]) => t);
    }
    count.textContent = `${order.length} of ${all.length} tags`;
    render(true);
  };

  const headers = COLUMNS.map((c) => {
    const th = h("th", { class: `col-${c.key}${c.num ? " num" : ""}` }, c.title);
    if (c.sort) {
      th.classList.add("sortable");
      th.title = `sort by ${c.title.toLowerCase()}`;
      th.addEventListener("click", () => {
        sortBy = { column: c, dir: sortBy?.column === c ? -sortBy.dir : 1 };
        for (const other of headers) other.removeAttribute("aria-sort");
        th.setAttribute("aria-sort", sortBy.dir > 0 ? "ascending" : "descending");
        arrange();
      });
    }
    return th;
  });

  let queued = 0;
  filter.addEventListener("input", () => {
    cancelAnimationFrame(queued);
    queued = requestAnimationFrame(() => {
      wrap.scrollTop = 0;
      arrange();
    });
  });
  let scrolling = 0;
  wrap.addEventListener("scroll", () => {
    if (!scrolling) scrolling = requestAnimationFrame(() => ((scrolling = 0), render()));
  });
  wrap.append(h("table", { class: "tags-table" }, h("thead", {}, h("tr", {}, headers)), body));
  root.append(
    h(
      "div",
      { class: "panel" },
      h("div", { class: "tags-tools" }, h("h2", { style: "margin: 0" }, "Tags"), filter, count),
      wrap,
    ),
  );
  catalog.onLoad(() => {
    made.clear();
    span = { from: 0, to: 0 };
    arrange();
  });
  live.on("tags", (names) => {
    if (root.hidden) return;
    // the smaller of the two sets is walked: a batch of every tag, or a few changes
    if (names.size < shown.size) {
      for (const name of names) if (shown.has(name)) refresh(made.get(name));
    } else {
      for (const name of shown) if (names.has(name)) refresh(made.get(name));
    }
  });
  return { show: () => render(true) };
}
