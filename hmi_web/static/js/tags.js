// Tags: every tag with value, unit, quality and time; writable ones (for this role) get an editor
// whose value is type-checked before it is sent.

import * as catalog from "./catalog.js";
import { h, toast } from "./dom.js";
import * as live from "./live.js";
import { clock } from "./timefmt.js";
import { formatValue } from "./types.js";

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

export function mountTags(root) {
  const filter = h("input", {
    type: "search",
    placeholder: "Filter by name or description",
    style: "width: 320px",
    id: "tag-filter",
  });
  const count = h("span", { class: "dim" });
  const body = h("tbody");
  const rows = new Map(); // name -> { row, value, quality, time, tag }

  const build = () => {
    rows.clear();
    body.replaceChildren(
      ...catalog.all().map((tag) => {
        const cells = {
          value: h("td", { class: "value" }),
          quality: h("td"),
          time: h("td", { class: "num" }),
        };
        const row = h(
          "tr",
          { dataset: { tag: tag.name } },
          h("td", { class: "mono" }, tag.name),
          h("td", { class: "desc" }, tag.description),
          cells.value,
          h("td", { class: "dim" }, tag.unit),
          cells.quality,
          cells.time,
          h("td", { class: "dim" }, `${tag.type} ${tag.access}`),
          h("td", { class: "mono dim" }, tag.modbus),
          h("td", { class: "mono dim" }, tag.node_id),
          h("td", { class: "mono dim" }, tag.metric),
          h("td", {}, editor(tag)),
        );
        rows.set(tag.name, { row, tag, ...cells });
        return row;
      }),
    );
    update(new Set(rows.keys()));
    applyFilter();
  };

  const update = (names) => {
    for (const name of names) {
      const r = rows.get(name);
      if (!r) continue;
      const s = live.sample(name);
      r.value.textContent = catalog.enumName(r.tag, s.v) ?? formatValue(r.tag.type, s.v);
      r.quality.textContent = s.q.replace("_", " ");
      r.quality.className = `q-${s.q}`;
      r.time.textContent = clock(s.t, { millis: true });
      r.row.classList.toggle("bad", s.q !== "good");
    }
  };

  const applyFilter = () => {
    const words = filter.value.trim().toLowerCase();
    let shown = 0;
    for (const { row, tag } of rows.values()) {
      const match = !words || `${tag.name} ${tag.description}`.toLowerCase().includes(words);
      row.hidden = !match;
      shown += match;
    }
    count.textContent = `${shown} of ${rows.size} tags`;
  };

  filter.addEventListener("input", applyFilter);
  root.append(
    h(
      "div",
      { class: "panel" },
      h("div", { class: "tags-tools" }, h("h2", { style: "margin: 0" }, "Tags"), filter, count),
      h(
        "div",
        { class: "tags-table-wrap" },
        h(
          "table",
          { class: "tags-table" },
          h(
            "thead",
            {},
            h(
              "tr",
              {},
              [
                "Name",
                "Description",
                "Value",
                "Unit",
                "Quality",
                "Time",
                "Type",
                "Modbus",
                "OPC UA node",
                "Sparkplug metric",
                "Write",
              ].map((c) => h("th", { class: c === "Value" || c === "Time" ? "num" : "" }, c)),
            ),
          ),
          body,
        ),
      ),
    ),
  );
  catalog.onLoad(build);
  live.on("tags", (names) => {
    if (!root.hidden) update(names);
  });
  return { show: () => update(new Set(rows.keys())) };
}
